"""Chebyshev collocation kernels on an interval [0, L].

Plain array functions (no classes): points, differentiation matrices, Clenshaw-Curtis weights,
barycentric interpolation, coefficients and boundary-row replacement.  The grid is the
Chebyshev-Lobatto (second-kind extreme) set, ordered with s increasing from 0 to L, so that
row 0 is the left end s = 0 and row N the right end s = L.

Everything here is built for N + 1 points, N >= 1.  Shapes are given as ``(N+1,)`` etc.
"""
from __future__ import annotations

import numpy as np
from numpy.polynomial import chebyshev as _C

__all__ = ["points", "diff_matrix", "diff_matrices", "clenshaw_curtis_weights", "integrate",
           "interp_matrix", "coefficients", "evaluate", "replace_rows", "boundary_row"]


def _reference_points(N: int) -> np.ndarray:
    """x_j = -cos(pi j / N), j = 0..N, increasing in [-1, 1] (computed with sin for symmetry)."""
    j = np.arange(N + 1)
    # sin form keeps the points exactly antisymmetric (x_j = -x_{N-j}) in floating point
    return np.sin(np.pi * (2 * j - N) / (2 * N))


def points(N: int, L: float = 1.0) -> np.ndarray:
    """Chebyshev-Lobatto points on [0, L], increasing.

    Parameters
    ----------
    N : int
        Polynomial degree; N + 1 points.
    L : float
        Interval length.

    Returns
    -------
    s : ndarray, shape (N+1,)
        s_0 = 0 < s_1 < ... < s_N = L.
    """
    if N < 1:
        raise ValueError(f"N must be >= 1, got {N}")
    return 0.5 * L * (1.0 + _reference_points(N))


def diff_matrix(N: int, L: float = 1.0) -> np.ndarray:
    """First-derivative collocation matrix on the points of `points` (N, L).

    Trefethen's explicit formula (Spectral Methods in MATLAB, ``cheb.m``) with the diagonal set by
    the negative-sum trick, which makes D annihilate constants to rounding and is markedly more
    accurate than forming D from the Vandermonde matrix of ``numpy.polynomial.chebyshev``.

    Returns
    -------
    D : ndarray, shape (N+1, N+1)
        (D @ f)_i = f'(s_i) for any polynomial f of degree <= N.
    """
    x = _reference_points(N)
    c = np.ones(N + 1)
    c[0] = c[-1] = 2.0
    c *= (-1.0) ** np.arange(N + 1)
    dx = x[:, None] - x[None, :]
    D = np.outer(c, 1.0 / c) / (dx + np.eye(N + 1))
    D -= np.diag(D.sum(axis=1))
    return D * (2.0 / L)


def diff_matrices(N: int, L: float = 1.0, order: int = 2) -> list[np.ndarray]:
    """Derivative matrices [I, D, D^2, ..., D^order] on the Chebyshev grid, each (N+1, N+1)."""
    D = diff_matrix(N, L)
    out = [np.eye(N + 1)]
    for _ in range(order):
        out.append(out[-1] @ D)
    return out


def clenshaw_curtis_weights(N: int, L: float = 1.0) -> np.ndarray:
    """Clenshaw-Curtis quadrature weights on the points of `points` (N, L).

    Trefethen's ``clencurt``: exact for polynomials of degree <= N, spectrally accurate for
    smooth integrands.

    Returns
    -------
    w : ndarray, shape (N+1,)
        sum(w * f(s)) ~ integral of f over [0, L].
    """
    theta = np.pi * np.arange(N + 1) / N
    w = np.zeros(N + 1)
    v = np.ones(N - 1)
    interior = theta[1:-1]
    if N % 2 == 0:
        w[0] = w[N] = 1.0 / (N ** 2 - 1)
        for k in range(1, N // 2):
            v -= 2.0 * np.cos(2 * k * interior) / (4 * k ** 2 - 1)
        v -= np.cos(N * interior) / (N ** 2 - 1)
    else:
        w[0] = w[N] = 1.0 / N ** 2
        for k in range(1, (N - 1) // 2 + 1):
            v -= 2.0 * np.cos(2 * k * interior) / (4 * k ** 2 - 1)
    w[1:-1] = 2.0 * v / N
    # the formula is symmetric, so the reversed ordering (s increasing) needs no change
    return w * (L / 2.0)


def integrate(f: np.ndarray, L: float = 1.0) -> np.ndarray:
    """Clenshaw-Curtis integral over [0, L] of samples f on the grid, along axis 0.

    Parameters
    ----------
    f : ndarray, shape (N+1, ...)
    """
    f = np.asarray(f)
    w = clenshaw_curtis_weights(f.shape[0] - 1, L)
    return np.tensordot(w, f, axes=(0, 0))


def interp_matrix(N: int, L: float, s_new: np.ndarray) -> np.ndarray:
    """Barycentric interpolation matrix from the (N, L) Chebyshev grid to arbitrary points.

    Returns
    -------
    P : ndarray, shape (len(s_new), N+1)
        P @ f(s_grid) = p(s_new), p the degree-N interpolant.  Rows for points that coincide with
        a grid point are unit rows.
    """
    s = points(N, L)
    s_new = np.atleast_1d(np.asarray(s_new, dtype=float))
    w = (-1.0) ** np.arange(N + 1)
    w[0] *= 0.5
    w[-1] *= 0.5
    diff = s_new[:, None] - s[None, :]
    exact = diff == 0.0
    diff[exact] = 1.0
    P = w[None, :] / diff
    P /= P.sum(axis=1, keepdims=True)
    hit = exact.any(axis=1)
    P[hit] = exact[hit].astype(float)
    return P


def coefficients(f: np.ndarray) -> np.ndarray:
    """Chebyshev coefficients (of the variable x = 2 s / L - 1) of grid samples f, along axis 0.

    Uses ``numpy.polynomial.chebyshev.chebvander`` on the grid (exact interpolation; O(N^3) but N
    is small here).

    Returns
    -------
    c : ndarray, shape (N+1, ...)
        f(s) = sum_k c_k T_k(2 s / L - 1).
    """
    f = np.asarray(f)
    N = f.shape[0] - 1
    V = _C.chebvander(_reference_points(N), N)
    return np.linalg.solve(V, f.reshape(N + 1, -1)).reshape(f.shape)


def evaluate(f: np.ndarray, L: float, s_new: np.ndarray) -> np.ndarray:
    """Values at s_new of the interpolant of grid samples f (shape (N+1, ...)) on [0, L]."""
    f = np.asarray(f)
    c = coefficients(f)
    x = 2.0 * np.asarray(s_new, dtype=float) / L - 1.0
    out = _C.chebval(x, c.reshape(c.shape[0], -1))
    # chebval puts the trailing coefficient axes first
    return np.moveaxis(np.atleast_2d(out), -1, 0).reshape(np.shape(s_new) + f.shape[1:])


def boundary_row(N: int, L: float, end: str, order: int = 0) -> np.ndarray:
    """Row that evaluates the ``order``-th derivative at an end ("left": s = 0, "right": s = L).

    Returns
    -------
    row : ndarray, shape (N+1,)
    """
    index = {"left": 0, "right": N}[end]
    if order == 0:
        row = np.zeros(N + 1)
        row[index] = 1.0
        return row
    return np.linalg.matrix_power(diff_matrix(N, L), order)[index].copy()


def replace_rows(A: np.ndarray, rows, new_rows: np.ndarray, rhs: np.ndarray | None = None,
                 new_rhs: np.ndarray | None = None):
    """Copy of A with the given rows replaced (boundary-row replacement).

    Parameters
    ----------
    A : ndarray, shape (n, m)
    rows : sequence of int, length k
        Row indices to overwrite (typically collocation rows at the ends).
    new_rows : ndarray, shape (k, m)
    rhs, new_rhs : ndarray, shape (n,) and (k,), optional
        A right-hand side to update the same way.

    Returns
    -------
    A_new : ndarray, shape (n, m)
        And ``rhs_new`` as a second value when ``rhs`` is given.
    """
    rows = np.asarray(rows, dtype=int)
    new_rows = np.atleast_2d(new_rows)
    if new_rows.shape != (rows.size, A.shape[1]):
        raise ValueError(f"new_rows must have shape {(rows.size, A.shape[1])}, got {new_rows.shape}")
    A_new = np.array(A, dtype=np.result_type(A, new_rows), copy=True)
    A_new[rows] = new_rows
    if rhs is None:
        return A_new
    rhs_new = np.array(rhs, copy=True)
    rhs_new[rows] = new_rhs
    return A_new, rhs_new
