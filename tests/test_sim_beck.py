"""Issue 2, item 7: the paper's time-domain Beck benchmark with one slowly ramped tip load."""
import pytest

from rodstab.reference import beck_critical_load
from rodstab.scene import load_scene
from rodstab.studies.beck import ramp_estimate
from rodstab.studies.common import SCENES


def test_slowly_ramped_tip_load_loses_stability_at_beck_load():
    """The undamped cantilever (Table 1 rod, 64 nodes, dt = 0.01 s, rho_inf = 1) under a tip
    follower load ramped from 19.6 to 21.2 EI/L^2 over 160 s: the growth rate of the tip
    motion, fitted in sliding windows, extrapolated as sigma^2 ~ (P - P_cr) to sigma = 0, gives
    P_cr within 0.5 % of the mpmath value 20.0510 (measured +0.20 %; the paper's code: +0.24 %)."""
    exact = beck_critical_load()[0]
    est = ramp_estimate(load_scene(SCENES / "beck.toml"), 19.6, 21.2, 160.0, 64, 0.01)
    assert est["value"] == pytest.approx(exact, rel=5e-3)
