"""The refinement ladder of `orbit` on a synthetic second-order sequence.

The "orbit" of a level with n nodes has the frequency f0 + C / n^2 exactly, so the converged
value f0 is known in closed form and the ladder's geometric tail (ratio (3/4)^2 between
changes) must equal the remaining error of its last level.  A grid below ``n_absent`` has no
cycle: its refinement raises, as shooting does where a coarse grid has moved the branch away.
"""
from dataclasses import dataclass

import pytest

from rodstab.errors import ConvergenceError
from rodstab.orbit.cycle import refinement_ladder

F0, C = 0.6, -30.0


@dataclass(frozen=True)
class Level:
    nodes: float


def _frequency(level: Level) -> float:
    return F0 + C / level.nodes ** 2


def _refine_above(n_absent: float):
    def refine(level: Level, factor: float) -> Level:
        n = level.nodes * factor
        if n < n_absent:
            raise ConvergenceError("shooting for a cycle did not converge", iteration=12,
                                   residual=0.5)
        return Level(n)
    return refine


@pytest.mark.parametrize("n_absent", [1.0, 30.0])
def test_ladder_tail_is_the_remaining_error_whether_it_starts_below_or_at_the_first_level(
        n_absent):
    """From 32 nodes: with every grid holding the cycle the ladder starts at 24; with no cycle
    below 30 nodes it starts at 32 and goes up.  Either way its tail times the last change is
    the last level's actual error against f0, to rounding, and meets rtol."""
    rtol = 1e-2
    levels, tail, asymptotic, failure = refinement_ladder(
        Level(32.0), _refine_above(n_absent), _frequency, rtol)
    assert levels[0].nodes == pytest.approx(24.0 if n_absent < 24 else 32.0)
    assert asymptotic and failure is None
    estimate = abs(_frequency(levels[-1]) - _frequency(levels[-2])) * tail
    actual = abs(_frequency(levels[-1]) - F0)
    assert estimate == pytest.approx(actual, rel=1e-9)
    assert estimate <= rtol * _frequency(levels[-1])


def test_ladder_says_both_neighbours_failed_and_keeps_the_first_level():
    """With the cycle on the first grid alone, the ladder keeps it and names both failures."""
    first = Level(32.0)

    def refine(level, factor):
        raise ConvergenceError(f"no cycle at {level.nodes * factor:g} nodes")

    levels, tail, asymptotic, failure = refinement_ladder(first, refine, _frequency, 1e-3)
    assert levels == [first] and not asymptotic and tail == 3.0
    assert "no cycle at 24 nodes" in failure and "no cycle at 42.6667 nodes" in failure
