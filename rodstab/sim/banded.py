"""Block-banded linear algebra for one Newton step of the box scheme.

Unknowns are stored node by node, ``nc`` scalars per node (12 in 3D, 6 for a planar scene), so
the vector has n = nc (N + 1) entries.  Rows are ordered as: the ``nc / 2`` boundary conditions at
s = 0, the ``nc`` equations of each of the N intervals, the ``nc / 2`` conditions at s = L.  An
interval couples only its two nodes, so the matrix is banded with kl = ku = 3 nc / 2 - 1; it is
factored by LAPACK's ``gbtrf`` and solved by ``gbtrs``, at O(n nc^2) cost: linear in N.
"""
from __future__ import annotations

import numpy as np
from scipy.linalg import lapack

from ..errors import RodstabError


class SingularJacobian(RodstabError, np.linalg.LinAlgError):
    """The Newton matrix is singular (a zero pivot)."""


class BandedSystem:
    """Scatter pattern and LAPACK band storage for a grid of ``nodes`` points.

    Parameters
    ----------
    nodes : int
        Number of grid points N + 1.
    nc : int
        Unknowns per node (even).
    left_cols, right_cols : sequence of int
        For each boundary row, the component (0 <= c < nc) of the end node it constrains; each
        boundary condition is of the form y[node, c] = value.
    """

    def __init__(self, nodes: int, nc: int, left_cols, right_cols):
        self.nodes, self.nc = nodes, nc
        nb = nc // 2
        if len(left_cols) != nb or len(right_cols) != nb:
            raise ValueError("each end needs nc/2 boundary conditions")
        self.n = n = nc * nodes
        self.kl = self.ku = nb + nc - 1
        self.ldab = 2 * self.kl + self.ku + 1
        n_int = nodes - 1
        i = np.arange(n_int)[:, None, None]
        a = np.arange(nc)[None, :, None]
        b = np.arange(2 * nc)[None, None, :]
        rows, cols = np.broadcast_arrays(nb + nc * i + a, nc * i + b)
        # gbtrf storage: A[r, c] lives at ab[kl + ku + r - c, c]
        self._interval_idx = ((self.kl + self.ku + rows - cols) * n + cols).ravel()
        lr = np.arange(nb)
        lc = np.asarray(left_cols)
        rr = nb + nc * n_int + np.arange(nb)
        rc = nc * n_int + np.asarray(right_cols)
        self._bc_idx = np.concatenate([(self.kl + self.ku + lr - lc) * n + lc,
                                       (self.kl + self.ku + rr - rc) * n + rc])
        self.left_cols = np.asarray(left_cols)
        self.right_cols = np.asarray(right_cols)
        self.rows_interval = rows.ravel()
        self.cols_interval = cols.ravel()

    def assemble(self, blocks: np.ndarray, row_scale: np.ndarray, col_scale: np.ndarray) -> np.ndarray:
        """Band storage of D_r A D_c.

        Parameters
        ----------
        blocks : ndarray, shape (N, nc, 2 nc)
            Interval i's derivatives with respect to its two nodes [y_{i-1}, y_i].
        row_scale, col_scale : ndarray, shape (n,)
            Diagonal scalings D_r (equations) and D_c (unknowns); their products are kept for
            the next call with the same two arrays, which must not be changed in place.
        """
        interval, bc = self._scales(row_scale, col_scale)
        ab = np.zeros(self.ldab * self.n)
        ab[self._interval_idx] = blocks.ravel() * interval
        ab[self._bc_idx] = bc
        return ab.reshape(self.ldab, self.n)

    def _scales(self, row_scale: np.ndarray, col_scale: np.ndarray):
        """The scalings of the interval entries and of the unit boundary entries, kept for the
        last pair of scale arrays (a stepper passes the same two at every factorisation)."""
        key = (row_scale, col_scale)
        cached = getattr(self, "_scale_cache", None)
        if cached is not None and cached[0][0] is key[0] and cached[0][1] is key[1]:
            return cached[1]
        nb = self.nc // 2
        bc_rows = np.concatenate([np.arange(nb), self.n - nb + np.arange(nb)])
        bc_cols = np.concatenate([self.left_cols, self.n - self.nc + self.right_cols])
        scales = (row_scale[self.rows_interval] * col_scale[self.cols_interval],
                  row_scale[bc_rows] * col_scale[bc_cols])
        self._scale_cache = (key, scales)
        return scales

    def factor(self, ab: np.ndarray):
        """LU factors of a band matrix from `assemble` (``gbtrf``)."""
        lu, piv, info = lapack.dgbtrf(ab, self.kl, self.ku, overwrite_ab=True)
        if info > 0:
            raise SingularJacobian(f"singular Newton matrix (zero pivot at unknown {info - 1})")
        return lu, piv

    def solve(self, factors, rhs: np.ndarray) -> np.ndarray:
        """Solve with factors from `factor` (``gbtrs``)."""
        lu, piv = factors
        x, info = lapack.dgbtrs(lu, self.kl, self.ku, rhs, piv)
        return x

    def dense(self, blocks: np.ndarray) -> np.ndarray:
        """The unscaled matrix as a dense array (for tests and eigenvalue checks)."""
        ones = np.ones(self.n)
        ab = self.assemble(blocks, ones, ones)
        a = np.zeros((self.n, self.n))
        band = ab[self.kl:]
        for d in range(-self.kl, self.ku + 1):  # diagonals, not grid points
            row = self.ku - d
            if d >= 0:
                a[np.arange(self.n - d), np.arange(d, self.n)] = band[row, d:]
            else:
                a[np.arange(-d, self.n), np.arange(self.n + d)] = band[row, :self.n + d]
        return a
