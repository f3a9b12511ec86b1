"""Holding the right end by its position and orientation (geometric clamping).

In body-frame unknowns a clamp can be imposed in two ways: by its velocities (v = w = 0 at s = L),
or by the shape reconstructed from the curvature reaching the clamp.  The box scheme's discrete
compatibility equations are second-order approximations of the exact discrete kinematics, so
with velocity conditions the reconstructed end drifts from the clamp by O(h^2) of the
deformation (about 1 % of L for the beating rod at 64 nodes).  rodstab imposes the geometric
condition instead: the reconstructed end position (and, for a clamp, the end angle) equals the
clamp's at every step, so the closure error is the Newton tolerance; the end velocities are then
zero to discretisation error.

The condition depends on every node's curvature, so its rows are dense.  They replace the
velocity rows of the band matrix through the Woodbury identity: with A the band matrix (velocity
rows) and Ã = A + P D its geometric version (P selects the replaced rows),
Ã^{-1} b = x0 - Z (I + D Z)^{-1} D x0, x0 = A^{-1} b, Z = A^{-1} P: nb extra band solves per
factorisation.

Reconstruction (see `rodstab.sim.kinematics`): theta_i = theta_{i-1} + h k_bar_i and
R_i = R_{i-1} + h (sin, cos)(theta_{i-1} + a h k_bar_i) in the plane, with a the interval weight.
"""
from __future__ import annotations

import numpy as np

from .kinematics import reconstruct, rotation_exp


class PlanarClamp:
    """Right-end conditions theta_N = 0 (clamped only), x_N = 0, z_N = z_target(t).

    Parameters
    ----------
    h, a : float
        Interval length and weight.
    clamped : bool
        True for a clamp (angle and position), False for a pin (position only).
    comps : ndarray
        Positions of k2 (and w2 at node 0) in the planar unknown vector per node.
    """

    def __init__(self, h: float, a: float, clamped: bool):
        self.h, self.a, self.clamped = h, a, clamped
        self.rows = 3 if clamped else 2

    def _tangents(self, k2, theta0):
        """(total turn h sum(kb), e = cos + i sin of the mid-interval angles
        theta_{i-1} + a h kb_i), in as few numpy calls as possible: this runs at every Newton
        iteration of every planar step."""
        h, a = self.h, self.a
        kb = (1 - a) * k2[:-1] + a * k2[1:]
        turned = np.cumsum(kb)
        return h * turned[-1], np.exp(1j * (theta0 + h * (turned - (1 - a) * kb)))

    def residual(self, k2, theta0, z_target):
        """[theta_N, x_N, z_N - z_target] (pin: without theta_N), in rad and m."""
        turn, e = self._tangents(k2, theta0)
        end = self.h * np.sum(e)
        out = [end.imag, end.real - z_target]
        return np.array([theta0 + turn] + out) if self.clamped else np.array(out)

    def jacobian(self, k2, theta0):
        """Derivatives with respect to the nodal k2 (shape (rows, N + 1)) and theta0 (rows,)."""
        h, a = self.h, self.a
        e = self._tangents(k2, theta0)[1]
        # d mid_i / d kbar_k = h (k < i), a h (k = i): the tangents at and beyond each interval
        d_end = h * h * (np.cumsum(e[::-1])[::-1] - (1 - a) * e)
        per_interval = np.array([np.full(e.size, h), d_end.real, -d_end.imag])
        rows = np.zeros((3, k2.size))
        rows[:, :-1] = (1 - a) * per_interval
        rows[:, 1:] += a * per_interval
        total = h * np.sum(e)
        d0 = np.array([1.0, total.real, -total.imag])
        return (rows, d0) if self.clamped else (rows[1:], d0[1:])


class SpatialClamp:
    """3D right-end conditions: R_N = target (3 rows) and, for a clamp, the orientation error
    e = vee(log(Lambda_T' Lambda_N)) (3 rows, Lambda_T the clamp's frame: the identity, or turned
    about the chord for a twisted rod); for a hinge (a revolute joint
    about e2) the hinge axis a2 = Lambda_N e2 kept on e2: its e1 and e3 components (2 rows).

    Jacobian: a change d k_bar_i turns everything beyond interval i by the inertial rotation
    d phi = Lambda_i J_r(h k_bar_i) h d k_bar_i (J_r the right Jacobian of SO(3)); interval i's own
    tangent turns by Lambda_{i-1} H_i J_r(h k_bar_i / 2) (h / 2) d k_bar_i (H_i its half-step
    rotation).  Then d R_N = d phi x (R_N - R_i) + h d phi_half x t_i, d e = J_l(e)^{-1} d phi
    and d a2 = d phi x a2.  The error is the rotation from the clamp's frame to the rod's, small
    near a solution however many turns the clamp has made (the turns are counted by the path
    that led there, not by the error).

    Parameters
    ----------
    h, a : float
        Interval length and weight.
    orientation : {"all", "axis", "none"}
        What the end's frame keeps (`rodstab.model.EndCondition.orientation`).
    frame : ndarray, shape (3, 3), optional
        The clamp's frame Lambda_T (columns the directors); default the identity.
    """

    def __init__(self, h: float, a: float, orientation: str, frame: np.ndarray | None = None):
        self.h, self.a, self.orientation = h, a, orientation
        self.frame = np.eye(3) if frame is None else np.asarray(frame, float)
        self.clamped = orientation == "all"
        self.rows = 3 + {"all": 3, "axis": 2, "none": 0}[orientation]

    def _shape(self, kappa, frame0, r0):
        kb = (1 - self.a) * kappa[:-1] + self.a * kappa[1:]
        return kb, *reconstruct(kb, self.h, frame0, r0)

    def residual(self, kappa, frame0, r0, target):
        kb, frames, pos = self._shape(kappa, frame0, r0)
        out = [pos[-1] - target]
        if self.clamped:
            out.append(_rotation_log(self.frame.T @ frames[-1]))
        elif self.orientation == "axis":
            out.append(frames[-1][[0, 2], 1])
        return np.concatenate(out)

    def jacobian(self, kappa, frame0, r0, with_turn: bool = False):
        """Derivatives with respect to the nodal curvature, shape (rows, 3 (N + 1)).

        With ``with_turn`` also those with respect to a rotation d phi (inertial components)
        of the whole rod about its left end, shape (rows, 3).
        """
        h, a = self.h, self.a
        kb, frames, pos = self._shape(kappa, frame0, r0)
        turn = frames[1:] @ _right_jacobian(h * kb) * h                   # d phi / d k_bar_i
        half_frames = frames[:-1] @ rotation_exp(0.5 * h * kb)
        turn_half = half_frames @ _right_jacobian(0.5 * h * kb) * (0.5 * h)
        tangent = half_frames[:, :, 2]
        dR = (-_skew_batch(pos[-1] - pos[1:]) @ turn
              - h * _skew_batch(tangent) @ turn_half)                     # (N, 3, 3)
        blocks = [dR]
        if self.clamped:
            blocks.append(self._orientation_rows(frames)[None] @ turn)
        elif self.orientation == "axis":
            blocks.append(self._axis_rows(frames)[None] @ turn)
        D = np.concatenate(blocks, axis=1)                               # (N, rows, 3)
        nodes = np.zeros((kappa.shape[0], D.shape[1], 3))
        nodes[:-1] += (1 - a) * D
        nodes[1:] += a * D
        dk = nodes.transpose(1, 0, 2).reshape(D.shape[1], -1)
        if not with_turn:
            return dk
        turn_rows = [-_skew_batch((pos[-1] - pos[0])[None])[0]]
        if self.clamped:
            turn_rows.append(self._orientation_rows(frames))
        elif self.orientation == "axis":
            turn_rows.append(self._axis_rows(frames))
        return dk, np.concatenate(turn_rows, axis=0)

    def _orientation_rows(self, frames) -> np.ndarray:
        """d e / d phi = J_l(e)^{-1} Lambda_T' (the turn d phi in inertial components)."""
        return _left_jacobian_inverse(_rotation_log(self.frame.T @ frames[-1])) @ self.frame.T

    @staticmethod
    def _axis_rows(frames) -> np.ndarray:
        """d (a2 . e1, a2 . e3) / d phi = rows 0 and 2 of -skew(a2), a2 the end's hinge axis."""
        return -_skew_batch(frames[-1][:, 1][None])[0][[0, 2]]


def _right_jacobian(phi: np.ndarray) -> np.ndarray:
    """J_r(phi) = I - (1 - cos t)/t^2 S + (t - sin t)/t^3 S^2, S = skew(phi); (n, 3) -> (n, 3, 3)."""
    t = np.linalg.norm(phi, axis=1)
    small = t < 1e-6
    ts = np.where(small, 1.0, t)
    b = np.where(small, 0.5 - t ** 2 / 24, (1 - np.cos(ts)) / ts ** 2)
    c = np.where(small, 1 / 6 - t ** 2 / 120, (ts - np.sin(ts)) / ts ** 3)
    S = _skew_batch(phi)
    return np.eye(3)[None] - b[:, None, None] * S + c[:, None, None] * (S @ S)


def _left_jacobian_inverse(e: np.ndarray) -> np.ndarray:
    """J_l(e)^{-1} = I - S/2 + (1/t^2 - (1 + cos t)/(2 t sin t)) S^2, S = skew(e)."""
    t = np.linalg.norm(e)
    S = _skew_batch(e[None])[0]
    if t < 1e-6:
        coef = 1 / 12
    else:
        coef = 1 / t ** 2 - (1 + np.cos(t)) / (2 * t * np.sin(t))
    return np.eye(3) - 0.5 * S + coef * (S @ S)


def _skew_batch(v):
    from .discrete import skew
    return skew(v)


def _rotation_log(R: np.ndarray) -> np.ndarray:
    """vee(log R) for a rotation matrix (small and moderate angles)."""
    c = np.clip(0.5 * (np.trace(R) - 1.0), -1.0, 1.0)
    angle = np.arccos(c)
    w = 0.5 * np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    if angle < 1e-8:
        return w
    return w * angle / np.sin(angle)
