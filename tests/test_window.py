"""The end of the bistable window: the fold of cycles where the beating branch ends.

References are independent of the location under test (Newton on dp/ds along the arclength
branch): plain shootings at fixed loads on both sides of the turn, whose period-load curve has
its vertex at the fold; the multiplier +1 a fold of cycles must carry; and time runs of
`simulate` from the cycle either side of the fold.
"""
import numpy as np
import pytest

from rodstab.errors import SceneError
from rodstab.orbit import PeriodMap, floquet
from rodstab.orbit.cycle import converge_cycle, resample
from rodstab.orbit.shooting import shoot
from rodstab.orbit.window import NoWindowEnd, window_end
from rodstab.studies.common import paper_scene

#: the 32-node rod at dt 0.02 s: the same physics as the study's 64 nodes at a fifth of the cost
NODES, DT = 32, 0.02


@pytest.fixture(scope="module")
def window():
    """The Stokes rod at L_ee/L = 0.9, lowered from 15 N/m in steps of 1.5 N/m."""
    return window_end(paper_scene(0.9, 15.0, "stokes"), nodes=NODES, dt=DT, stage=0.1,
                      stage_time=15.0, check=False)


def _cycle(window, point, value):
    """The cycle at a fixed load: plain Newton shooting (no arclength, no dp/ds) from a branch
    point, at the fold's steps per period; (its period, its non-trivial in-plane multiplier
    nearest 1)."""
    pmap = PeriodMap(paper_scene(0.9, value, "stokes"), NODES, window.steps)
    result = shoot(pmap, point.state[:pmap.size], point.period)
    pmap.advance(result.state, result.period, linearise=True, keep_path=True)
    m = floquet.in_plane(pmap)
    mu = min((v for j, v in enumerate(m.values) if j != m.trivial), key=lambda v: abs(v - 1))
    return result.period, mu


@pytest.fixture(scope="module")
def fixed_load_cycles(window):
    """Cycles shot at fixed loads a quarter and three quarters of the way from the fold to the
    nearer of its bracketing branch points, each from the branch point on one side of the
    turn: two stable, two unstable."""
    reach = min(p.value for p in window.fold.bracket) - window.value
    loads = [window.value + f * reach for _ in (0, 1) for f in (0.25, 0.75)]
    out = [_cycle(window, point, window.value + f * reach)
           for point in window.fold.bracket for f in (0.25, 0.75)]
    return np.array([T for T, _ in out]), np.array(loads), np.array([mu for _, mu in out])


@pytest.mark.slow
def test_fold_is_the_vertex_of_fixed_load_cycles(window, fixed_load_cycles):
    """The cubic through the four cycles' (period, load) has its largest load at the located
    fold, to 1e-4 relative."""
    periods, loads, _ = fixed_load_cycles
    assert len(set(np.round(periods, 9))) == 4          # four distinct cycles
    c = np.polyfit(periods, loads, 3)
    crit = [r.real for r in np.roots(np.polyder(c)) if abs(r.imag) < 1e-12
            and min(periods) <= r.real <= max(periods)]
    assert len(crit) == 1
    assert abs(np.polyval(c, crit[0]) - window.value) < 1e-4 * window.value


@pytest.mark.slow
def test_a_multiplier_is_one_at_the_fold(window, fixed_load_cycles):
    """A fold of cycles of the flow carries a multiplier +1 besides the phase's: the
    non-trivial in-plane multiplier nearest 1 is real, below 1 on the stable side and above it
    on the other, and the quadratic through it against the period is 1 at the fold's period.
    The time-discrete map keeps that only to its step error (its step changes with the period,
    so dP/dT is not exactly the flow direction): measured 1.034 at 87 steps per period,
    asserted within 0.06."""
    periods, _, mu = fixed_load_cycles
    assert np.all(np.abs(np.imag(mu)) < 1e-8)
    stable, unstable = np.abs(mu[:2]), np.abs(mu[2:])
    assert np.all(stable < 1.0) and np.all(unstable > 1.0)
    at_fold = np.polyval(np.polyfit(periods, np.real(mu), 2), 1.0 / window.frequency_hz)
    assert abs(at_fold - 1.0) < 0.06


@pytest.mark.slow
def test_time_runs_either_side_of_the_fold(window):
    """Above the fold the time run (at dt = 0.02 s) beats at the frequency of the cycle at its
    load and step, to 1e-4; below it the cycle is gone: the rod rests, or moves at a frequency
    10 % away.  The cycle's step is period / steps, so the reference is interpolated in the
    step between the two step counts that bracket dt."""
    above, below = window.above, window.below
    nearest = min(window.fold.bracket, key=lambda p: abs(p.value - window.value))
    sc = paper_scene(0.9, above.value, "stokes")
    # the cycle changes fast near the fold (15 % of the state for 0.08 % of the load): ten
    # periods at the new load first pull the start onto its attracting cycle
    first_map = PeriodMap(sc, NODES, window.steps)
    first = converge_cycle(sc, NODES, window.steps, nearest.state[:first_map.size],
                           nearest.period, families=(), relax=10)
    k = int(first.period / DT)
    steps, freqs = [], []
    for n in (k, k + 1):
        x = resample(first_map, first.shooting.state, PeriodMap(sc, NODES, n))
        T = converge_cycle(sc, NODES, n, x, first.period, families=()).period
        steps.append(T / n)
        freqs.append(1.0 / T)
    assert steps[1] < DT < steps[0]
    f_ref = np.interp(DT, steps[::-1], freqs[::-1])
    assert above.moving
    assert abs(above.frequency_hz - f_ref) < 1e-4 * f_ref
    assert (not below.moving) or abs(below.frequency_hz - window.frequency_hz) > \
        0.1 * window.frequency_hz


def test_bad_stage_names_the_key():
    with pytest.raises(SceneError, match="stage"):
        window_end(paper_scene(0.9, 15.0, "stokes"), stage=1.5)


def test_a_scene_at_rest_is_refused_with_its_load():
    """Below the rest state's fold a cold start stays at rest: there is no beating to lower."""
    with pytest.raises(NoWindowEnd, match="does not beat at its own load"):
        window_end(paper_scene(0.9, 8.0, "stokes"), nodes=16, dt=0.02, stage_time=5.0)
