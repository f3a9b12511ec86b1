"""Regime classification of the 3D study on synthetic mid-span tracks with known answers."""
import numpy as np
import pytest

from rodstab.studies.regimes3d import classify, non_planarity

L = 8.0
t = np.linspace(0.0, 20.0, 2001)


def test_swirl_rate_is_the_rotation_frequency():
    f = 0.2420  # Hz, a rigid rotation about the chord at radius 2.9 m
    mid = np.stack([2.9 * np.cos(2 * np.pi * f * t), 2.9 * np.sin(2 * np.pi * f * t),
                    0 * t], axis=1)
    res = classify(t, mid, np.full(t.size, 0.3), L)
    assert res["regime"] == "swirling"
    assert res["frequency_hz"] == pytest.approx(f, rel=1e-3)


def test_turned_planar_state_is_planar_and_beating_frequency():
    # planar beating in a plane turned by 0.3 rad about the chord (the neutral rotation)
    x = 2.0 + 0.5 * np.sin(2 * np.pi * 1.1 * t)
    mid = np.stack([x * np.cos(0.3), x * np.sin(0.3), 0 * t], axis=1)
    res = classify(t, mid, np.zeros(t.size), L)
    assert res["regime"] == "planar beating"
    assert res["frequency_hz"] == pytest.approx(1.1, rel=1e-2)
    shapes = np.zeros((3, 11, 3))
    s = np.linspace(0, 1, 11)
    shapes[:, :, 0] = np.sin(np.pi * s) * np.cos(0.3)
    shapes[:, :, 1] = np.sin(np.pi * s) * np.sin(0.3)
    assert non_planarity(shapes) < 1e-15


# the out-of-plane drift load at L_ee/L = 0.7 by Newton on its defining system
# (critical_load_out_of_plane, N = 40 / 56, max_step 2), and the in-plane fold there
DRIFT_07, FOLD_07 = 11.815361284, 12.082432407


def test_direct_eigenvalues_bracket_the_drift_point_at_0_7():
    # the slow out-of-plane eigenvalue changes sign across the Newton drift load, by direct
    # eigenvalues along the branch: at 0.7 the drift comes 0.27 N/m before the fold
    from rodstab.studies.regimes3d import branch_growth
    g = branch_growth(0.7, [11.0, DRIFT_07 * (1 - 2e-4), DRIFT_07 * (1 + 2e-4)], 40)
    assert g[0] == pytest.approx(-1.1887, abs=1e-3)  # the damped swing about the chord
    assert g[1] < 0 < g[2]


@pytest.mark.slow
def test_out_of_plane_drift_comes_first_at_0_7():
    # the default sweep step (8) missed it: its static Newton fails near the fold
    from rodstab.studies.regimes3d import family_loads
    r = family_loads(0.7, 40)
    assert r["first"] == "out-of-plane" and r["kind"] == "drift"
    assert r["inplane"] == pytest.approx(FOLD_07, rel=1e-8)
    F = r["outplane"]
    assert F == pytest.approx(DRIFT_07, rel=1e-8)
    # and, independently, direct eigenvalues on either side of it
    from rodstab.studies.regimes3d import branch_growth
    below, above = branch_growth(0.7, [11.0, F * (1 - 2e-4), F * (1 + 2e-4)], 40)[1:]
    assert below < 0 < above


@pytest.mark.slow
def test_crossover_is_where_the_drift_reaches_the_fold():
    # independent of the bisection: just below the fold the drift eigenvalue is already
    # positive at the bracket's lower end and still negative at its upper end
    from rodstab.studies.regimes3d import crossover, family_loads
    c = crossover(0.75, 0.8, 40, 3)
    lo, hi = c["bracket"]
    # the other way round: the load sweep / branch scan of `family_loads`
    r_lo, r_hi = family_loads(lo, 40), family_loads(hi, 40)
    assert r_lo["first"] == "out-of-plane" and r_lo["outplane"] < r_lo["inplane"]
    assert r_hi["first"] == "in-plane" and r_hi["outplane"] is None
    assert c["F"] == pytest.approx(0.5 * (r_lo["inplane"] + r_hi["inplane"]), rel=1e-9)


def test_swing_about_the_chord_is_a_pattern_of_non_planar_oscillation():
    # mid-span swinging +-1 rad about +e2 at 2.3 m and 0.97 Hz (as at L_ee/L 0.7, F 13 N/m)
    a = np.pi / 2 + 1.0 * np.sin(2 * np.pi * 0.97 * t)
    mid = np.stack([2.3 * np.cos(a), 2.3 * np.sin(a), 0 * t], axis=1)
    res = classify(t, mid, np.full(t.size, 0.5), L)
    assert res["regime"] == "non-planar oscillation"
    assert res["pattern"] == "swinging about the chord"
    assert res["angle_span_rad"] == pytest.approx(2.0, rel=1e-3)
    assert res["frequency_hz"] == pytest.approx(0.97, rel=2e-2)
