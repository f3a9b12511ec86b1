"""Spectra of the planar perturbation problem, with resolution-checked (trusted) eigenvalues.

Three cases, picked from the operators:

* inertia and damping: (lambda^2 M + lambda C + K) v = 0 by the companion linearisation
  [[0, I], [-K, -C]] z = lambda [[I, 0], [0, M]] z, z = (v, lambda v);
* no damping: K v = mu M v with mu = -lambda^2 (half the size; lambda = +-sqrt(-mu));
* no inertia (overdamped): K v = -lambda C v.

M and C are singular (constraint rows, algebraic unknowns), which gives infinite eigenvalues;
they are removed through the homogeneous (alpha, beta) pairs of the QZ algorithm.  As in
DedalusProject/eigentools, eigenvalues are trusted only where two resolutions agree: the drift of
an eigenvalue at N is its distance to the nearest eigenvalue at N2, relative to
max(|lambda|, 1/T) with T the scene's natural time scale.
"""
from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla

from ..errors import SceneError
from ..files import PlainData
from ..scene import Scene
from .base_state import BaseState, equilibrium, solve_at
from ..model import time_scale
from .linear import Operators, operators

__all__ = ["Spectrum", "TrustPolicy", "Reduced", "reduce", "eigenvalues", "mode",
           "spectrum", "default_refinement"]


def default_refinement(N: int) -> int:
    """Second resolution for the drift test: 1.5 N rounded up to even (as in eigentools)."""
    return int(2 * np.ceil(0.75 * N))


def _finite(alpha: np.ndarray, beta: np.ndarray, tol: float = 1e-11) -> np.ndarray:
    return np.abs(beta) > tol * np.abs(alpha)


@dataclass(frozen=True)
class Reduced:
    """The pencil restricted to the dynamic unknowns: (lambda^2 M + lambda C + K) a = 0.

    Constraint rows (no inertia, no damping: kinematics, end conditions) are solved exactly by
    u = Z y.  The directions of y that carry neither mass nor damping (the internal force: the
    Lagrange multiplier of inextensibility), y = P a + Q b, are removed by projecting the rows
    onto the left null space W of K1 Q, where the multipliers do not appear; they are recovered
    mode by mode from the other rows.  What is left has the finite eigenvalues of the full pencil
    and none of its infinite ones, at about N - 3 unknowns instead of 5 (N + 1).

    Attributes
    ----------
    M, C, K : ndarray, shape (r, r)
    """

    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    _parts: tuple = field(repr=False)

    def modes(self, lam: np.ndarray, a: np.ndarray) -> np.ndarray:
        """Full state vectors, shape (size, k), of reduced modes a (r, k) at eigenvalues lam."""
        Z, P, Q, M1, C1, K1, KQ = self._parts
        y = P @ a
        if Q.shape[1]:
            # the multipliers b from the remaining rows: KQ b = -(lam^2 M1 + lam C1 + K1) P a
            r = M1 @ y * lam ** 2 + C1 @ y * lam + K1 @ y
            y = y - Q @ np.linalg.lstsq(KQ, r, rcond=None)[0]
        return Z @ y


def _null_basis(A: np.ndarray, rtol: float, rank: int | None = None):
    """A (not orthonormal) basis of the null space of A, and the pivot columns it leaves.

    Column-pivoted QR, A Pi = Q R without forming Q: with R11 the leading rank x rank block,
    the null space is Pi [-R11^{-1} R12; I].  Rank: |R_ii| > rtol |R_00| unless given.  Any basis
    serves the reduction (eigenvalues do not depend on it); pivoting keeps it well conditioned.

    Returns
    -------
    Z : ndarray, shape (n, n - rank)
    piv : ndarray of int, shape (rank,)
        Columns of the pivot block; identity columns on them complement Z.
    """
    m, n = A.shape
    if m == 0:
        return np.eye(n), np.zeros(0, int)
    R, piv = sla.qr(A, mode="r", pivoting=True)
    d = np.abs(np.diag(R))
    if rank is None:
        rank = int(np.sum(d > rtol * d[0])) if d.size and d[0] > 0 else 0
    Z = np.zeros((n, n - rank))
    Z[piv[:rank]] = -sla.solve_triangular(R[:rank, :rank], R[:rank, rank:])
    Z[piv[rank:]] = np.eye(n - rank)
    return Z, piv[:rank]


def reduce(ops: Operators, rtol: float = 1e-10) -> Reduced | None:
    """`Reduced` pencil of ``ops``, or None when its structure does not allow it.

    Constraint rows are those where M and C vanish identically (by construction, not by a
    threshold); the massless directions are those where the pivoted QR of [M1; C1] has |R_ii|
    below ``rtol`` times the largest.
    """
    M, C, K = ops.M, ops.C, ops.K
    dyn = np.any(M != 0, axis=1) | np.any(C != 0, axis=1)
    n_dyn = int(np.count_nonzero(dyn))
    Kc = K[~dyn]
    Z, _ = _null_basis(Kc, 1e-13, rank=Kc.shape[0])   # constraints: full row rank
    if Z.shape[1] != n_dyn:
        return None
    M1, C1, K1 = M[dyn] @ Z, C[dyn] @ Z, K[dyn] @ Z
    Q, piv = _null_basis(np.vstack([M1, C1]), rtol)   # y-directions without mass or damping
    if piv.size == 0:
        return None
    P = np.zeros((n_dyn, piv.size))
    P[piv, np.arange(piv.size)] = 1.0
    KQ = K1 @ Q
    W, _ = _null_basis(KQ.T, 1e-12, rank=KQ.shape[1])  # rows free of the multipliers
    if W.shape[1] != piv.size:
        return None
    return Reduced(M=W.T @ M1 @ P, C=W.T @ C1 @ P, K=W.T @ K1 @ P,
                   _parts=(Z, P, Q, M1, C1, K1, KQ))


def _finite_pairs(A, B, vectors):
    out = sla.eig(A, B, right=vectors, homogeneous_eigvals=True)
    w, vr = (out[0], out[1]) if vectors else (out, None)
    keep = _finite(w[0], w[1])
    return w[0][keep] / w[1][keep], (None if vr is None else vr[:, keep])


#: reciprocal condition numbers (1-norm) of the first-order form's B and of K below which
#: `_first_order` leaves the pencil to QZ.  A singular K has a neutral mode (a rigid turn about
#: a pin: rcond 2e-18 on the shipped pinned-free rod), whose Jordan pair B^{-1} A splits by
#: sqrt(eps |S|) (to 1.6e-3 of the rate, against QZ's 2e-5); collocation makes a regular K
#: ill-conditioned too (rcond 1e-5 to 1e-10 on the paper's rod, the low end next to a drift)
FIRST_ORDER_RCOND, FIRST_ORDER_K_RCOND = 1e-12, 1e-13


def _first_order(M, C, K, vectors):
    """Eigenvalues (and top-block modes) of (lambda^2 M + lambda C + K) x = 0 with damping, as
    a standard eigenproblem of size n + rank M, or None when its B is near singular.

    QZ on the companion pencil of size 2n costs about twice as much: a standard Hessenberg QR
    (dgeev) is cheaper than QZ (dggev) at the same size, and the massless directions (M x = 0,
    a twist without rotary inertia) need no velocity.  With x = E a + Z b (Z spanning the null
    space of M, E the unit vectors of the pivoted columns of M) and w = lambda a:
        lambda a = w,    lambda (C Z b + M E w) = -(K E a + K Z b + C E w),
    B = [[I, 0, 0], [0, C Z, M E]] is regular when the damping holds every massless direction.
    """
    n = K.shape[0]
    if _rcond(K) <= FIRST_ORDER_K_RCOND:
        return None
    Z, piv = _null_basis(M, 1e-10)
    r = piv.size
    E = np.zeros((n, r))
    E[piv, np.arange(r)] = 1.0
    lower = np.hstack([C @ Z, M @ E])                       # the n x n block of B
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", sla.LinAlgWarning)
        lu = sla.lu_factor(lower, check_finite=False)
    if not _rcond(lower, lu) > FIRST_ORDER_RCOND:
        return None
    # B^{-1} A, row blocks (a; b, w): da = w, and (b, w) from the lower block
    rhs = -np.hstack([K @ E, K @ Z, C @ E])
    lower_rows = sla.lu_solve(lu, rhs, check_finite=False)
    S = np.zeros((n + r, n + r))
    S[:r, n:] = np.eye(r)
    S[r:] = lower_rows
    if not vectors:
        return sla.eigvals(S, check_finite=False), None
    lam, vr = sla.eig(S, check_finite=False)
    return lam, E @ vr[:r] + Z @ vr[r:n]


def _rcond(A, lu=None) -> float:
    """Reciprocal condition number estimate (1-norm, LAPACK dgecon) of a square matrix."""
    if lu is None:
        with warnings.catch_warnings():
            # an exactly singular matrix is an answer here (rcond 0), not a warning to a user
            warnings.simplefilter("ignore", sla.LinAlgWarning)
            lu = sla.lu_factor(A, check_finite=False)
    return float(sla.lapack.dgecon(lu[0], np.linalg.norm(A, 1), norm="1")[0])


def _solve(M, C, K, inertial, damped, vectors):
    """Finite eigenvalues and (top-block) modes of (lambda^2 M + lambda C + K) v = 0."""
    n = K.shape[0]
    if inertial and not damped:
        mu, vr = _finite_pairs(K, M, vectors)
        root = np.sqrt(-mu.astype(complex))
        lam = np.concatenate([root, -root])
        V = None if vr is None else np.hstack([vr, vr])
    elif inertial:
        first = _first_order(M, C, K, vectors)
        if first is not None:
            return first
        A = np.block([[np.zeros((n, n)), np.eye(n)], [-K, -C]])
        B = np.block([[np.eye(n), np.zeros((n, n))], [np.zeros((n, n)), M]])
        lam, vr = _finite_pairs(A, B, vectors)
        V = None if vr is None else vr[:n]
    elif damped:
        lam, V = _finite_pairs(-K, C, vectors)
    else:
        raise SceneError("rod.mass_per_length", "= 0 needs drag.law = 'stokes' for a spectrum "
                                                "(no inertia and no damping leaves no dynamics)")
    return lam, V


def eigenvalues(ops: Operators, vectors: bool = True, *, reduced: bool = True):
    """All finite eigenvalues lambda (1/s) and modes v of one set of operators.

    Parameters
    ----------
    ops : Operators
    vectors : bool
        Also return the modes.
    reduced : bool
        Solve the `reduce`d pencil (default; ~100 times cheaper, the same finite eigenvalues);
        False solves the full pencil by QZ and drops its infinite eigenvalues.

    Returns
    -------
    lam : ndarray, shape (k,), complex
        Sorted by decreasing real part (least stable first).
    V : ndarray, shape (size, k), complex
        Modes, unit 2-norm (None when ``vectors`` is False).
    """
    red = reduce(ops) if reduced else None
    if red is not None:
        lam, V = _solve(red.M, red.C, red.K, ops.inertial, ops.damped, vectors)
        if V is not None:
            V = red.modes(lam, V)
    else:
        lam, V = _solve(ops.M, ops.C, ops.K, ops.inertial, ops.damped, vectors)
    order = np.argsort(-lam.real, kind="stable")
    lam = lam[order]
    if V is not None:
        V = V[:, order]
        V = V / np.linalg.norm(V, axis=0)
    return lam, V


def mode(ops: Operators, lam: complex) -> np.ndarray:
    """The mode of one (finite) eigenvalue lam, shape (size,), unit 2-norm.

    The null vector of the reduced (lam^2 M + lam C + K) from its SVD, mapped back to the full
    unknowns; much cheaper than all the vectors of a spectrum when one is needed.
    """
    red = reduce(ops)
    if red is None:
        lam_all, V = eigenvalues(ops, reduced=False)
        return V[:, int(np.argmin(np.abs(lam_all - lam)))]
    A = lam ** 2 * red.M + lam * red.C + red.K
    a = np.linalg.svd(A)[2][-1].conj()
    v = red.modes(np.array([lam]), a[:, None])[:, 0]
    return v / np.linalg.norm(v)


def drift(lam: np.ndarray, lam_fine: np.ndarray, rate: float) -> np.ndarray:
    """Distance of each lam to the nearest lam_fine, relative to max(|lam|, rate); shape lam."""
    if lam_fine.size == 0:
        return np.full(lam.shape, np.inf)
    dist = np.min(np.abs(lam[:, None] - lam_fine[None, :]), axis=1)
    return dist / np.maximum(np.abs(lam), rate)


def eigenvalue_text(lam: complex) -> str:
    """An eigenvalue for a message: its growth rate (1/s) and, when it oscillates, its angular
    frequency (rad/s)."""
    lam = complex(lam)
    if lam.imag == 0.0:
        return f"{lam.real:.4g} 1/s (real)"
    return f"{lam.real:.4g} 1/s {'+' if lam.imag > 0 else '-'} {abs(lam.imag):.4g} i rad/s"


@dataclass(frozen=True)
class TrustPolicy(PlainData):
    """When an eigenvalue computed at degree N is trusted, and when its real part is growth.

    One object for both families of perturbations; each spectrum and each tracker carries the
    one it used, so that "trusted" always says which test it passed.

    Attributes
    ----------
    drift_tol : float
        Trusted when the distance to the nearest eigenvalue at the refinement N2, relative to
        max(|lambda|, rate), is below this.
    slow_drift_tol : float or None
        Also trusted when slower than the rate (|lambda| < 1/T) and that distance, in units of
        the rate, is below this: a slow mode near a fold converges more slowly in N than the
        base state yet its sign is certain, and spurious collocation modes are never slow.
    rounding_guard : float
        Real parts below this fraction of |lambda| are rounding, not growth.
    confirm : bool
        Growth counts only where the nearest eigenvalue at N2 shows it too.
    """

    drift_tol: float = 1e-6
    slow_drift_tol: float | None = None
    rounding_guard: float = 0.0
    confirm: bool = False

    def trusted(self, lam: np.ndarray, lam_fine: np.ndarray, rate: float) -> np.ndarray:
        """Mask of the trusted ``lam`` (at N) given the eigenvalues ``lam_fine`` at N2."""
        d = drift(lam, lam_fine, rate)
        ok = d < self.drift_tol
        if self.slow_drift_tol is not None:
            ok |= (np.abs(lam) < rate) & (d < self.slow_drift_tol)
        return ok

    def growth(self, lam: np.ndarray, near: np.ndarray, rate: float) -> np.ndarray:
        """Growth rates (units of the rate) of trusted ``lam``, ``near`` their partners at N2."""
        real = np.minimum(lam.real, near.real) if self.confirm else lam.real
        return (real - self.rounding_guard * np.abs(lam)) / rate


@dataclass(frozen=True)
class Spectrum(PlainData):
    """Eigenvalues of a base state at resolution N, checked against resolution N2.

    Attributes
    ----------
    eigenvalues : ndarray, shape (k,), complex
        Finite eigenvalues lambda (1/s) at N, least stable (largest real part) first.
    modes : ndarray, shape (5 (N+1), k), complex
        Corresponding modes (theta1, x1/L, z1/L, nx1 L^2/EI, nz1 L^2/EI) on the N grid.
    N, N2 : int
        The two resolutions.
    drift : ndarray, shape (k,)
        Relative distance to the nearest eigenvalue at N2.
    trusted : ndarray of bool, shape (k,)
        drift < drift_tol.
    drift_tol : float
    rate : float
        1/T (1/s), the floor of the relative drift.
    runtime_s : float
    trust : TrustPolicy
        The test ``trusted`` passed.
    """

    eigenvalues: np.ndarray
    modes: np.ndarray
    N: int
    N2: int
    drift: np.ndarray
    trusted: np.ndarray
    drift_tol: float
    rate: float
    runtime_s: float
    trust: TrustPolicy

    @property
    def trusted_eigenvalues(self) -> np.ndarray:
        return self.eigenvalues[self.trusted]

    def least_stable(self) -> tuple[complex, int]:
        """The trusted eigenvalue of largest real part and its index (ties: larger |Im|, Im > 0)."""
        idx = np.flatnonzero(self.trusted)
        if idx.size == 0:
            raise ValueError("no trusted eigenvalue: raise N")
        lam = self.eigenvalues[idx]
        # ties: larger |Im|, then the member of a conjugate pair with Im > 0
        keys = (-lam.imag, -np.abs(lam.imag), -np.round(lam.real / self.rate, 10))
        best = idx[np.lexsort(keys)[0]]
        return complex(self.eigenvalues[best]), int(best)


def spectrum(scene: Scene, base: BaseState | None = None, *, N: int | None = None,
             N2: int | None = None, drift_tol: float = 1e-6) -> Spectrum:
    """Spectrum of the planar perturbations about ``base`` (default: the scene's equilibrium).

    Parameters
    ----------
    scene : Scene
    base : BaseState, optional
        Equilibrium at resolution N; it is re-solved at N2 for the drift test.
    N, N2 : int, optional
        Resolutions; defaults ``scene.numerics.chebyshev_points`` (or base.N) and
        `default_refinement` (N).
    drift_tol : float
        Largest relative drift of a trusted eigenvalue.

    Returns
    -------
    Spectrum
    """
    t0 = time.perf_counter()
    if base is None:
        base = equilibrium(scene, N=N)
    N = base.N
    N2 = default_refinement(N) if N2 is None else N2
    base2 = solve_at(scene, {}, base, N=N2)
    lam, V = eigenvalues(operators(scene, base))
    lam2, _ = eigenvalues(operators(scene, base2), vectors=False)
    rate = 1.0 / time_scale(scene)
    trust = TrustPolicy(drift_tol=drift_tol)
    return Spectrum(eigenvalues=lam, modes=V, N=N, N2=N2, drift=drift(lam, lam2, rate),
                    trusted=trust.trusted(lam, lam2, rate), drift_tol=drift_tol, rate=rate,
                    runtime_s=time.perf_counter() - t0, trust=trust)
