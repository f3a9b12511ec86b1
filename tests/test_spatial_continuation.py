"""The bifurcation bookkeeping of non-planar branches: the secant search on a closed form, and
the classification of multiplier crossings on branches whose multipliers are given.

The located bifurcations of the rod itself are checked against the 3D map's time runs in
tests/test_spatial_orbit.py.
"""
from types import SimpleNamespace

import numpy as np
import pytest

from rodstab.errors import ConvergenceError
from rodstab.orbit.floquet import Multipliers
from rodstab.orbit.secant import secant_zero
from rodstab.orbit.spatial import SpatialBranch
from rodstab.orbit.spatial_continuation import SpatialBifurcation, _with_parts, crossings


def _end(g, s):
    return (s, g(s), s)


def test_secant_finds_a_simple_root_to_the_tolerance_superlinearly():
    """g(s) = s^3 - 2 from the bracket (1, 1.5): the root 2^(1/3) to 1e-12 in at most 8
    evaluations (the secant's order is 1.618)."""
    g = lambda s: s ** 3 - 2.0
    found = secant_zero(lambda s: (g(s), s), _end(g, 1.0), _end(g, 1.5), tol=1e-12,
                        iterations=20)
    assert found.located and found.iterations <= 8
    assert abs(found.s - 2.0 ** (1.0 / 3.0)) < 1e-12


def test_secant_keeps_the_best_point_when_an_evaluation_fails():
    """An evaluation that raises ConvergenceError ends the search with the best point so far,
    not located."""
    g = lambda s: np.tanh(s - 0.3)
    calls = []

    def evaluate(s):
        calls.append(s)
        if len(calls) > 1:
            raise ConvergenceError("no cycle")
        return g(s), s

    found = secant_zero(evaluate, _end(g, 0.0), _end(g, 1.0), tol=1e-10, iterations=8)
    assert not found.located and len(calls) == 2
    assert abs(found.g) == min(abs(g(0.0)), abs(g(1.0)), abs(g(calls[0])))


def _branch(multipliers, slopes):
    """A branch of stand-in cycles: the trivial pair at 1 and the given non-trivial ones."""
    cycles = []
    for mus, slope in zip(multipliers, slopes):
        vals = np.array([1.0, 1.0] + list(mus), complex)
        cycles.append(SimpleNamespace(multipliers=Multipliers(vals, None, "spatial", (0, 1)),
                                      load_slope=slope))
    return SpatialBranch("follower_density", list(range(len(cycles))), cycles, "reached", 0.0)


@pytest.mark.parametrize("path, slopes, kinds", [
    ([[-0.9, 0.3], [-1.1, 0.3]], [-1, -1], ["period-doubling"]),
    ([[0.6 + 0.7j, 0.6 - 0.7j], [0.7 + 0.8j, 0.7 - 0.8j]], [-1, -1], ["torus"]),
    ([[0.95, 0.2], [1.05, 0.2]], [-1, -1], ["branch-point"]),
    ([[0.95, 0.2], [1.05, 0.2]], [-1, 1], []),           # the fold's own, left to `folds`
    ([[0.5, 0.2], [0.6, 0.2]], [-1, -1], []),
])
def test_crossings_are_classified_by_where_the_multiplier_leaves_the_circle(path, slopes, kinds):
    """-1: period doubling; a complex pair: one torus; +1 where the load does not turn: a
    branch point; +1 at a turn of the load: the fold's, not reported twice; none inside."""
    assert [kind for _, kind, _, _ in crossings(_branch(path, slopes))] == kinds


def _bifurcation(value, kind="fold", **kw):
    return SpatialBifurcation(kind, "follower_density", value, 4.5, 1.0 + 0j, True, 0.0,
                              (value - 0.1, value + 0.1), None, **kw)


def _coarse_part(*values, kind="fold"):
    return (SimpleNamespace(stopped="fold"), [_bifurcation(v, kind) for v in values])


def test_error_estimate_adds_the_space_and_time_changes_each_over_the_refinement_gain():
    """Second order in both: each change over (4/3)^2 - 1 = 7/9, added; the coarse match is
    the same kind nearest in load, and an earlier ``check`` text is cleared."""
    fine = _bifurcation(10.8, check="stale")
    parts = {"coarse_value": _coarse_part(11.0, 13.0),
             "coarse_step_value": _coarse_part(10.79, kind="fold")}
    out = _with_parts(fine, parts)
    assert out.coarse_value == 11.0 and out.coarse_step_value == 10.79
    assert out.error_estimate == pytest.approx((0.2 + 0.01) * 9.0 / 7.0, rel=1e-12)
    assert out.check is None


def test_error_estimate_is_withheld_with_the_reason_when_a_part_has_no_such_bifurcation():
    fine = _bifurcation(10.8, error_estimate=1.0)
    parts = {"coarse_value": _coarse_part(11.0),
             "coarse_step_value": _coarse_part(10.79, kind="torus")}
    out = _with_parts(fine, parts)
    assert out.error_estimate is None and out.coarse_value == 11.0
    assert "no fold located on the branch for coarse_step_value" in out.check


def test_space_part_comes_from_the_finer_grid_where_the_coarser_cannot_start_the_branch():
    """Second order: a value h and one at 3h/4 differ by 7/16 of the first's error, so the
    part is |value - finer| * 16/7; the coarse grid's failure stays in ``check``."""
    fine = _bifurcation(10.8)
    parts = {"coarse_value": (None, "the branch at 0.75 of the nodes failed (no cycle)"),
             "coarse_step_value": _coarse_part(10.79),
             "finer_value": _coarse_part(10.7, 10.0)}
    out = _with_parts(fine, parts)
    assert out.finer_value == 10.7 and out.coarse_value is None
    assert out.error_estimate == pytest.approx(0.1 * 16.0 / 7.0 + 0.01 * 9.0 / 7.0, rel=1e-12)
    assert "0.75 of the nodes failed" in out.check
