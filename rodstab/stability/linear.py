"""Planar perturbation equations about a static equilibrium: the operators M, C, K.

A perturbation v = (theta1, x1, z1, nx1, nz1) e^{lambda t} of a `BaseState` solves the quadratic,
non-self-adjoint eigenproblem

    (lambda^2 M + lambda C + K) v = 0,

on the same Chebyshev grid, unknowns and rows as the static residual R(u) of ``base_state``:
the dynamics are R(u) = M u_tt + C u_t with

    nx-row:    (m L^4/EI) x_tt + (L^4/EI) (D_drag v)_x = nx' - q sin(theta)
    nz-row:    (m L^4/EI) z_tt + (L^4/EI) (D_drag v)_z = nz' - q cos(theta)
    theta-row: (I_m2 L^2/EI) theta_tt                 = theta'' + f1

(space dimensionless, time in seconds, so lambda is in 1/s), and therefore K = -dR/du, the
negative Jacobian of the static collocation residual.  The follower load's rotation with the
tangent, the tip follower condition and the pre-stress all enter through that Jacobian.  The
linearised Stokes drag about a state at rest is D_drag = zeta_n (I - t t^T) + zeta_t t t^T with
t = a3 of the base state, zeta_n = rho_f d Cn / 2 and zeta_t = pi rho_f d Ct / 2 (paper Eq. 7).
Morrison drag (Eq. 8) is quadratic in the velocity and linearises to zero about rest.  What that
implies: a Morrison scene has C = 0, the undamped spectrum of the same rod, so (i) a fold (a real
eigenvalue through zero: a static event) is exactly where it is with Stokes drag or none; (ii)
below any instability the eigenvalues lie on the imaginary axis - linear theory is marginal, and
the decay of small motions (amplitude-dependent, |v| v) is a nonlinear effect it cannot see;
(iii) an oscillatory loss of stability shows as flutter (two frequencies merging), not as a Hopf
point, and its load is the undamped one, not the Stokes one (damping can move it a finite amount:
the destabilising effect of small damping on follower-load systems).
End-condition rows carry no inertia or damping.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..scene import Scene
from .base_state import BaseState, Discretization

__all__ = ["Operators", "operators", "drag_coefficients"]


def drag_coefficients(scene: Scene) -> tuple[float, float]:
    """Linear (Stokes) drag per unit length (N s/m^2): (zeta_n, zeta_t); zeros for none/morrison."""
    drag = scene.drag
    if not drag.model.damps_at_rest:
        return 0.0, 0.0
    half = 0.5 * drag.fluid_density * scene.rod.diameter
    return half * drag.Cn, half * np.pi * drag.Ct


@dataclass(frozen=True)
class Operators:
    """The matrices of (lambda^2 M + lambda C + K) v = 0, each of shape (size, size).

    Attributes
    ----------
    M, C, K : ndarray
        Mass, damping and stiffness operators (space dimensionless, time in s).
    N : int
        Chebyshev degree; size = 5 (N + 1), blocks (theta, x, z, nx, nz).
    inertial, damped : bool
        Whether M and C are nonzero.
    """

    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    N: int
    inertial: bool
    damped: bool


def operators(scene: Scene, base: BaseState) -> Operators:
    """Assemble M, C, K about ``base`` (same N) for ``scene``'s rod, ends and drag law."""
    disc = Discretization(scene, base.N)
    q, P, e = disc.dimensionless(base.params)
    K = -disc.jacobian(base.u, q, P, e)
    n, n1, sl = disc.size, disc.n1, disc.sl
    rod = scene.rod
    L, EI = rod.length, rod.EI2
    M = np.zeros((n, n))
    C = np.zeros((n, n))
    m = rod.mass_per_length * L ** 4 / EI
    Im = rod.rotary_inertia[1] * L ** 2 / EI
    idx = np.arange(n1)
    # inertia: nx-row <- x, nz-row <- z, theta-row <- theta
    for row, col, coef in (("nx", "x", m), ("nz", "z", m), ("theta", "theta", Im)):
        if coef != 0.0:
            M[sl[row].start + idx, sl[col].start + idx] = coef
    zn, zt = drag_coefficients(scene)
    if max(zn, zt) > 0:
        t1, t3 = np.sin(base.theta), np.cos(base.theta)
        scale = L ** 4 / EI
        blocks = {("nx", "x"): zn + (zt - zn) * t1 * t1, ("nx", "z"): (zt - zn) * t1 * t3,
                  ("nz", "x"): (zt - zn) * t3 * t1, ("nz", "z"): zn + (zt - zn) * t3 * t3}
        for (row, col), vals in blocks.items():
            C[sl[row].start + idx, sl[col].start + idx] = scale * vals
    # end-condition rows are constraints, not dynamics
    M[disc.bc_rows] = 0.0
    C[disc.bc_rows] = 0.0
    return Operators(M=M, C=C, K=K, N=base.N, inertial=bool(np.any(M)), damped=bool(np.any(C)))
