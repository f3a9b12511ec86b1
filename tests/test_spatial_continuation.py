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


def _closed_form_branch(monkeypatch, load_of_period):
    """`follow_period` on stand-in cycles whose load is the given function of the period
    (dp/dT by central difference, three Newton corrections each): the stop rules on a branch
    known in closed form."""
    from rodstab.orbit import period_branch

    def cycle_at(T):
        h = 1e-6
        slope = (load_of_period(T + h) - load_of_period(T - h)) / (2 * h)
        shot = SimpleNamespace(load=load_of_period(T), newton_iterations=3)
        return SimpleNamespace(period=T, shooting=shot, load_slope=slope, mirror_plane=None)

    monkeypatch.setattr(period_branch, "at_period",
                        lambda scene, cycle, param, T, **kw: cycle_at(T))
    return cycle_at


def test_period_branch_passes_folds_and_stops_where_the_load_returns_past_the_start(
        monkeypatch):
    """p(T) = 10 + (T - 5)^2 from T = 3 (p = 14) with the period growing: the load falls to
    its fold at T = 5 (p = 10), and turned back it passes 14 again at T = 7.  Told to pass
    folds and stop on return, the branch has one fold and ends at the first cycle past T = 7;
    told to stop at the first fold, one cycle past T = 5."""
    from rodstab.orbit.period_branch import folds, follow_period
    start = _closed_form_branch(monkeypatch, lambda T: 10.0 + (T - 5.0) ** 2)(3.0)
    through = follow_period(None, start, "follower_density", 20.0, first_step=0.05,
                            until_fold=0, until_load=5.0, until_return=True)
    assert through.stopped == "returned" and len(folds(through)) == 1
    assert through.cycles[-1].period > 7.0 > through.cycles[-2].period
    first = follow_period(None, start, "follower_density", 20.0, first_step=0.05)
    assert first.stopped == "fold" and first.cycles[-1].period > 5.0 > first.cycles[-2].period


def test_period_branch_through_two_folds_reaches_the_load_beyond_them(monkeypatch):
    """p(T) = T^3 / 3 - 4 T (folds at T = -2 and 2, p = 16/3 and -16/3) from T = -4.2
    (p = -7.9) towards p = 8: it rises to the first fold, falls to the second and rises
    past 8 (at T = 4.49), passing both folds and never back below its start."""
    from rodstab.orbit.period_branch import folds, follow_period
    start = _closed_form_branch(monkeypatch, lambda T: T ** 3 / 3.0 - 4.0 * T)(-4.2)
    branch = follow_period(None, start, "follower_density", 20.0, first_step=0.05,
                           max_points=400, until_fold=0, until_load=8.0, until_return=True)
    assert branch.stopped == "reached" and len(folds(branch)) == 2
    assert branch.cycles[-1].shooting.load >= 8.0 > branch.cycles[-2].shooting.load


def test_a_fold_on_a_snaking_branch_is_paired_by_its_order_and_turn_not_the_nearest_load():
    """On a snake the second fold (a maximum) of the coarse branch can lie nearer in load to
    the fine branch's first fold (a minimum) than the coarse first fold does: the partner is
    the coarse fold of the same order and turn; with no such fold the estimate is withheld."""
    first = dict(fold_order=0, load_turn="minimum")
    fine = _bifurcation(11.13, **first)
    coarse = (SimpleNamespace(stopped="fold"),
              [_bifurcation(11.30, **first),
               _bifurcation(11.14, fold_order=1, load_turn="maximum")])
    out = _with_parts(fine, {"coarse_value": coarse, "coarse_step_value": coarse})
    assert out.coarse_value == 11.30 and out.coarse_step_value == 11.30
    assert out.error_estimate == pytest.approx(2 * 0.17 * 9.0 / 7.0, rel=1e-12)
    turned = (SimpleNamespace(stopped="fold"),
              [_bifurcation(11.14, fold_order=0, load_turn="maximum")])
    out = _with_parts(fine, {"coarse_value": turned, "coarse_step_value": coarse})
    assert out.error_estimate is None
    assert "no fold 1, a minimum of the load located" in out.check


def test_pause_is_the_slowest_over_the_fastest_rms_node_speed():
    """Centrelines base + g(t) m with m of unit RMS length over the nodes and
    g' = 1 + 0.5 cos(2 pi t / T): the RMS node speed is |g'|, from 1.5 down to 0.5 m/s, so the
    pause is 1/3 (each step's speed is g' averaged over it: 400 steps put it within 1e-4)."""
    from rodstab.orbit.spatial import SpatialCycle
    T, steps, nodes = 2.0, 400, 17
    t = np.linspace(0.0, T, steps + 1)
    g = t + 0.5 * T / (2 * np.pi) * np.sin(2 * np.pi * t / T)
    rng = np.random.default_rng(0)
    m = rng.normal(size=(nodes + 1, 3))
    m /= np.sqrt(np.mean(np.sum(m ** 2, axis=1)))
    shapes = rng.normal(size=(nodes + 1, 3))[None] + g[:, None, None] * m[None]
    c = SpatialCycle(nodes, steps, SimpleNamespace(period=T), shapes)
    v = c.node_speed()
    assert v.shape == (steps,)
    assert v.max() == pytest.approx(1.5, abs=1e-4) and v.min() == pytest.approx(0.5, abs=1e-4)
    assert c.pause == pytest.approx(1.0 / 3.0, abs=1e-4)
