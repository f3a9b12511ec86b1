"""The 3D study's spectral thresholds at L_ee/L = 0.7 and its crossover, each checked two ways."""
import pytest


def _drift_07():
    """The out-of-plane drift load at L_ee/L = 0.7 by Newton on its defining system."""
    from rodstab.stability.outofplane import critical_load_out_of_plane
    from rodstab.studies.common import paper_scene
    return critical_load_out_of_plane(paper_scene(0.7, 0.0), N=40).value


def test_direct_eigenvalues_bracket_the_drift_point_at_0_7():
    """The slow out-of-plane eigenvalue changes sign across the Newton drift load (direct
    eigenvalues along the branch, a separate computation); well below it the slowest mode is the
    swing about the chord, damped at -zeta / 2m (the Stokes drag is mass-proportional)."""
    from rodstab.drag import drag_prefactors
    from rodstab.studies.common import paper_scene
    from rodstab.studies.regimes3d import branch_growth
    F = _drift_07()
    g = branch_growth(0.7, [11.0, F * (1 - 2e-4), F * (1 + 2e-4)], 40)
    sc = paper_scene(0.7, 11.0)
    zeta = drag_prefactors(sc.drag, sc.rod.diameter)[0]
    # measured 5e-6 off at N = 40
    assert g[0] == pytest.approx(-zeta / (2 * sc.rod.mass_per_length), rel=1e-4)
    assert g[1] < 0 < g[2]


@pytest.mark.slow
def test_out_of_plane_drift_comes_first_at_0_7():
    """Both families' sweep (`family_loads`) finds the drift first, at the Newton drift load,
    and the fold at the in-plane module's critical load; direct eigenvalues bracket the drift."""
    from rodstab.stability import critical_load
    from rodstab.studies.common import paper_scene
    from rodstab.studies.regimes3d import branch_growth, family_loads
    r = family_loads(0.7, 40)
    assert r["first"] == "out-of-plane" and r["kind"] == "drift"
    fold = critical_load(paper_scene(0.7, 0.0), N=40)
    assert r["inplane"] == pytest.approx(fold.value, rel=1e-8)
    F = r["outplane"]
    assert F == pytest.approx(_drift_07(), rel=1e-8)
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


def test_map_run_goes_on_in_chunks_until_the_classifier_settles():
    """With ``t_max`` beyond ``t_end`` a map run continues from its checkpoint chunk after
    chunk and stops once the classifier has called the motion settled, with the same label,
    twice running.  At L_ee/L = 0.9 under 6 N/m, below the in-plane fold (11.18 N/m, the first
    loss there: spectral), the rod comes to rest: settled first at 15 s (16 nodes, chunks of
    5 s), so the run stops at 20 s of the 30 allowed, with the last chunk's shapes."""
    from rodstab.studies.regimes3d import run_case
    r = run_case(0.9, 6.0, {"nodes": 16, "dt": 0.02, "t_end": 5.0, "t_max": 30.0})
    assert r["regime"] == "rest" and r["settled"] and r["failure"] is None
    assert r["settled_at"] == pytest.approx(20.0, abs=0.05)
    assert r["_shape_times"].min() >= r["t_end"] - 6.0 - 1e-9 and r["_shapes"].shape[0] == 61
