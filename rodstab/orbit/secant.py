"""The secant iteration that locates a bifurcation between two points of a branch.

A planar branch (`continuation`) is searched along the chord between two points in arclength,
a non-planar one (`period_branch`, `spatial_continuation`) in the period; in both, each
evaluation of the defining function is a cycle converged at the trial parameter, and an
evaluation that fails to converge ends the search with the best point so far.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

from ..errors import ConvergenceError

#: trial points may lie this fraction of the bracket outside it before the step is bisected
REACH = 0.25


@dataclass(frozen=True)
class SecantResult:
    """The evaluation of least |g| that a secant search reached.

    Attributes
    ----------
    s, g : float
        Its parameter and defining function.
    point : object
        What the evaluation returned with g (a converged cycle).
    located : bool
        |g| met the tolerance.
    iterations : int
        Evaluations made beyond the two ends.
    """

    s: float
    g: float
    point: Any
    located: bool
    iterations: int


def secant_zero(evaluate: Callable[[float], tuple], a: tuple, b: tuple, *, tol: float,
                iterations: int, reach: float = REACH) -> SecantResult:
    """Secant iterations on g(s) from the bracket ends ``a`` and ``b``, each ``(s, g, point)``.

    ``evaluate(s)`` returns ``(g, point)`` or raises `ConvergenceError`.  A trial outside the
    bracket by more than ``reach`` of its width is replaced by the midpoint of the last two
    (a relocation from a point and a small step beside it passes a large ``reach``).
    """
    lo, hi = sorted((a[0], b[0]))
    width = hi - lo
    (s0, g0, _), (s1, g1, _) = a, b
    best = a if abs(a[1]) < abs(b[1]) else b
    done = 0
    for done in range(1, iterations + 1):
        s = s1 - g1 * (s1 - s0) / (g1 - g0) if g1 != g0 else 0.5 * (s0 + s1)
        if not lo - reach * width <= s <= hi + reach * width:
            s = 0.5 * (s0 + s1)
        try:
            g, point = evaluate(s)
        except ConvergenceError:
            break
        if abs(g) < abs(best[1]):
            best = (s, g, point)
        if abs(g) < tol:
            break
        s0, g0, s1, g1 = s1, g1, s, g
    return SecantResult(best[0], best[1], best[2], abs(best[1]) < tol, done)
