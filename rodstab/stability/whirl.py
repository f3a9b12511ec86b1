"""Whirling: a bent rod turning rigidly about the axis of its clamp, as a steady state of the
turning frame, by Chebyshev collocation.

A rod clamped at s = 0 along e_z whose section is isotropic can turn as a whole about e_z: the
rotated state, its material frame turned back about each tangent, is again a solution (the turn
generator of `rodstab.stability.statics3d`).  Its other end may be free, or held on the axis by a
clamp or a ball joint (the clamped-clamped rod's swirl about its chord).  A whirl is a state that
turns at a constant rate Omega: its positions r(s, t) = R_z(Omega t) r(s, 0), with the velocity
Omega e_z x r.  In the frame that turns with it (the gauge frame G: the material frame turned
back about each tangent by Omega t, which an isotropic section allows) every body component is
constant, with the velocity v = G^T (Omega e_z x r) and the gauge's angular velocity
w = Omega G^T e_z; the material frame spins relative to it at -Omega about the tangent, so that
the clamp stays still.  The rod's equations (`rodstab.sim.discrete`, E1-E2) in that frame, with
the time derivatives zero, are

    f' = -k x f + F e3 - D(v) + m w x v,
    B k' = -k x B k + f x e3 + w x I (w - Omega e3),

with the quaternion and the centreline as in the statics: the Chebyshev 3D statics with a body
force and moment that depend on the state and on Omega.  (The angular momentum is that of the
material frame, I (w - Omega e3); an axisymmetric I makes it the same in either frame.)  The
turn symmetry makes the collocated Jacobian singular along the turn; Omega is the unknown that
takes its place: Newton on the bordered system [J dR/dOmega; t' 0] (t the turn at the iterate),
which also pins where about e_z the whirl is.  No time step enters, so the rate converges
exponentially in the degree.  Its stability is the spectrum of the Chebyshev pencil about the
moving state in the same frame (`whirl_spectrum`).
"""
from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

import numpy as np

from ..drag import DRAG_LAWS, drag_prefactors
from ..errors import ConvergenceError, SceneError
from ..files import PlainData
from ..model import end, time_scale
from ..scene import Scene
from .statics3d import (E3, FIELDS, ChebyshevRest3D, F, K, Q, R, _Collocation, _rotation,
                        _start_from)

__all__ = ["Whirl", "whirl", "solve_degree", "whirl_branch", "whirl_from_run", "whirl_spectrum",
           "whirl_motion", "leading_exponent", "stability_loss", "DEGREES", "RTOL"]

#: degrees tried in turn, and the relative agreement of Omega at two successive ones
DEGREES = (24, 32, 48, 64, 96)
RTOL = 1e-10


@dataclass(frozen=True)
class Whirl(PlainData):
    """A whirling state.

    Attributes
    ----------
    omega : float
        rad/s, the rate of the turn, right-handed about e_z (the clamp's axis).
    omega_error : float
        rad/s, the difference from the previous degree (inf with one degree).
    frequency_hz : float
        |omega| / 2 pi.
    shape : ChebyshevRest3D
        The state at t = 0 (force, curvature, frame and centreline at the Lobatto points).
    tip_radius : float
        m, the far end's distance from the axis (0 for an end held on it).
    degrees : tuple of int
        The degrees solved.
    residual : float
    runtime_s : float
    """

    omega: float
    omega_error: float
    frequency_hz: float
    shape: ChebyshevRest3D
    tip_radius: float
    degrees: tuple
    residual: float
    runtime_s: float

    def to_dict(self) -> dict:
        return {"omega_rad_s": self.omega, "omega_error": self.omega_error,
                "frequency_hz": self.frequency_hz, "tip_radius": self.tip_radius,
                "degrees": list(self.degrees), "residual": self.residual,
                "runtime_s": self.runtime_s}


class _Whirling(_Collocation):
    """The collocated equations of a whirl at degree N; the unknown rate ``omega`` (scaled by
    the scene's time scale) is an attribute, as the load is."""

    def __init__(self, scene: Scene, N: int):
        super().__init__(scene, N)
        rod = scene.rod
        self.T = time_scale(scene)
        self.omega = 0.0
        self.law = DRAG_LAWS[scene.drag.law]
        self.coeffs = drag_prefactors(scene.drag, rod.diameter)
        self.mass = rod.mass_per_length
        self.inertia = rod.rotary_inertia if rod.mass_per_length > 0 else np.zeros(3)

    def rhs(self, u):
        out = super().rhs(u)
        L, E0 = self.L, self.E0
        Om = self.omega / self.T                                    # rad/s
        frame = _rotation(u[..., Q])                                # columns a1 a2 a3
        axis = np.broadcast_to(E3, u[..., R].shape)
        v_in = Om * L * np.cross(axis, u[..., R])                   # m/s, inertial
        v = np.einsum("...ji,...j->...i", frame, v_in)              # body components
        w = Om * frame[..., 2, :]                                   # G^T Omega e_z
        drag = self.law.force(v.reshape(-1, 3), self.coeffs).reshape(v.shape)
        spin = w - Om * E3                                          # the material frame's
        # scaled like the statics: forces per length by E0 / L^3, moments by E0 / L^2
        out[..., F] += (self.mass * np.cross(w, v) - drag) * (L ** 3 / E0)
        out[..., K] += np.cross(w, self.inertia * spin) * (L ** 2 / E0) / self.B
        return out

    def omega_column(self, U) -> np.ndarray:
        """dR/domega at U (the residual is not linear in omega under Morrison drag or mass:
        a complex step)."""
        h = 1e-30
        keep = self.omega
        self.omega = keep + 1j * h
        try:
            col = self.residual(U.astype(complex)).imag / h
        finally:
            self.omega = keep
        return col

    def newton(self, U, *, tol: float = 1e-12, max_iter: int = 30):
        """Newton on (U, omega) from U (N + 1, 13) and the current omega; returns
        (U, iterations, residual)."""
        U = U.copy()
        size = U.size
        for it in range(1, max_iter + 1):
            r = self.residual(U)
            A = np.zeros((size + 1, size + 1))
            A[:size, :size] = self.jacobian(U)
            A[:size, size] = self.omega_column(U)
            t = self.turn(U)
            A[size, :size] = t / np.linalg.norm(t)
            try:
                step = -np.linalg.solve(A, np.r_[r, 0.0])
            except np.linalg.LinAlgError:
                raise ConvergenceError("whirl: the Newton matrix is singular (no whirl "
                                       "branch here: at rest, or at the Hopf point itself)",
                                       time=None, iteration=it,
                                       residual=float(np.max(np.abs(r)))) from None
            U = U + step[:size].reshape(FIELDS, -1).T
            self.omega += float(step[size])
            scale = max(1.0, float(np.max(np.abs(U))), abs(self.omega))
            res = float(np.max(np.abs(self.residual(U))))
            if np.max(np.abs(step)) < tol * scale and res < 1e-8 * scale:
                return U, it, res
        raise ConvergenceError(f"whirl: Newton did not converge at degree {self.N}",
                               time=None, iteration=max_iter,
                               residual=float(np.max(np.abs(self.residual(U)))))


def _require_whirl_scene(scene: Scene) -> None:
    rod = scene.rod
    right = end(scene.ends.right, "ends.right")
    turns = right.free or (right.held and (right.clamps or right.pins))
    if not end(scene.ends.left, "ends.left").clamps or not turns:
        raise SceneError("ends", f"= {scene.ends.left!r}/{scene.ends.right!r}: a whirl turns "
                                 "a rod clamped at s = 0 about the clamp's axis, its other end "
                                 "free or held on the axis by a clamp or a ball joint; allowed: "
                                 "clamped/free, clamped/clamped, clamped/pinned")
    if rod.EI1 != rod.EI2 or scene.prestress.twist != 0.0:
        raise SceneError("rod.I2", "a whirl needs an isotropic, untwisted section (the turn "
                                   "about the clamp's axis must cost nothing)")
    if not DRAG_LAWS[scene.drag.law].acts:
        raise SceneError("drag.law", "= 'none': without drag nothing balances the follower "
                                     "load's work, and no steady whirl exists")


def whirl(scene: Scene, start: ChebyshevRest3D, omega: float, *, rtol: float = RTOL,
          degrees=DEGREES) -> Whirl:
    """The whirl of a clamped-free filament near a guess, converged in the degree.

    Parameters
    ----------
    scene : Scene
        Clamped at s = 0; free at s = L, or held there on the axis (clamp or ball joint);
        isotropic and untwisted, with drag.
    start : ChebyshevRest3D or SpatialRest
        The shape at one instant (from `whirl_from_run`, or a whirl at a nearby load).
    omega : float
        rad/s, a guess of the rate (its sign picks the sense of the turn).
    rtol : float
        Relative agreement of omega at two successive degrees.
    degrees : sequence of int

    Returns
    -------
    Whirl

    Raises
    ------
    ConvergenceError
        Newton failed, or the last two degrees disagree (``partial``: the finest whirl).
    """
    t0 = time.perf_counter()
    _require_whirl_scene(scene)
    solved, previous, out = [], None, None
    for N in degrees:
        out = solve_degree(scene, N, start if out is None else out.shape,
                           omega if out is None else out.omega)
        solved.append(N)
        err = abs(out.omega - previous) if previous is not None else float("inf")
        out = dataclasses.replace(out, omega_error=float(err), degrees=tuple(solved),
                                  runtime_s=time.perf_counter() - t0)
        if err <= rtol * abs(out.omega):
            return out
        previous = out.omega
    raise ConvergenceError(f"whirl: not converged to rtol {rtol:g} in the degrees "
                           f"{tuple(solved)} (the last two differ by "
                           f"{out.omega_error / max(abs(out.omega), 1e-300):.1e} of omega)",
                           time=None, iteration=len(solved), residual=out.residual,
                           partial=out)


def solve_degree(scene: Scene, N: int, start, omega: float) -> Whirl:
    """The whirl at one degree N by Newton from a shape and a rate (rad/s); its
    ``omega_error`` is inf."""
    t0 = time.perf_counter()
    _require_whirl_scene(scene)
    p = _Whirling(scene, N)
    p.omega = omega * p.T
    U, its, res = p.newton(_start_from(p, start))
    shape = p.result(U, its, res, t0)
    omega_N = p.omega / p.T
    return Whirl(omega=float(omega_N), omega_error=float("inf"),
                 frequency_hz=float(abs(omega_N) / (2 * np.pi)), shape=shape,
                 tip_radius=float(np.hypot(*shape.positions[-1, :2])), degrees=(N,),
                 residual=res, runtime_s=time.perf_counter() - t0)


def whirl_motion(w: Whirl) -> tuple:
    """(v, w, Omega) of the whirl: at its Lobatto points the body velocity G^T (Omega e_z x r)
    and the angular velocity of the frame that turns with it, Omega G^T e_z (m/s, rad/s), and
    the rate, by which the material frame spins back about the tangent in that frame."""
    sh = w.shape
    q = sh.quaternion / np.linalg.norm(sh.quaternion, axis=1, keepdims=True)
    frame = _rotation(q)
    v_in = w.omega * np.cross(np.broadcast_to(E3, sh.positions.shape), sh.positions)
    return (np.einsum("nji,nj->ni", frame, v_in), w.omega * frame[:, 2, :], w.omega)


def whirl_spectrum(scene: Scene, w: Whirl) -> np.ndarray:
    """Eigenvalues (1/s) of small motions about a whirl, in the frame that turns with it (where
    the whirl is steady: the Chebyshev 3D pencil about a moving state), sorted by real part,
    the neutral one (the turn about the clamp's axis, zero to rounding) left out.  Their real
    parts are the whirl's Floquet exponents: all negative, it is stable."""
    from ..sim.static3d import resolved_band
    from .pencil3d import spatial_spectrum
    lam = spatial_spectrum(scene, w.shape, whirl_motion(w))
    lam = lam[np.abs(lam) < resolved_band(scene, w.shape.degree + 1)]
    lam = np.delete(lam, int(np.argmin(np.abs(lam))))
    return lam[np.argsort(-lam.real)]


def whirl_from_run(scene: Scene, state: np.ndarray) -> tuple:
    """(shape, omega guess) from the last state of a 3D time run that whirls: its forces and
    curvatures, the centreline and frames rebuilt from them, and the rate that best explains
    the body velocities as a turn about e_z (least squares)."""
    from ..sim.static3d import _Statics
    nodes = state.shape[0]
    still = state.copy()
    still[:, :6] = 0.0
    shape = _Statics(scene, nodes, 0.5).result(still, float("nan"), 0, time.perf_counter())
    axis = np.broadcast_to(E3, shape.positions.shape)
    turn = np.einsum("nji,nj->ni", shape.frames, np.cross(axis, shape.positions))
    v = state[:, :3]
    omega = float(np.sum(v * turn) / max(np.sum(turn * turn), 1e-300))
    return shape, omega


def whirl_branch(scene: Scene, param: str, values, start: Whirl, *, rtol: float = RTOL):
    """Whirls along a load: each value solved from the whirl at the previous one.

    Parameters
    ----------
    scene : Scene
    param : str
        The load varied (``tip_follower`` or ``follower_density``).
    values : sequence of float
        Its values, in the order to follow them, starting near ``start``'s load.
    start : Whirl
    rtol : float

    Returns
    -------
    list of Whirl
        One per value reached; a failure ends the list (the branch ends, or its step is too
        long), with the reason in the ConvergenceError it raises when no value is reached.
    """
    out, w = [], start
    for v in values:
        sc = scene.with_values(**{f"loads.{param}": float(v)})
        try:
            w = whirl(sc, w.shape, w.omega, rtol=rtol)
        except ConvergenceError:
            if not out:
                raise
            break
        out.append(w)
    return out


def leading_exponent(scene: Scene, w: Whirl) -> complex:
    """The whirl's least stable Floquet exponent (1/s; `whirl_spectrum`)."""
    return complex(whirl_spectrum(scene, w)[0])


def stability_loss(scene: Scene, param: str, lo: Whirl, hi: Whirl, lo_load: float,
                   hi_load: float, *, rtol: float = 1e-10, max_iter: int = 30):
    """The load between two whirls of a branch, stable at ``lo_load`` and unstable at
    ``hi_load``, where the leading exponent's real part vanishes: the secant method safeguarded
    by bisection (regula falsi, Illinois).  Returns (load, whirl there, exponent)."""
    def at(F, start):
        sc = scene.with_values(**{f"loads.{param}": F})
        w = whirl(sc, start.shape, start.omega)
        return w, leading_exponent(sc, w)

    a, b = lo_load, hi_load
    wa, la = at(a, lo)
    wb, lb = at(b, hi)
    if not la.real < 0.0 < lb.real:
        raise ConvergenceError("whirl: the two loads do not bracket a loss of stability",
                               time=None, iteration=0, residual=float(la.real))
    side = 0
    for it in range(1, max_iter + 1):
        c = b - lb.real * (b - a) / (lb.real - la.real)
        wc, lc = at(c, wa if abs(c - a) < abs(c - b) else wb)
        if abs(lc.real) == 0.0 or min(abs(c - a), abs(c - b)) <= rtol * abs(c):
            return c, wc, lc
        if lc.real < 0.0:
            a, wa, la = c, wc, lc
            if side == -1:
                lb = complex(0.5 * lb.real, lb.imag)       # Illinois: halve the stale end
            side = -1
        else:
            b, wb, lb = c, wc, lc
            if side == 1:
                la = complex(0.5 * la.real, la.imag)
            side = 1
    raise ConvergenceError("whirl: the loss of stability was not located", time=None,
                           iteration=max_iter, residual=float(lc.real))
