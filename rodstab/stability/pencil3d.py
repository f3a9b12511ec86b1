"""Small motions about a 3D rest state by Chebyshev collocation: the spectral companion of the
simulator's discrete pencil (`rodstab.sim.linearize`) about non-planar and twisted states.

The rod's equations E1-E4 in the body frame (`rodstab.sim.discrete`) are pointwise in
(y_t, y, y_s), y = [v, w, f, k].  About a rest state y0(s) (v = w = 0) a perturbation x obeys

    J_t x_t + J_y(y0) x + J_s x_s = 0,

with the simulator's own analytic Jacobians (`RodOperator.jacobians`) evaluated at the
collocation points.  Rectangular collocation as in `rodstab.stability.statics3d`: x at the
N + 1 Lobatto points, the equations at the N first-kind points (12 N rows), and 12 end
conditions: each end's fixed components in `rodstab.model.ENDS` (a clamp v = w = 0, a ball
joint v = 0 and k = 0, a free end f = k = 0, in perturbation).  The finite eigenvalues of
lambda B x = A x, B = J_t rows and A = -(J_y + J_s D) rows, are the rod's (1/s), solved as a
shifted standard problem (`rodstab.sim.linearize.pencil_eigenvalues`).
"""
from __future__ import annotations

import numpy as np

from ..model import end
from ..scene import Scene
from . import cheb
from .statics3d import ChebyshevRest3D

__all__ = ["spatial_pencil", "spatial_spectrum", "least_stable"]

FIELDS = 12


def _end_rows(scene: Scene, which: str) -> tuple:
    """The components an end holds at zero in perturbation: its fixed components in the
    simulator's registry (`rodstab.model.ENDS`; a held end's velocities are the linearised
    support)."""
    return end(getattr(scene.ends, which), f"ends.{which}").fixed


def spatial_pencil(scene: Scene, rest: ChebyshevRest3D,
                   motion=None) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of the collocated linearisation about ``rest`` at its degree: lambda B x = A x,
    x the 12 fields at the Lobatto points, field-major.  ``motion``: (v, w, Omega) of a state
    steady in a frame that turns with it, such as a whirl (`rodstab.stability.whirl`): the body
    velocity and the frame's angular velocity (each (N + 1, 3) at the Lobatto points), and the
    rate at which the material frame spins back about the tangent in that frame, whose angular
    momentum adds -Omega w x I e3 to the moments; default at rest."""
    from ..sim.integrator import operator_for
    N, L = rest.degree, float(rest.s[-1])
    n = N + 1
    x1 = 0.5 * L * (1.0 - np.cos(np.pi * (2 * np.arange(N) + 1) / (2 * N)))
    P = cheb.interp_matrix(N, L, x1)
    PD = P @ cheb.diff_matrix(N, L)
    y0 = np.zeros((N, 12))
    y0[:, 6:9] = P @ rest.force
    y0[:, 9:12] = P @ rest.curvature
    if motion is not None:
        y0[:, 0:3], y0[:, 3:6] = P @ motion[0], P @ motion[1]
    op = operator_for(scene, 3)
    Jt, Jy, Js = op.jacobians(y0)
    if motion is not None and motion[2] != 0.0:
        # the material frame's spin -Omega e3 in the frame: the moments' w x I (w - Omega e3)
        # has the extra part -Omega I3 (w x e3), linear in w (rows and columns 3-5)
        spin = motion[2] * op.inertia[2]
        Jy = np.array(Jy, copy=True)
        Jy[:, 3, 4] -= spin
        Jy[:, 4, 3] += spin
    A = np.zeros((FIELDS * N + FIELDS, FIELDS * n))
    B = np.zeros_like(A)
    for i in range(FIELDS):
        rows = slice(i * N, (i + 1) * N)
        for j in range(FIELDS):
            cols = slice(j * n, (j + 1) * n)
            A[rows, cols] = -(Jy[:, i, j][:, None] * P + Js[i, j] * PD)
            if Jt[i, j] != 0.0:
                B[rows, cols] = Jt[i, j] * P
    r = FIELDS * N
    for c in _end_rows(scene, "left"):
        A[r, c * n] = 1.0
        r += 1
    closure = _closure_rows(rest) if end(scene.ends.right, "ends.right").held else None
    for c in _end_rows(scene, "right"):
        if closure is not None and c < 6:
            # a held end's velocity rows: the linearised end staying on its support, as the
            # time integrator holds it (velocity rows alone leave the static perturbations
            # that move the end free: six spurious zero eigenvalues)
            A[r] = closure[c]
        else:
            A[r, c * n + N] = 1.0
        r += 1
    return A, B


def _closure_rows(rest: ChebyshevRest3D) -> np.ndarray:
    """Rows (6, 12 (N + 1)) of the linearised right end: its position change
    dr(L) = int_0^L dphi x t0 ds (rows 0-2, for the components v1-v3) and its turn
    dphi(L) in the end's body frame (rows 3-5, for w1-w3), with the spatial turn
    dphi(s) = int_0^s Lambda0 dk ds' (Clenshaw-Curtis weights, and the Chebyshev
    indefinite integral for the inner one)."""
    N, L = rest.degree, float(rest.s[-1])
    n = N + 1
    lam = rest.frames() / np.sum(rest.quaternion ** 2, axis=1)[:, None, None]
    t0 = lam[:, :, 2]
    w = cheb.clenshaw_curtis_weights(N, L)
    Q = _cumulative_integral(N, L)                       # (n, n): values -> int_0^s
    rows = np.zeros((6, FIELDS * n))
    # dphi(s_i)[a] = sum_j Q[i, j] sum_b lam[j, a, b] dk_b(s_j)
    for b in range(3):
        col = slice((9 + b) * n, (10 + b) * n)
        # spatial turn at the end, then in the end's body frame
        end_turn = w[None, :] * lam[:, :, b].T                     # (3, n) over a
        rows[3:, col] = lam[-1].T @ end_turn
        # position: sum_i w_i (dphi_i x t0_i) = sum_i w_i eps_{cad} dphi_i[a] t0_i[d]
        dphi = np.einsum("ij,ja->aij", Q, lam[:, :, b])           # (3, n, n): a, i, j
        cross = np.zeros((3, n, n))
        for c in range(3):
            a_, d_ = (c + 1) % 3, (c + 2) % 3
            cross[c] = dphi[a_] * t0[:, d_][:, None] - dphi[d_] * t0[:, a_][:, None]
        rows[:3, col] = np.einsum("i,cij->cj", w, cross)
    return rows


def _cumulative_integral(N: int, L: float) -> np.ndarray:
    """Matrix of the indefinite integral from 0 of the degree-N interpolant, at the Lobatto
    points of `rodstab.stability.cheb.points` (N, L)."""
    from numpy.polynomial import chebyshev as C
    V = cheb.coefficients(np.eye(N + 1))                 # (N + 1 coefficients, N + 1 columns)
    x = 2.0 * cheb.points(N, L) / L - 1.0
    out = np.empty((N + 1, N + 1))
    for j in range(N + 1):
        out[:, j] = C.chebval(x, C.chebint(V[:, j], lbnd=-1.0)) * (L / 2.0)
    return out


def spatial_spectrum(scene: Scene, rest: ChebyshevRest3D, motion=None) -> np.ndarray:
    """Finite eigenvalues (1/s) of `spatial_pencil`, sorted by imaginary part."""
    from ..sim.linearize import _shift, pencil_eigenvalues
    A, B = spatial_pencil(scene, rest, motion)
    lam = pencil_eigenvalues(A, B, _shift(scene))[0]
    return lam[np.argsort(lam.imag)]


def least_stable(scene: Scene, rest: ChebyshevRest3D, band: float) -> complex:
    """The least stable eigenvalue below ``band`` (1/s), the neutral turn of a rod free to turn
    about its chord (the eigenvalue nearest zero) left out."""
    from ..sim.static3d import turns_freely
    lam = spatial_spectrum(scene, rest)
    lam = lam[np.abs(lam) < band]
    if turns_freely(scene) and lam.size:
        lam = np.delete(lam, int(np.argmin(np.abs(lam))))
    return complex(lam[int(np.argmax(lam.real))])
