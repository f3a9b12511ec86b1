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
from .period_map import OUT_OF_PLANE, ChordTurn, PeriodMap

#: multipliers computed per family (the rest are below the smallest of these in modulus)
LEADING = 6

#: eigenvectors aligned with a symmetry direction to this fraction of the best alignment are
#: candidates for its trivial multiplier (see `leading_multipliers`)
ALIGN_TIE = 0.9


@dataclass(frozen=True)
class Multipliers:
    """Leading Floquet multipliers of one family, largest modulus first.

    Attributes
    ----------
    values : ndarray of complex, shape (k,)
    vectors : ndarray, shape (size, k)
        Eigenvectors in the family's scaled components.
    family : str
        ``"in-plane"``, ``"out-of-plane"`` or ``"spatial"`` (a non-planar cycle: all of them).
    trivial : int or tuple of int, optional
        Index (or indices) of the symmetry multipliers.
    """

    values: np.ndarray
    vectors: np.ndarray
    family: str
    trivial: int | tuple | None = None

    def nontrivial(self) -> list:
        """The values that are not symmetry multipliers, in order."""
        t = self.trivial
        marked = () if t is None else (t,) if isinstance(t, (int, np.integer)) else tuple(t)
        return [v for i, v in enumerate(self.values) if i not in marked]


def leading_multipliers(apply, size: int, family: str, k: int = LEADING,
                        symmetry: np.ndarray | None = None) -> Multipliers:
    """The k multipliers of largest modulus of the operator ``apply`` on R^size; the one whose
    eigenvector is most nearly parallel to ``symmetry`` (a neutral direction the equations
    give) is marked trivial.  Near a fold of cycles a second multiplier nears 1 with an
    eigenvector that turns into the same direction (the monodromy's Jordan block at the fold):
    among the vectors aligned within `ALIGN_TIE` of the best, the multiplier nearest 1 is the
    symmetry's, whose value is 1 up to the step map's error."""
    op = LinearOperator((size, size), matvec=lambda v: apply(np.asarray(v).ravel()), dtype=float)
    k = min(k, size - 2)
    try:
        vals, vecs = eigs(op, k=k, which="LM", ncv=min(size - 1, max(4 * k, 30)), tol=1e-10,
                          maxiter=5000, v0=np.ones(size) / np.sqrt(size))
    except ArpackNoConvergence as exc:
        # an overdamped rod's monodromy has rank far below its size: the multipliers past the
        # first few are zero to rounding, and ARPACK cannot converge those to a relative
        # tolerance; the converged ones are the leading ones
        vals, vecs = exc.eigenvalues, exc.eigenvectors
        if vals.size < 2:
            raise ConvergenceError(f"the Arnoldi iteration for the {family} multipliers did "
                                   f"not converge ({vals.size} of {k})") from None
    except ArpackError as exc:
        raise ConvergenceError(f"the Arnoldi iteration for the {family} multipliers failed "
                               f"({exc})") from None
    order = np.argsort(-np.abs(vals))
    vals, vecs = vals[order], vecs[:, order]
    trivial = None
    if isinstance(symmetry, (list, tuple)):
        trivial = _trivial_of_span(vals, vecs, symmetry)
    elif symmetry is not None:
        m = symmetry.size
        g = symmetry / max(np.linalg.norm(symmetry), 1e-300)
        align = [abs(np.vdot(vecs[:m, j], g)) / max(np.linalg.norm(vecs[:m, j]), 1e-300)
                 for j in range(vals.size)]
        tied = [j for j in range(vals.size) if align[j] >= ALIGN_TIE * max(align)]
        trivial = int(min(tied, key=lambda j: abs(vals[j] - 1.0)))
    return Multipliers(vals, vecs, family, trivial)


def _trivial_of_span(vals, vecs, directions: list) -> tuple:
    """Indices of the multipliers of several neutral directions (the phase and the turn about
    the chord).  Their multiplier 1 is multiple, and Arnoldi returns any basis of its
    eigenspace, so each eigenvector is measured by the part of it in the span of the
    directions; the best aligned are theirs, nearness to 1 breaking ties as above."""
    m = directions[0].size
    basis = np.linalg.qr(np.column_stack(directions))[0]
    align = [np.linalg.norm(basis.T @ vecs[:m, j]) / max(np.linalg.norm(vecs[:m, j]), 1e-300)
             for j in range(vals.size)]
    order = sorted(range(vals.size), key=lambda j: -align[j])
    k = len(directions)
    tied = [j for j in order if align[j] >= ALIGN_TIE * align[order[k - 1]]]
    return tuple(sorted(sorted(tied, key=lambda j: abs(vals[j] - 1.0))[:k]))


def in_plane(pmap: PeriodMap, k: int = LEADING) -> Multipliers:
    """In-plane multipliers along the last linearised period of a planar map (run with
    ``keep_path``); the trivial one belongs to the flow direction (a shift in phase), whose
    nodal part is the central difference of the orbit's states one step either side of its
    start (the orbit is periodic, so the step before the start is the last but one)."""
    path = pmap.path
    if len(path) != pmap.steps + 1:
        raise RuntimeError("in_plane needs advance(..., linearise=True, keep_path=True)")
    phase = ((path[1] - path[-2])[:, pmap.comps] / pmap.y_scale).ravel()
    return leading_multipliers(pmap.tangent, pmap.size, "in-plane", k, phase)


def rotation_about_chord(spatial: PeriodMap, y: np.ndarray, yd: np.ndarray) -> np.ndarray:
    """The neutral out-of-plane direction of an isotropic rod with its ends on the e3 axis:
    the whole rod turned about e3 with its sections turned back about their tangents, which
    rotates every body-frame triple u (v, w, f, k and their rates) into e3 x u."""
    return ChordTurn(spatial).generator(spatial.pack(y, yd))


def out_of_plane(spatial: PeriodMap, path: list, period: float, start_rates: np.ndarray,
                 k: int = LEADING) -> Multipliers:
    """Out-of-plane multipliers of a planar orbit (nodal states ``path``, rates at its start
    ``start_rates``) from the 3D map."""
    spatial.linearise_along(path, period)
    sub = spatial.subspace(OUT_OF_PLANE)
    full = np.zeros(spatial.size)

    def apply(v):
        full[:] = 0.0
        full[sub] = v
        return spatial.tangent(full)[sub]

    symmetry = None
    op = spatial.stepper.op
    if op.stiffness[0] == op.stiffness[1] and op.inertia[0] == op.inertia[1]:
        symmetry = rotation_about_chord(spatial, path[0], start_rates)[sub]
    return leading_multipliers(apply, sub.size, "out-of-plane", k, symmetry)


def combine(families: list) -> tuple[list, list]:
    """All families' multipliers as (value, family) pairs, largest modulus first, and the
    indices of the trivial ones in that list."""
    marked = lambda m: m.trivial if isinstance(m.trivial, tuple) else (m.trivial,)
    tagged = [(v, m.family, j in marked(m)) for m in families for j, v in enumerate(m.values)]
    tagged.sort(key=lambda q: -abs(q[0]))
    return [(v, f) for v, f, _ in tagged], [i for i, q in enumerate(tagged) if q[2]]
