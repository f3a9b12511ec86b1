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
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from ..errors import SceneError
from ..scene import Scene
from .base_state import BaseState, equilibrium, solve_at
from .linear import Operators, operators, time_scale

__all__ = ["Spectrum", "eigenvalues", "spectrum", "default_refinement"]


def default_refinement(N: int) -> int:
    """Second resolution for the drift test: 1.5 N rounded up to even (as in eigentools)."""
    return int(2 * np.ceil(0.75 * N))


def _finite(alpha: np.ndarray, beta: np.ndarray, tol: float = 1e-11) -> np.ndarray:
    return np.abs(beta) > tol * np.abs(alpha)


def eigenvalues(ops: Operators, vectors: bool = True):
    """All finite eigenvalues lambda (1/s) and modes v of one set of operators.

    Returns
    -------
    lam : ndarray, shape (k,), complex
        Sorted by decreasing real part (least stable first).
    V : ndarray, shape (size, k), complex
        Modes, unit 2-norm (None when ``vectors`` is False).
    """
    M, C, K = ops.M, ops.C, ops.K
    n = K.shape[0]
    if ops.inertial and not ops.damped:
        out = sla.eig(K, M, right=vectors, homogeneous_eigvals=True)
        w, vr = (out[0], out[1]) if vectors else (out, None)
        keep = _finite(w[0], w[1])
        mu = w[0][keep] / w[1][keep]
        root = np.sqrt(-mu.astype(complex))
        lam = np.concatenate([root, -root])
        V = None if vr is None else np.hstack([vr[:, keep], vr[:, keep]])
    elif ops.inertial:
        A = np.block([[np.zeros((n, n)), np.eye(n)], [-K, -C]])
        B = np.block([[np.eye(n), np.zeros((n, n))], [np.zeros((n, n)), M]])
        out = sla.eig(A, B, right=vectors, homogeneous_eigvals=True)
        w, vr = (out[0], out[1]) if vectors else (out, None)
        keep = _finite(w[0], w[1])
        lam = w[0][keep] / w[1][keep]
        V = None if vr is None else vr[:n, keep]
    elif ops.damped:
        out = sla.eig(-K, C, right=vectors, homogeneous_eigvals=True)
        w, vr = (out[0], out[1]) if vectors else (out, None)
        keep = _finite(w[0], w[1])
        lam = w[0][keep] / w[1][keep]
        V = None if vr is None else vr[:, keep]
    else:
        raise SceneError("rod.mass_per_length", "= 0 needs drag.law = 'stokes' for a spectrum "
                                                "(no inertia and no damping leaves no dynamics)")
    order = np.argsort(-lam.real, kind="stable")
    lam = lam[order]
    if V is not None:
        V = V[:, order]
        V = V / np.linalg.norm(V, axis=0)
    return lam, V


def drift(lam: np.ndarray, lam_fine: np.ndarray, rate: float) -> np.ndarray:
    """Distance of each lam to the nearest lam_fine, relative to max(|lam|, rate); shape lam."""
    if lam_fine.size == 0:
        return np.full(lam.shape, np.inf)
    dist = np.min(np.abs(lam[:, None] - lam_fine[None, :]), axis=1)
    return dist / np.maximum(np.abs(lam), rate)


@dataclass(frozen=True)
class Spectrum:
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

    @property
    def trusted_eigenvalues(self) -> np.ndarray:
        return self.eigenvalues[self.trusted]

    def least_stable(self) -> tuple[complex, int]:
        """The trusted eigenvalue of largest real part and its index (ties: larger |Im|)."""
        idx = np.flatnonzero(self.trusted)
        if idx.size == 0:
            raise ValueError("no trusted eigenvalue: raise N")
        lam = self.eigenvalues[idx]
        best = idx[np.lexsort((-np.abs(lam.imag), -np.round(lam.real / self.rate, 10)))[0]]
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
    d = drift(lam, lam2, rate)
    return Spectrum(eigenvalues=lam, modes=V, N=N, N2=N2, drift=d, trusted=d < drift_tol,
                    drift_tol=drift_tol, rate=rate, runtime_s=time.perf_counter() - t0)
