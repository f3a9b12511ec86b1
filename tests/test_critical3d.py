"""A follower load on the twisted rest state below the out-of-plane limit (`rodstab.sim.critical3d`).

References: the planar rest state, on which an in-plane follower load has no moment about the
chord (the Fredholm condition must vanish there to rounding), and 3D time runs from the twisted
rest state, whose steady turn about the chord must grow in proportion to the load.
"""
import numpy as np
import pytest

from rodstab.motion import classify_motion
from rodstab.sim import RecordSpec, simulate
from rodstab.sim.critical3d import (SOLVABILITY_TOL, drift_rate, drift_solvability,
                                     spatial_critical_load)
from rodstab.sim.static3d import spatial_rest_state
from rodstab.studies.common import paper_scene


def test_any_follower_load_turns_the_twisted_rod_and_none_turns_the_planar_one():
    cp = spatial_critical_load(paper_scene(0.35, 1.0), "follower_density")
    assert cp.kind == "drift" and cp.value == 0.0 and min(cp.solvability) > 1e3 * SOLVABILITY_TOL
    planar = paper_scene(0.9, 0.0)
    rest = spatial_rest_state(planar, 33)
    assert rest.planar
    assert drift_solvability(planar, rest, "follower_density") < 1e-3 * SOLVABILITY_TOL


@pytest.mark.slow            # about a minute; the default run keeps the other checks
def test_the_twisted_rod_whirls_at_a_rate_proportional_to_the_load():
    """3D runs from the unloaded twisted rest state at L_ee/L = 0.35 (33 nodes, dt = 0.01 s,
    60 s): a rigid turn about the chord at 0.02231 Hz under 0.25 N/m and 0.08815 Hz under 1 N/m,
    a ratio of 3.951 for loads 4 apart (the drift's rate is linear in the load at first)."""
    rest = spatial_rest_state(paper_scene(0.35, 0.0), 33)
    predicted = drift_rate(paper_scene(0.35, 0.0), rest, "follower_density")   # rad/s per N/m
    rates = []
    for F in (0.25, 1.0):
        sc = paper_scene(0.35, F)
        L = sc.rod.length
        tr = simulate(sc, t_end=60.0, dt=0.01, nodes=33, planar=False, initial=rest.state,
                      record=RecordSpec(every=5, positions_at=(0.5 * L, 0.25 * L, 0.75 * L)))
        m = classify_motion(tr.t, tr.records["positions"], L)
        assert m.label == "whirling" and not m.planar
        rates.append(abs(m.frequencies["rotation"]))
    assert rates[1] / rates[0] == pytest.approx(4.0, rel=0.03)
    # the rate the statics predicts, on the same grid: 0.5615 rad/s per N/m against 0.5607
    assert 2 * np.pi * rates[0] / 0.25 == pytest.approx(abs(predicted), rel=0.01)


def test_boundary_reports_the_non_planar_state_below_the_load_free_limit():
    """`rodstab boundary --family both` across L_ee/L = 0.4104, the load-free out-of-plane
    limit of the spectral module (GJ/EI = 0.8): at 0.40 the rod rests out of its plane and
    the point is that state's drift at zero load (state non-planar, first family 3d, the drift
    rate given); at 0.42 it is the planar state's first loss, at a positive load."""
    import contextlib
    import io
    import json

    from rodstab.cli import main
    from rodstab.stability.outofplane import load_free_stability
    limit = float(load_free_stability(paper_scene(0.5, 0.0),
                                      ratios=(0.8,)).end_to_end_critical[0])
    below, above = round(limit - 0.0104, 4), round(limit + 0.0096, 4)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main(["boundary", "prestressed_stokes", "--values", f"{below},{above}",
                     "--family", "both", "--json"]) == 0
    d = json.loads(out.getvalue())
    assert d["state"] == ["non-planar", "planar"]
    assert d["first_family"][0] == "3d" and d["first"][0] == 0.0
    assert d["non_planar"][0]["kind"] == "drift" and d["non_planar"][0]["drift_rate"] > 0
    assert d["non_planar"][1] is None and d["first"][1] > 0.0
