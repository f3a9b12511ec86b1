"""Out-of-plane (bend-twist) stability of a planar equilibrium, by Chebyshev collocation.

Model
-----
About a planar base state (tangent angle theta, a1 = (cos, 0, -sin), a2 = e2, a3 = (sin, 0, cos),
curvature kappa = theta', internal force n0 = f1 a1 + f3 a3) a small motion is a displacement u,
a small rotation phi of the frame and a change dn of the internal force.  At linear order the
in-plane part (u along a1, a3; phi along a2) and the out-of-plane part decouple: the reflection
y -> -y through the plane of the base state is a symmetry of every scene.  The out-of-plane part
is the displacement u2 along e2, the rotations phi1 (about a1: out-of-plane bending) and phi3
(about a3: twist), the force N2 = dn . e2 and the moments

    M1 = EI1 (phi1' + kappa phi3) - EI2 kappa phi3,   M3 = GJ (phi3' - kappa phi1) + EI2 kappa phi1

(the change of the curvature is dk1 = phi1' + kappa phi3, dk3 = phi3' - kappa phi1; the base
moment EI2 kappa a2 is carried round by phi).  Linear and angular momentum and the kinematics
u' = phi x a3 give, with the compressive follower density F = q EI / L^3 tilting with a3
(its e2 component is +F phi1),

    m u2_tt + zeta_n u2_t = N2' + F phi1                          (force, e2)
    I1 phi1_tt            = M1' + kappa M3 - N2 - f3 phi1         (moment, a1)
    I3 phi3_tt            = M3' - kappa M1 + f1 phi1              (moment, a3)
    0                     = u2' + phi1                            (inextensible, unshearable)

(drag: linearised Stokes, zeta_n = rho_f d Cn / 2; Morrison's quadratic drag linearises to zero
about rest).  The base curvature couples bending to twist and the base shear f1 and tension f3
load the out-of-plane bending.  Space is in units of L, forces of EI2 / L^2 and time in seconds,
as in `rodstab.stability.linear`.

End conditions (three per end): clamped u2 = phi1 = phi3 = 0; pinned (the simulator's k = 0)
u2 = dk1 = dk3 = 0; free dk1 = dk3 = 0 and N2 = 0 (left) or N2 = P phi1 (right, the tip follower
P tilting with a3).  The phi1 and phi3 rows at both ends, the u2 row at s = 0 and the N2 row at
s = L are replaced by these.

Unknowns and rows are four blocks of N + 1: u2 / L, phi1, phi3, N2 L^2 / EI2.

Neutral mode
------------
For an isotropic section (EI1 = EI2) and a base state whose end tangents lie on the chord (e3,
e.g. clamped-clamped), turning the whole rod by alpha about the chord and each section back by
alpha about its own tangent restores the clamps and changes neither the bending nor the twist
energy, and the follower load turns with the rod: u2 = alpha x, phi1 = -alpha sin(theta),
phi3 = alpha (cos(theta) - 1), N2 = alpha n_x is an exact null vector of K at every load
(`neutral_mode`).  Its eigenvalue 0 is reported as neutral, not as a loss of stability.  Under
non-conservative loads the other real eigenvalue of that mode (the decay of a rotation about the
chord) can pass through zero: then 0 is a double eigenvalue, K y = -C x0 (damped; -M x0 undamped)
is solvable, and a steady rotation about the chord sets in (kind ``drift``).
"""
from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np

from ..errors import ConvergenceError, SceneError, UnresolvedSpectrum
from ..scene import Scene
from . import bifurcation, cheb
from . import defining
from .bifurcation import is_unstable
from .defining import real_vector
from .base_state import (BaseState, Discretization, continuation, equilibrium, load_path,
                         load_scale, secant_guess, solve_at)
from .eigen import (Spectrum, TrustPolicy, default_refinement, drift, eigenvalue_text,
                    eigenvalues)
from ..model import UNITS, end, out_of_plane_ends, time_scale
from .linear import Operators, drag_coefficients

__all__ = ["OutOfPlaneDiscretization", "operators", "neutral_mode", "has_neutral_mode",
           "deflate", "Deflation", "OutOfPlaneSpectrum",
           "spectrum", "CriticalPoint3D", "critical_load_out_of_plane", "critical_load_3d",
           "LoadFreeStability", "load_free_stability", "FAMILIES"]

FAMILIES = ("in-plane", "out-of-plane")
BLOCKS = ("u2", "phi1", "phi3", "n2")


class OutOfPlaneDiscretization:
    """Collocation operators and row layout of the out-of-plane problem at degree N.

    Unknown and row vectors are four blocks of N + 1: u2, phi1, phi3, n2 (dimensionless).
    """

    def __init__(self, scene: Scene, N: int):
        if N < 8:
            raise SceneError("numerics.chebyshev_points", f"must be >= 8, got {N}")
        self.scene, self.N, self.n1 = scene, N, N + 1
        self.size = 4 * self.n1
        self.s = cheb.points(N, 1.0)
        self.D = cheb.diff_matrix(N, 1.0)
        self.D2 = self.D @ self.D
        n1 = self.n1
        self.sl = {b: slice(k * n1, (k + 1) * n1) for k, b in enumerate(BLOCKS)}
        self.bc_rows = np.array([0, n1, n1 + N, 2 * n1, 2 * n1 + N, 3 * n1 + N])
        rod = scene.rod
        self.b1 = rod.EI1 / rod.EI2
        self.g = rod.GJ / rod.EI2
        # out of the plane a hinge holds the turn like a clamp
        self.left_end, self.right_end = out_of_plane_ends(scene)

    def split(self, v: np.ndarray):
        """The four fields (u2, phi1, phi3, n2) of a vector, each (N+1,) (views)."""
        return [v[self.sl[b]] for b in BLOCKS]

    def resample(self, v: np.ndarray, N_from: int) -> np.ndarray:
        """A vector on an N_from grid, interpolated onto this grid."""
        P = cheb.interp_matrix(N_from, 1.0, self.s)
        return np.concatenate([P @ f for f in np.split(v, 4)])

    def base_fields(self, base: BaseState):
        """Dimensionless (theta, kappa, f1, f3, nx) of a base state on this grid."""
        disc = Discretization(self.scene, base.N)
        th, x, z, nx, nz = disc.split(base.u)
        if base.N != self.N:
            P = cheb.interp_matrix(base.N, 1.0, self.s)
            th, nx, nz = P @ th, P @ nx, P @ nz
        c, s_ = np.cos(th), np.sin(th)
        return th, self.D @ th, nx * c - nz * s_, nx * s_ + nz * c, nx

    def stiffness(self, base: BaseState) -> np.ndarray:
        """K = -dR/dv of the static out-of-plane residual, shape (size, size)."""
        q, P, _ = Discretization(self.scene, base.N).dimensionless(base.params)
        th, kap, f1, f3, _ = self.base_fields(base)
        D, I = self.D, np.eye(self.n1)
        b1, g = self.b1, self.g
        K_ = np.diag(kap)
        Z = np.zeros((self.n1, self.n1))
        # M1 = b1 phi1' + (b1 - 1) kappa phi3,  M3 = g phi3' + (1 - g) kappa phi1
        M1_p1, M1_p3 = b1 * D, (b1 - 1.0) * K_
        M3_p1, M3_p3 = (1.0 - g) * K_, g * D
        R = np.block([
            [D, I, Z, Z],                                                       # u2' + phi1
            [Z, D @ M1_p1 + K_ @ M3_p1 - np.diag(f3), D @ M1_p3 + K_ @ M3_p3, -I],   # a1 moment
            [Z, D @ M3_p1 - K_ @ M1_p1 + np.diag(f1), D @ M3_p3 - K_ @ M1_p3, Z],    # a3 moment
            [Z, q * I, Z, D],                                                   # e2 force
        ])
        R[self.bc_rows] = self._bc_rows(kap, P, M1_p1, M1_p3, M3_p1, M3_p3)
        return -R

    def _bc_rows(self, kap, P, M1_p1, M1_p3, M3_p1, M3_p3) -> np.ndarray:
        N = self.N
        G = np.zeros((6, self.size))
        col = {b: self.sl[b].start for b in BLOCKS}
        # rows: u2@0, phi1@0, phi1@N, phi3@0, phi3@N, n2@N (same order as bc_rows)
        for cond, i, (r_a, r_b) in ((self.left_end, 0, (1, 3)), (self.right_end, N, (2, 4))):
            if cond.clamps:
                G[r_a, col["phi1"] + i] = 1.0
                G[r_b, col["phi3"] + i] = 1.0
            else:  # pinned or free: curvature change zero (moment-free about a1 and a3)
                G[r_a, self.sl["phi1"]] = self.D[i]
                G[r_a, col["phi3"] + i] = kap[i]
                G[r_b, self.sl["phi3"]] = self.D[i]
                G[r_b, col["phi1"] + i] = -kap[i]
        if self.left_end.free:
            G[0, col["n2"]] = 1.0
        else:
            G[0, col["u2"]] = 1.0
        if self.right_end.free:
            G[5, col["n2"] + N] = 1.0
            G[5, col["phi1"] + N] = -P
        else:
            G[5, col["u2"] + N] = 1.0
        return G


def operators(scene: Scene, base: BaseState, N: int | None = None) -> Operators:
    """M, C, K of the out-of-plane problem (lambda^2 M + lambda C + K) v = 0 about ``base``.

    Parameters
    ----------
    scene : Scene
        Rod, ends and drag (the loads are those of ``base.params``).
    base : BaseState
        Planar equilibrium; its grid is used unless ``N`` is given (then it is interpolated).

    Returns
    -------
    Operators
        Shape (4 (N+1), 4 (N+1)) each; blocks (u2, phi1, phi3, n2).
    """
    disc = OutOfPlaneDiscretization(scene, base.N if N is None else N)
    K = disc.stiffness(base)
    n, n1, sl = disc.size, disc.n1, disc.sl
    rod = scene.rod
    L, EI = rod.length, rod.EI2
    M = np.zeros((n, n))
    C = np.zeros((n, n))
    idx = np.arange(n1)
    Im = rod.rotary_inertia if rod.mass_per_length > 0 else np.zeros(3)
    for row, coef in (("n2", rod.mass_per_length * L ** 4 / EI), ("phi1", Im[0] * L ** 2 / EI),
                      ("phi3", Im[2] * L ** 2 / EI)):
        if coef != 0.0:
            M[sl[row].start + idx, sl[{"n2": "u2"}.get(row, row)].start + idx] = coef
    zn, _ = drag_coefficients(scene)
    if zn > 0:
        # the out-of-plane velocity is normal to the tangent: only the normal coefficient acts
        C[sl["n2"].start + idx, sl["u2"].start + idx] = zn * L ** 4 / EI
    M[disc.bc_rows] = 0.0
    C[disc.bc_rows] = 0.0
    return Operators(M=M, C=C, K=K, N=disc.N, inertial=bool(np.any(M)), damped=bool(np.any(C)))


def has_neutral_mode(scene: Scene, base: BaseState) -> bool:
    """Whether the rotation about the chord is a symmetry of this scene and base state.

    Pinned-pinned: always (a rigid rotation moves no held quantity).  With a clamped end: only
    for an isotropic section (EI1 = EI2) whose clamped end tangents lie on the chord.  A hinged
    end holds its turn out of the plane as a clamp does (`rodstab.model.ENDS`).
    """
    ends = out_of_plane_ends(scene)
    if any(e.free for e in ends):
        return False
    if all(e.pins for e in ends):
        return True
    rod = scene.rod
    if abs(rod.EI1 - rod.EI2) > 1e-12 * rod.EI2:
        return False
    ok = [abs(th) < 1e-9 for th, e in zip((base.theta[0], base.theta[-1]), ends) if e.clamps]
    return all(ok)


def neutral_mode(scene: Scene, base: BaseState, N: int | None = None) -> np.ndarray | None:
    """The exact null vector of K implied by rotation about the chord, or None.

    Returns
    -------
    x0 : ndarray, shape (4 (N+1),) or None
        (u2, phi1, phi3, n2) = (x / L, -sin theta, cos theta - 1, n_x L^2 / EI2), unit 2-norm;
        None when the scene has no such symmetry (anisotropic section, free end, end tangents
        off the chord).
    """
    if not has_neutral_mode(scene, base):
        return None
    disc = OutOfPlaneDiscretization(scene, base.N if N is None else N)
    th, _, _, _, nx = disc.base_fields(base)
    dbase = Discretization(scene, base.N)
    x = dbase.split(base.u)[1]
    if base.N != disc.N:
        x = cheb.interp_matrix(base.N, 1.0, disc.s) @ x
    if all(e.pins for e in out_of_plane_ends(scene)):
        phi3 = np.cos(th)  # plain rigid rotation: nothing holds the end frames
    else:
        # rigid rotation, then each section back about its own tangent (restores the clamps)
        phi3 = np.cos(th) - 1.0
    v = np.concatenate([x, -np.sin(th), phi3, nx])
    return v / np.linalg.norm(v)


# -- deflation of the neutral mode ---------------------------------------------------------------

@dataclass(frozen=True)
class Deflation:
    """The neutral mode removed from a pencil (see `deflate`).

    Attributes
    ----------
    x0 : ndarray, shape (n,)
        Neutral mode (unit).
    pivot : int
        The unknown whose column carries the neutral amplitude (x0[pivot] != 0).
    removed : int
        Zero eigenvalues removed (2 for an undamped problem, else 1).
    power : int
        x = (xi[pivot] / lambda**power) x0 + xi with xi[pivot] set to 0 maps a deflated mode
        back to a physical one.
    """

    x0: np.ndarray
    pivot: int
    removed: int
    power: int

    def expand(self, xi: np.ndarray, lam: complex) -> np.ndarray:
        """Physical mode (n,) of a deflated mode xi (n,) with eigenvalue lam != 0."""
        x = np.array(xi, dtype=complex if np.iscomplexobj(xi) or np.iscomplexobj(lam) else float)
        a = x[self.pivot] / lam ** self.power
        x[self.pivot] = 0.0
        return x + a * self.x0

    def chain(self, xi: np.ndarray) -> np.ndarray:
        """y = z / xi[pivot] of a kernel vector xi of K~ (the drift's Jordan vector, K y = -B x0)."""
        z = np.array(xi, dtype=float)
        a = z[self.pivot]
        z[self.pivot] = 0.0
        return z / a


def deflate(ops: Operators, x0: np.ndarray, pivot: int | None = None):
    """Remove the exact zero eigenvalue(s) of the neutral mode x0 (K x0 = 0) from the pencil.

    Write x = a x0 + z with z[pivot] = 0.  Then P(lambda) x = a lambda (lambda M + C) x0
    + P(lambda) z, so det P = lambda det G, where G is P with its column ``pivot`` replaced by
    (lambda M + C) x0, acting on xi = z + lambda a e_pivot: again a quadratic pencil, with every
    eigenvalue of P except the neutral 0 (M~, C~, K~ are M, C, K with that column set to 0,
    M x0 and C x0).  Undamped (C = 0): P x0 = lambda^2 M x0 and the column of K~ is M x0
    (the double zero goes); overdamped (M = 0): the column of K~ is C x0.  Replacing one column
    keeps the pencil as sparse and as well scaled as it was (an orthogonal complement would mix
    the light torsion rows into all others and spoil the real parts of fast modes).

    K~ is singular exactly where K y = -B x0 (B = C, or M undamped) is solvable: the drift
    point, where the neutral eigenvalue becomes double; or where K gets a second null vector
    (divergence: then the pivot component of the kernel vector vanishes).

    Returns
    -------
    ops : Operators
        The deflated pencil, shape (n, n) each.
    deflation : Deflation
    """
    pivot = int(np.argmax(np.abs(x0[:ops.N + 1]))) if pivot is None else pivot
    M, C, K = ops.M.copy(), ops.C.copy(), ops.K.copy()
    if ops.inertial and ops.damped:
        M[:, pivot], C[:, pivot], K[:, pivot] = 0.0, ops.M @ x0, ops.C @ x0
        removed, power = 1, 1
    elif ops.inertial:
        M[:, pivot], K[:, pivot] = 0.0, ops.M @ x0
        removed, power = 2, 2
    else:
        C[:, pivot], K[:, pivot] = 0.0, ops.C @ x0
        removed, power = 1, 1
    out = Operators(M=M, C=C, K=K, N=ops.N, inertial=ops.inertial, damped=ops.damped)
    return out, Deflation(x0=x0, pivot=pivot, removed=removed, power=power)


# -- spectra ------------------------------------------------------------------------------------

@dataclass(frozen=True)
class OutOfPlaneSpectrum(Spectrum):
    """Out-of-plane eigenvalues of a base state at N, checked against N2, the neutral removed.

    Attributes
    ----------
    eigenvalues : ndarray, shape (k,), complex
        Finite eigenvalues (1/s) other than the neutral ones, least stable first.
    modes : ndarray, shape (4 (N+1), k), complex
        Modes (u2/L, phi1, phi3, n2 L^2/EI2) on the N grid, unit 2-norm.
    N, N2 : int
    drift : ndarray, shape (k,)
        Relative distance to the nearest eigenvalue at N2.
    trusted : ndarray of bool, shape (k,)
        drift < drift_tol.
    drift_tol, rate, runtime_s : float
        Trust threshold, 1/T (1/s), wall time.
    neutral_eigenvalues : ndarray, shape (m,)
        The symmetry's eigenvalues (m = 0 without a neutral mode, 1 damped or overdamped, 2
        undamped): exactly 0, by construction; they are no loss of stability.
    neutral_mode : ndarray, shape (4 (N+1),) or None
    neutral_residual : float
        |K x0| / |K| for the analytic neutral mode (nan without one): a check of the operator.
    """

    neutral_eigenvalues: np.ndarray
    neutral_mode: np.ndarray | None
    neutral_residual: float


def _pencil(scene: Scene, base: BaseState, pivot: int | None = None):
    """(deflated or plain operators, Deflation or None, plain operators, pivot)."""
    ops = operators(scene, base)
    x0 = neutral_mode(scene, base)
    if x0 is None:
        return ops, None, ops, None
    if pivot is None:
        # the u2 column at the largest chord distance: replacing a displacement column keeps
        # the light rotation (torsion) rows untouched, whose fast modes lose their real parts
        # to rounding otherwise
        pivot = int(np.argmax(np.abs(x0[:base.N + 1])))
    dops, defl = deflate(ops, x0, pivot)
    return dops, defl, ops, pivot


def tracker_trust(drift_tol: float = 1e-6) -> TrustPolicy:
    """The trust policy of the out-of-plane searches (`OutOfPlaneTracker`): slow modes trusted
    to `SLOW_DRIFT_TOL`, real parts below `ROUNDING_GUARD` |lambda| taken as rounding, growth
    confirmed at N2."""
    return TrustPolicy(drift_tol=drift_tol, slow_drift_tol=SLOW_DRIFT_TOL,
                       rounding_guard=ROUNDING_GUARD, confirm=True)


def spectrum(scene: Scene, base: BaseState | None = None, *, N: int | None = None,
             N2: int | None = None, drift_tol: float = 1e-6,
             trust: TrustPolicy | None = None) -> OutOfPlaneSpectrum:
    """Out-of-plane spectrum about ``base`` (default: the scene's planar equilibrium).

    Parameters
    ----------
    scene : Scene
    base : BaseState, optional
        Planar equilibrium at resolution N (re-solved at N2 for the drift test).
    N, N2 : int, optional
        Defaults ``scene.numerics.chebyshev_points`` (or base.N) and 1.5 N.
    drift_tol : float
        Largest relative drift of a trusted eigenvalue.
    trust : TrustPolicy, optional
        Default: the drift test alone, ``TrustPolicy(drift_tol)``; `tracker_trust` is the
        policy of the critical-load searches.

    Returns
    -------
    OutOfPlaneSpectrum
    """
    t0 = time.perf_counter()
    if base is None:
        base = equilibrium(scene, N=N)
    N2 = default_refinement(base.N) if N2 is None else N2
    base2 = solve_at(scene, {}, base, N=N2)
    rate = 1.0 / time_scale(scene)
    dops, defl, ops, _ = _pencil(scene, base)
    lam, V = eigenvalues(dops)
    lam2, _ = eigenvalues(_pencil(scene, base2)[0], vectors=False)
    d = drift(lam, lam2, rate)
    res, x0, zeros = np.nan, None, np.zeros(0)
    if defl is not None:
        x0 = defl.x0
        res = float(np.linalg.norm(ops.K @ x0) / np.linalg.norm(ops.K))
        zeros = np.zeros(defl.removed, complex)
        safe = np.where(np.abs(lam) > 0, lam, 1.0)
        V = np.stack([defl.expand(V[:, j], safe[j]) for j in range(lam.size)], axis=1) \
            if lam.size else V
        V = V / np.linalg.norm(V, axis=0)
    trust = TrustPolicy(drift_tol=drift_tol) if trust is None else trust
    return OutOfPlaneSpectrum(eigenvalues=lam, modes=V, N=base.N, N2=N2, drift=d,
                              trusted=trust.trusted(lam, lam2, rate), neutral_eigenvalues=zeros,
                              neutral_mode=x0, neutral_residual=res, drift_tol=drift_tol,
                              rate=rate, runtime_s=time.perf_counter() - t0, trust=trust)


# -- critical points ----------------------------------------------------------------------------

@dataclass(frozen=True)
class CriticalPoint3D(bifurcation.CriticalPoint):
    """The first loss of stability over the in-plane and out-of-plane families.

    Attributes
    ----------
    param, value, units, kind, frequency, error_estimate, runtime_s, N, N_coarse, value_coarse,
    dimensionless, newton_iterations, residual
        As in `rodstab.stability.CriticalPoint`; ``kind`` may also be ``drift`` (a real
        eigenvalue through zero by way of the symmetry's neutral mode: onset of steady rotation
        about the chord).
    family : str
        ``in-plane`` or ``out-of-plane``: the family that loses stability first.
    mode : ndarray
        Critical mode at N_coarse (in-plane: 5 blocks; out-of-plane: 4 blocks u2, phi1, phi3,
        n2; for ``drift`` the generalized vector y of K y = -C x0, the shape change that comes
        with the rotation).
    other : Mapping
        The other family's first loss (``value``, ``kind``, ``frequency``), or
        ``{"value": None, "reason": ...}`` when it has none before the first one (e.g. the
        planar branch ends at the in-plane fold first).
    """

    family: str = "in-plane"
    other: Mapping = field(default_factory=dict)

    def __post_init__(self):
        super().__post_init__()
        if self.family not in FAMILIES:
            raise ValueError(f"family must be one of {FAMILIES}, got {self.family!r}")

    def to_dict(self) -> dict:
        """The `rodstab critical` JSON keys, with ``family`` and the other family's result."""
        return {**super().to_dict(), "family": self.family, "state": "planar",
                "other_family": dict(self.other)}


class OutOfPlaneBranch:
    """Planar base states along one load (dimensionless p) and their deflated out-of-plane
    operators.  A `rodstab.stability.defining.Branch`.

    Duck-types the branch of `rodstab.stability.bifurcation` (``ops``, ``dops``) so that its
    Hopf and flutter defining systems are reused unchanged.
    """

    def __init__(self, scene: Scene, param: str, N: int, start: BaseState | None = None):
        self.scene, self.param, self.N = scene, param, N
        self.scale = load_scale(scene, param)
        first = start if start is not None else equilibrium(scene, N=N)
        if first.N != N:
            first = solve_at(scene, {}, first, N=N)
        self.cache: dict[float, BaseState] = load_path(scene, param, N, first)
        self.pivot = _pencil(scene, first)[3]

    def state(self, p: float) -> BaseState:
        if p in self.cache:
            return self.cache[p]
        near = min(self.cache, key=lambda k: abs(k - p))
        # natural-parameter Newton: a failure means the planar branch ended at a fold
        st = solve_at(self.scene, {self.param: p * self.scale}, secant_guess(self.cache, p),
                      N=self.N)
        if np.max(np.abs(st.theta - self.cache[near].theta)) > 0.3:
            # Newton past the fold can land on a far-away branch (another mode): not ours
            raise ConvergenceError("planar branch jumped (past a fold)", time=None,
                                   iteration=st.newton_iterations, residual=st.residual)
        if len(self.cache) > 64:
            self.cache.pop(next(iter(self.cache)))
        self.cache[p] = st
        return st

    def pencil(self, p: float):
        return _pencil(self.scene, self.state(p), self.pivot)

    def ops(self, p: float) -> Operators:
        return self.pencil(p)[0]

    def dops(self, p: float):
        h = 1e-6 * max(1.0, abs(p))
        a, b = self.ops(p + h), self.ops(p - h)
        return (a.K - b.K) / (2 * h), (a.C - b.C) / (2 * h)


#: real parts below this fraction of |lambda| are rounding: the undamped torsion modes of a
#: clamped-pinned rod (|lambda| ~ 5.6e3 rad/s, no drag on spin) show Re ~ +7e-6 = 1.3e-9 |lambda|
ROUNDING_GUARD = 1e-8
#: drift (absolute, in units of the rate 1/T) up to which a slow out-of-plane mode is trusted
SLOW_DRIFT_TOL = 1e-3


class OutOfPlaneTracker:
    """Trusted out-of-plane spectra (neutral mode removed) along a load, at N and N2.  A
    `rodstab.stability.defining.Tracker`."""

    def __init__(self, scene, param, N, N2, drift_tol, start=None):
        self.lo = OutOfPlaneBranch(scene, param, N, start)
        self.hi = OutOfPlaneBranch(scene, param, N2, self.lo.state(next(iter(self.lo.cache))))
        self.rate = 1.0 / time_scale(scene)
        self.drift_tol = drift_tol
        self.trust = tracker_trust(drift_tol)
        self.scene = scene
        self.resolved_once = False      # a full (N and N2) spectrum was computed
        # a second symmetry mode left after the deflation (the rigid out-of-plane turn about
        # a pin of a straight rod): exactly neutral at every load, no loss of stability; a
        # real eigenvalue meeting it is a drift (`defining.drift_point`)
        lam0, _ = eigenvalues(self.lo.ops(next(iter(self.lo.cache))), vectors=False)
        self.neutral = int(np.sum(np.abs(lam0) < 1e-8 * self.rate))
        self._growth = {}               # full (two-resolution) growths by load

    def spectrum(self, p, with_fine: bool = False):
        lam, V = eigenvalues(self.lo.ops(p))
        if self.neutral:
            keep = bifurcation.not_neutral(lam, self.neutral, self.rate)
            lam, V = lam[keep], V[:, keep]
        lam2, _ = eigenvalues(self.hi.ops(p), vectors=False)
        # slow modes (|lambda| below the rate) are kept up to an absolute drift of
        # SLOW_DRIFT_TOL x rate: the drift mode near a fold converges more slowly in N than the
        # base state (2e-5 at N = 32, L_ee/L = 0.75)
        ok = self.trust.trusted(lam, lam2, self.rate)
        if not with_fine:
            return lam[ok], V[:, ok]
        near = lam2[np.argmin(np.abs(lam[ok][:, None] - lam2[None, :]), axis=1)] \
            if lam2.size else lam[ok]
        return lam[ok], V[:, ok], near

    def growth(self, p):
        """(growth, eigenvalue, deflated mode): the largest Re(lambda) T both resolutions show.

        The relative drift test trusts a weakly damped torsion mode (~1e3 rad/s) whose real
        part, ~1e-8 of its modulus, is not resolved at N = 32; an instability is only taken
        where the nearest eigenvalue at N2 shows it too, and above `ROUNDING_GUARD` |lambda|.
        """
        if p in self._growth:
            return self._growth[p]
        screened = bifurcation.screened_growth(self, p)
        if screened is not None:
            return screened
        lam, V, near = self.spectrum(p, with_fine=True)
        self.resolved_once = True
        if lam.size == 0:
            raise UnresolvedSpectrum(f"no out-of-plane eigenvalue agrees between N = "
                                     f"{self.lo.N} and {self.hi.N} (unresolved at this N)",
                                     N=self.lo.N)
        g = self.trust.growth(lam, near, self.rate)
        k = int(np.argmax(g))
        self._growth[p] = (g[k], lam[k], V[:, k])
        return self._growth[p]


def _real_system(branch: OutOfPlaneBranch, x_guess: np.ndarray, p0: float):
    """Real crossing of the deflated pencil: K~ xi = 0, c . xi = 1 (unknowns xi, p).

    With a neutral mode K~ xi = 0 reads K z = -a B x0 (a = xi[pivot], z = xi with that entry
    zeroed): for a != 0 this is the drift condition (K y = -B x0 solvable, y = z / a: a Jordan
    chain on the neutral mode), for a = 0 a second null vector of K (divergence).  Without a
    neutral mode it is K x = 0.
    """
    n = x_guess.size
    z, its, res = defining.null_vector_system(branch, x_guess, p0)
    xi, p = z[:n], z[n]
    defl = branch.pencil(p)[1]
    if defl is not None and abs(xi[defl.pivot]) > 1e-6 * np.linalg.norm(xi):
        mode, kind = defl.chain(xi), "drift"
    else:
        mode, kind = xi, "divergence"
    return {"p": p, "frequency": 0.0, "mode": mode, "xi": xi, "iterations": its,
            "residual": res, "kind": kind}


#: bisections of a bracket before its defining system is solved: a real crossing (drift,
#: divergence) converges from two, a complex one (Hopf, flutter) needs the closer start of six
#: (measured: the cantilever's Hopf took twice as long from three)
REAL_BISECTIONS, COMPLEX_BISECTIONS = 2, 6


def _locate_out(tracker: OutOfPlaneTracker, p_a: float, p_b: float,
                bisections: int | None = None):
    """Narrow [p_a stable, p_b unstable] (by ``bisections``, else by the kind of crossing:
    `REAL_BISECTIONS`, `COMPLEX_BISECTIONS`), classify and solve the defining system."""
    p_a, p_b = bifurcation.narrow_bracket(tracker, p_a, p_b, bisections or REAL_BISECTIONS)
    lam_b = tracker.growth(p_b)[1]
    if bisections is None and abs(lam_b.imag) >= 1e-6 * max(abs(lam_b), tracker.rate):
        p_a, p_b = bifurcation.narrow_bracket(tracker, p_a, p_b,
                                              COMPLEX_BISECTIONS - REAL_BISECTIONS)
    found = _solve_bracketed(tracker, p_a, p_b)
    found["bracket"] = (p_a, p_b)
    return found


def _solve_bracketed(tracker: OutOfPlaneTracker, p_a: float, p_b: float):
    """Classify the crossing in [p_a stable, p_b unstable] and solve its defining system."""
    g_a, lam_a, _ = tracker.growth(p_a)
    g_b, lam_b, x_b = tracker.growth(p_b)
    p0 = p_a + (p_b - p_a) * (-g_a) / (g_b - g_a + 1e-300)
    branch = tracker.lo
    o = branch.ops(p_b)
    if abs(lam_b.imag) < 1e-6 * max(abs(lam_b), tracker.rate):
        if tracker.neutral:
            return defining.drift_point(branch, tracker.neutral, tracker.rate, p_a, p_b)
        return _real_system(branch, real_vector(x_b), p0)
    if o.damped or not o.inertial:
        out = defining.hopf_point(branch, x_b, abs(lam_b.imag), p0)
        out["kind"] = "hopf"
        return out
    return defining.flutter_from_bracket(branch, tracker, p_a, p_b, lam_b)


def _sweep(tracker: OutOfPlaneTracker, p: float, h: float, max_step: float, load_max: float):
    """Step the load from p until an out-of-plane eigenvalue is unstable at both resolutions.

    Returns (p_stable, p_unstable, reason, at_fold): p_unstable is None, with a reason, when
    load_max is passed first or the planar branch ends (a fold: ``at_fold``).
    """
    g, _, _ = tracker.growth(p)
    if is_unstable(g):
        return None, p, "unstable out of plane at the start of the sweep", False
    while True:
        if p >= load_max:
            return p, None, (f"stable out of plane up to {tracker.lo.param} = "
                             f"{load_max * tracker.lo.scale:.6g} {UNITS[tracker.lo.param]}"), False
        # the last step ends on load_max itself, so that the whole range is tested
        p_new = min(p + h, load_max)
        try:
            g_new, _, _ = tracker.growth(p_new)
        except ConvergenceError:
            if h > 1e-3 * max(1.0, p):
                h *= 0.25
                continue
            return p, None, (f"the planar branch ends (fold) near {p * tracker.lo.scale:.6g} "
                             f"before any out-of-plane loss"), True
        if is_unstable(g_new):
            return p, p_new, "", False
        p, h = p_new, min(1.25 * h, max_step)


#: relative distances below an in-plane fold at which `_near_fold` tests the out-of-plane
#: spectrum: the sweep's natural-parameter Newton stops ~1e-3 of the load short of a fold, and
#: at L_ee/L ~ 0.7-0.75 the drift of the paper's rod lies closer than that (within 4e-4)
NEAR_FOLD_GAPS = (3e-3, 1e-3, 3e-4, 1e-4, 3e-5)


def _near_fold(tracker: OutOfPlaneTracker, p_from: float, p_fold: float):
    """Out-of-plane crossing in the last stretch of the planar branch below an in-plane fold.

    The base states at p_fold (1 - gap), gap in `NEAR_FOLD_GAPS`, are reached by pseudo-arclength
    continuation from the sweep's last stable state ``p_from`` (natural-parameter Newton loses
    its way that close to the fold) and put into the tracker's caches; where the growth changes
    sign the crossing is located as in the sweep (`_locate_out`).  Returns its dict, or None
    when the out-of-plane family is still stable at the smallest gap.
    """
    scale = tracker.lo.scale
    param = tracker.lo.param
    scene = tracker.scene
    base_lo, base_hi = tracker.lo.state(p_from), tracker.hi.state(p_from)
    p_prev = p_from
    if is_unstable(tracker.growth(p_from)[0]):
        return None
    for gap in NEAR_FOLD_GAPS:
        p = p_fold * (1.0 - gap)
        if p <= p_prev:
            continue
        base_lo = continuation(scene, param, p * scale, base_lo)
        base_hi = continuation(scene, param, p * scale, base_hi)
        tracker.lo.cache[p], tracker.hi.cache[p] = base_lo, base_hi
        if is_unstable(tracker.growth(p)[0]):
            return _locate_out(tracker, p_prev, p)
        p_prev = p
    return None


def critical_load_out_of_plane(scene: Scene, param: str | None = None, *, N: int | None = None,
                               N_refine: int | None = None, step: float = 1.0,
                               max_step: float = 8.0, load_max: float = 2000.0,
                               drift_tol: float = 1e-6, fold_at: float | None = None,
                               rtol: float | None = None) -> CriticalPoint3D:
    """First out-of-plane loss of stability of the planar branch as a follower load grows.

    The sweep follows the least stable trusted out-of-plane eigenvalue (neutral mode deflated)
    from zero load; the crossing is classified (``hopf``, ``flutter``, ``divergence``,
    ``drift``) and located by Newton on its defining system, then again at ``N_refine``.
    Parameters are those of `rodstab.stability.critical_load`; ``fold_at`` (dimensional), the
    load of an in-plane fold that ends the planar branch, lets the search test the last
    stretch below it, down to 3e-5 of the load (`_near_fold`), which the sweep cannot reach;
    without it the fold is located (`rodstab.stability.critical_load`) when the sweep ends at
    one.

    Raises
    ------
    ConvergenceError
        When the planar branch ends at a fold, or ``load_max`` is reached, before any
        out-of-plane eigenvalue crosses, or when the state is already unstable at zero load.
    """
    t0 = time.perf_counter()
    param = bifurcation.default_param(scene) if param is None else param
    if param not in UNITS:
        raise SceneError("param", f"must be tip_follower | follower_density, got {param!r}")
    bifurcation.check_determinate(scene)
    N, rtol = bifurcation.spectral_numerics(scene, N, rtol)
    scene0 = scene.with_values(**{f"loads.{param}": 0.0})
    opts = dict(step=step, max_step=max_step, load_max=load_max, drift_tol=drift_tol)
    cp, _ = bifurcation.at_resolution(
        scene0, N, rtol,
        lambda n: (_out_of_plane_at(scene, scene0, param, n, N_refine, fold_at, t0, **opts), None))
    return dataclasses.replace(cp, rtol=None if N is not None else rtol)


def _out_of_plane_at(scene: Scene, scene0: Scene, param: str, N: int, N_refine: int | None,
                     fold_at: float | None, t0: float, *, step: float, max_step: float,
                     load_max: float, drift_tol: float) -> CriticalPoint3D:
    """`critical_load_out_of_plane` at the fixed resolution N."""
    N_refine = N + 16 if N_refine is None else N_refine
    tracker = OutOfPlaneTracker(scene0, param, N, default_refinement(N), drift_tol)
    p_a, p_b, reason, at_fold = _sweep(tracker, 0.0, step, max_step, load_max)
    scale = tracker.lo.scale
    if p_a is None:
        _, lam0, _ = tracker.growth(0.0)
        raise bifurcation.UnstableAtRest(
            f"the planar equilibrium is already unstable out of its plane at {param} = 0: "
            f"eigenvalue {eigenvalue_text(lam0)}", lam0, N)
    if at_fold and fold_at is None:
        ip = bifurcation.critical_load(scene, param, N=N, N_refine=N_refine)
        fold_at = ip.value if ip.kind == "fold" else None
    if at_fold and fold_at is not None:
        near = _near_fold(tracker, p_a, fold_at / scale)
        if near is not None:
            fine_tr = OutOfPlaneTracker(scene0, param, N_refine, default_refinement(N_refine),
                                  drift_tol, start=tracker.lo.state(p_a))
            fine = _near_fold(fine_tr, p_a, fold_at / scale)
            if fine is not None:
                return _point(param, near, fine, N, N_refine, scale, t0)
        reason += f"; stable out of plane up to {NEAR_FOLD_GAPS[-1]:g} below the fold"
    if p_b is None:
        # a physical outcome (stable up to load_max, or the planar branch ends first)
        raise bifurcation.NoInstability(reason)
    found = _locate_out(tracker, p_a, p_b)
    # refinement: the same search at N_refine in the sweep's bracket, whose ends the planar
    # branch is known to reach (a bracket widened upwards can pass an in-plane fold)
    fine_tr = OutOfPlaneTracker(scene0, param, N_refine, default_refinement(N_refine), drift_tol,
                          start=tracker.lo.state(p_a))
    # the coarse location's narrowed bracket, widened by its width on each side, seeds the
    # fine one (two bisections instead of six); the sweep's bracket if the fine crossing is not
    # in it
    na, nb = found["bracket"]
    lo, hi = max(na - (nb - na), p_a), min(nb + (nb - na), p_b)
    if not is_unstable(fine_tr.growth(lo)[0]) and is_unstable(fine_tr.growth(hi)[0]):
        fine = _locate_out(fine_tr, lo, hi, bisections=2)
        return _point(param, found, fine, N, N_refine, scale, t0)
    lo = p_a
    for _ in range(8):
        if not is_unstable(fine_tr.growth(lo)[0]):
            break
        lo = max(lo - max(p_b - p_a, 1e-3 * max(1.0, p_a)), 0.0)
    if not is_unstable(fine_tr.growth(p_b)[0]):
        raise ConvergenceError(f"out-of-plane crossing in [{p_a:.6g}, {p_b:.6g}] (x "
                               f"{scale:.4g}) at N = {N} but not at N = {N_refine}")
    fine = _locate_out(fine_tr, lo, p_b)
    return _point(param, found, fine, N, N_refine, scale, t0)


def _point(param, found, fine, N, N_refine, scale, t0) -> CriticalPoint3D:
    """The out-of-plane critical point from the searches at N (``found``) and N_refine."""
    if fine["kind"] != found["kind"]:
        raise ConvergenceError(f"{found['kind']} at N = {N} but {fine['kind']} at "
                               f"N = {N_refine}")
    return CriticalPoint3D(param=param, value=float(fine["p"] * scale),
                           units=UNITS[param], kind=found["kind"],
                           family="out-of-plane", frequency=float(fine["frequency"]),
                           error_estimate=bifurcation.error_bar(fine["p"], found["p"], scale),
                           runtime_s=time.perf_counter() - t0, N=N_refine, N_coarse=N,
                           value_coarse=float(found["p"] * scale),
                           dimensionless=float(fine["p"]),
                           newton_iterations=int(found["iterations"]),
                           residual=float(found["residual"]), mode=found["mode"])


def out_of_plane_before(scene: Scene, inplane: bifurcation.CriticalPoint, *,
                        N: int | None = None, N_refine: int | None = None,
                        load_max: float = 2000.0, **kwargs):
    """The out-of-plane first loss of the planar branch, searched up to just past the in-plane
    critical point ``inplane`` (and through the last stretch below it when it is a fold).

    Returns (`CriticalPoint3D`, "") or (None, the reason no out-of-plane loss was found).
    ``kwargs`` as in `critical_load_out_of_plane`.
    """
    t0 = time.perf_counter()
    try:
        cp = critical_load_out_of_plane(
            scene, inplane.param, N=N, N_refine=N_refine,
            load_max=min(load_max, 1.001 * inplane.dimensionless),
            fold_at=inplane.value if inplane.kind == "fold" else None, **kwargs)
        return cp, ""
    except bifurcation.UnstableAtRest as exc:
        return at_rest_point(inplane.param, exc, "out-of-plane", t0), str(exc)
    except ConvergenceError as exc:
        return None, str(exc)


def at_rest_point(param: str, exc: "bifurcation.UnstableAtRest", family: str,
                  t0: float) -> CriticalPoint3D:
    """The answer for an equilibrium already unstable at zero load: value 0, the kind of the
    unstable eigenvalue (``divergence`` real, ``hopf`` complex), ``stable_at_zero`` False."""
    lam = exc.eigenvalue
    real = abs(lam.imag) < 1e-6 * max(abs(lam), 1e-300)
    return CriticalPoint3D(param=param, value=0.0, units=UNITS[param],
                           kind="divergence" if real else "hopf", family=family,
                           frequency=0.0 if real else abs(lam.imag), error_estimate=0.0,
                           runtime_s=time.perf_counter() - t0, N=exc.N, N_coarse=exc.N,
                           value_coarse=0.0, dimensionless=0.0, newton_iterations=0,
                           residual=0.0, mode=np.zeros(0), stable_at_zero=False)


def critical_load_3d(scene: Scene, param: str | None = None, *, N: int | None = None,
                     N_refine: int | None = None, **kwargs) -> CriticalPoint3D:
    """First loss of stability over both families (in-plane and out-of-plane).

    The in-plane family is `rodstab.stability.critical_load`; the out-of-plane family is
    searched along the same planar branch up to that load (`critical_load_out_of_plane`).

    Parameters
    ----------
    scene : Scene
    param : str, optional
        ``follower_density`` or ``tip_follower`` (default as `critical_load`).
    N, N_refine : int, optional
        Chebyshev degrees of the search and the refinement (default N + 16).
    **kwargs
        ``step``, ``max_step``, ``load_max``, ``drift_tol`` as in `critical_load`.

    Returns
    -------
    CriticalPoint3D
        ``family`` is the family that goes first; ``other`` the other family's result.
    """
    t0 = time.perf_counter()
    param = bifurcation.default_param(scene) if param is None else param
    try:
        ip = bifurcation.critical_load(scene, param, N=N, N_refine=N_refine, **kwargs)
    except bifurcation.UnstableAtRest as exc:
        return at_rest_point(param, exc, "in-plane", t0)
    except bifurcation.NoInstability as exc:
        # the in-plane family holds over the whole search: the out-of-plane one may not
        return _out_of_plane_only(scene, param, exc, N, N_refine, t0, **kwargs)
    oop, reason = out_of_plane_before(scene, ip, N=N, N_refine=N_refine, **kwargs)
    ip_json = {"family": "in-plane", "value": ip.value, "kind": ip.kind,
               "frequency": ip.frequency, "error_estimate": ip.error_estimate}
    # first only beyond both error bars: a straight isotropic rod loses both families at once
    if oop is not None and oop.value < ip.value - (oop.error_estimate + ip.error_estimate):
        return dataclasses.replace(oop, other=ip_json, runtime_s=time.perf_counter() - t0)
    other = ({"family": "out-of-plane", "value": oop.value, "kind": oop.kind,
              "frequency": oop.frequency, "error_estimate": oop.error_estimate}
             if oop is not None else {"family": "out-of-plane", "value": None, "reason": reason})
    fields_ = {f.name: getattr(ip, f.name) for f in dataclasses.fields(ip)}
    return CriticalPoint3D(**fields_, family="in-plane", other=other)


def _out_of_plane_only(scene: Scene, param: str, inplane: "bifurcation.NoInstability",
                       N, N_refine, t0: float, **kwargs) -> CriticalPoint3D:
    """The first loss where the in-plane family has none in the search (``inplane`` says why):
    the out-of-plane family's, with the in-plane reason under ``other``; `NoInstability`
    naming both families when neither loses stability."""
    try:
        oop = critical_load_out_of_plane(scene, param, N=N, N_refine=N_refine, **kwargs)
    except bifurcation.UnstableAtRest as exc:
        oop = at_rest_point(param, exc, "out-of-plane", t0)
    except bifurcation.NoInstability as exc:
        raise bifurcation.NoInstability(f"in-plane family: {inplane}; out-of-plane family: "
                                        f"{exc}") from None
    return dataclasses.replace(oop, other={"family": "in-plane", "value": None,
                                           "reason": str(inplane)},
                               runtime_s=time.perf_counter() - t0)


# -- the load-free question ---------------------------------------------------------------------

@dataclass(frozen=True)
class LoadFreeStability:
    """Where the load-free planar buckled state is stable in 3D, for several GJ/EI.

    Attributes
    ----------
    ratios : ndarray, shape (k,)
        GJ / EI values.
    end_to_end_critical : ndarray, shape (k,)
        L_ee/L below which the planar state is unstable out of plane (nan: stable over the whole
        scanned range).  The planar state is stable in 3D for end_to_end in (critical, 1).
    error_estimate : ndarray, shape (k,)
        |critical(N) - critical(N + 16)|.
    kind : ndarray of str, shape (k,)
        ``divergence`` (a second null vector of K besides the neutral rotation: the onset of a
        non-planar static state) for each crossing found.
    scanned : tuple of float
        (lowest, highest) end_to_end scanned.
    N : int
    runtime_s : float
    """

    ratios: np.ndarray
    end_to_end_critical: np.ndarray
    error_estimate: np.ndarray
    kind: np.ndarray
    scanned: tuple
    N: int
    runtime_s: float

    def to_dict(self) -> dict:
        return {"ratios": self.ratios.tolist(),
                "end_to_end_critical": [None if np.isnan(v) else float(v)
                                        for v in self.end_to_end_critical],
                "error_estimate": self.error_estimate.tolist(), "kind": self.kind.tolist(),
                "scanned": list(self.scanned), "N": self.N, "runtime_s": self.runtime_s}


def _static_scene(scene: Scene, ratio: float) -> Scene:
    """The scene with no load, no drag and GJ = ratio EI2: the conservative static question.

    Inertia only sets the time scale of K v = mu M v, not the sign of mu; a massless scene
    gets a unit mass for that reason.
    """
    rod = scene.rod
    mass = rod.mass_per_length if rod.mass_per_length > 0 else 1.0
    d = scene.to_dict()
    d["rod"].update(torsional_stiffness=float(ratio * rod.EI2), mass_per_length=mass)
    d["loads"].update(follower_density=0.0, tip_follower=0.0)
    d["drag"]["law"] = "none"
    from ..scene import scene_from_dict
    return scene_from_dict(d)


def _min_mu(scene: Scene, base: BaseState) -> float:
    """Smallest mu = -lambda^2 (neutral removed) of the conservative problem, in units 1/T^2."""
    dops = _pencil(scene, base)[0]
    lam, _ = eigenvalues(dops, vectors=False)
    T = time_scale(scene)
    mu = -(lam ** 2) * T * T
    return float(np.min(mu.real))


def _critical_e(scene: Scene, N: int, e_grid: np.ndarray, xtol: float):
    from scipy.optimize import brentq
    states: dict[float, BaseState] = {}
    first = equilibrium(scene.with_values(**{"prestress.end_to_end": float(e_grid[0])}), N=N)
    states[float(e_grid[0])] = first

    def base_at(e):
        near = min(states, key=lambda k: abs(k - e))
        if e == near:
            return states[near]
        from .base_state import continuation
        st = continuation(scene.with_values(**{"prestress.end_to_end": e}), "end_to_end", e,
                          states[near])
        states[e] = st
        return st

    def f(e):
        e = float(e)
        return _min_mu(scene.with_values(**{"prestress.end_to_end": e}), base_at(e))

    prev_e, prev_f = float(e_grid[0]), f(e_grid[0])
    if prev_f < 0:
        return float(e_grid[0])  # unstable already at the top of the scan
    for e in e_grid[1:]:
        fe = f(e)
        if fe < 0:
            return brentq(f, float(e), prev_e, xtol=xtol, rtol=1e-13)
        prev_e, prev_f = float(e), fe
    return np.nan


def load_free_stability(scene: Scene, ratios: Sequence[float] = (0.2, 0.5, 0.8, 1.0, 2.0), *,
                        N: int = 40, N_refine: int | None = None, e_min: float = 0.05,
                        e_max: float = 0.98, e_step: float = 0.04,
                        xtol: float = 1e-10) -> LoadFreeStability:
    """Over which pre-stress range is the load-free planar buckled rod stable in 3D?

    For each GJ/EI ratio the planar equilibrium (first symmetric mode, no load) is followed in
    end_to_end from ``e_max`` down to ``e_min`` and the smallest out-of-plane mu = w^2 of the
    conservative problem (neutral rotation removed) is watched; its first zero, located by
    Brent's method on mu(e), is where the planar state loses stability out of plane.

    Parameters
    ----------
    scene : Scene
        Rod (EI1 = EI2 isotropic or not) and ends (clamped or pinned at both ends).
    ratios : sequence of float
        GJ / EI2 values.
    N, N_refine : int
        Chebyshev degrees; the critical value is taken at N_refine (default N + 16) and the
        difference to N is the error estimate.
    e_min, e_max, e_step : float
        The scan in end_to_end.

    Returns
    -------
    LoadFreeStability
    """
    t0 = time.perf_counter()
    if not (end(scene.ends.left).held and end(scene.ends.right).held):
        raise SceneError("ends", "the load-free pre-stress question needs both ends held "
                                 f"(clamped, pinned or hinged), got {scene.ends.left}-"
                                 f"{scene.ends.right}")
    N_refine = N + 16 if N_refine is None else N_refine
    grid = np.arange(e_max, e_min - 1e-12, -abs(e_step))
    crit, err, kinds = [], [], []
    for r in ratios:
        sc = _static_scene(scene, float(r))
        c1 = _critical_e(sc, N, grid, xtol)
        if np.isnan(c1):
            crit.append(np.nan), err.append(np.nan), kinds.append("none")
            continue
        # the fine location starts its scan just above the coarse one
        fine_grid = np.array([min(e_max, c1 + 2 * abs(e_step)), c1 + 1e-3 * abs(e_step) - 0.0])
        fine_grid = np.concatenate([[e_max], fine_grid[fine_grid < e_max],
                                    [max(e_min, c1 - 2 * abs(e_step))]])
        c2 = _critical_e(sc, N_refine, fine_grid, xtol)
        crit.append(c2), err.append(abs(c2 - c1)), kinds.append("divergence")
    return LoadFreeStability(ratios=np.asarray(ratios, float), end_to_end_critical=np.array(crit),
                             error_estimate=np.array(err), kind=np.array(kinds),
                             scanned=(float(grid[-1]), float(grid[0])), N=N_refine,
                             runtime_s=time.perf_counter() - t0)
