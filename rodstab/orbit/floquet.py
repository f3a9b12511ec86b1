"""Floquet multipliers of a periodic orbit: the leading eigenvalues of the monodromy.

The monodromy M = dP/dx of the period map is applied by `PeriodMap.tangent` (exact, through the
step's own factors) and its eigenvalues of largest modulus come from ARPACK's implicitly restarted
Arnoldi (`scipy.sparse.linalg.eigs`).  At a planar orbit the 3D tangent does not couple the
in-plane and out-of-plane unknowns, so each family is the spectrum of M restricted to its own
components: the in-plane one from the planar map, the out-of-plane one from the 3D map linearised
along the same states.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse.linalg import ArpackError, ArpackNoConvergence, LinearOperator, eigs

from ..errors import ConvergenceError
from .period_map import OUT_OF_PLANE, PeriodMap

#: multipliers computed per family (the rest are below the smallest of these in modulus)
LEADING = 6


@dataclass(frozen=True)
class Multipliers:
    """Leading Floquet multipliers of one family, largest modulus first.

    Attributes
    ----------
    values : ndarray of complex, shape (k,)
    vectors : ndarray, shape (size, k)
        Eigenvectors in the family's scaled components.
    family : str
        ``"in-plane"`` or ``"out-of-plane"``.
    """

    values: np.ndarray
    vectors: np.ndarray
    family: str


def leading_multipliers(apply, size: int, family: str, k: int = LEADING) -> Multipliers:
    """The k multipliers of largest modulus of the operator ``apply`` on R^size."""
    op = LinearOperator((size, size), matvec=lambda v: apply(np.asarray(v).ravel()), dtype=float)
    k = min(k, size - 2)
    try:
        vals, vecs = eigs(op, k=k, which="LM", ncv=min(size - 1, max(4 * k, 30)), tol=1e-12,
                          v0=np.ones(size) / np.sqrt(size))
    except (ArpackNoConvergence, ArpackError) as exc:
        raise ConvergenceError(f"orbit: the Arnoldi iteration for the {family} multipliers did "
                               f"not converge ({type(exc).__name__})", time=None, iteration=0,
                               residual=float("nan")) from None
    order = np.argsort(-np.abs(vals))
    return Multipliers(vals[order], vecs[:, order], family)


def in_plane(pmap: PeriodMap, k: int = LEADING) -> Multipliers:
    """In-plane multipliers along the last linearised period of a planar map."""
    return leading_multipliers(pmap.tangent, pmap.size, "in-plane", k)


def out_of_plane(spatial: PeriodMap, path: list, period: float, k: int = LEADING) -> Multipliers:
    """Out-of-plane multipliers of a planar orbit (nodal states ``path``) from the 3D map."""
    spatial.linearise_along(path, period)
    sub = spatial.subspace(OUT_OF_PLANE)
    full = np.zeros(spatial.size)

    def apply(v):
        full[:] = 0.0
        full[sub] = v
        return spatial.tangent(full)[sub]

    return leading_multipliers(apply, sub.size, "out-of-plane", k)
