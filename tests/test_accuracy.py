"""Right by default: answers given without numerics are converged and carry honest error bars.

References: the mpmath elastica (rest states), a shooting solution of the load-free out-of-plane
problem (test_outofplane), refined spectral runs, the closed-form cantilever frequency.
"""
import json

import numpy as np
import pytest

from rodstab import reference
from rodstab.accuracy import checked_simulate, default_dt, rest_state
from rodstab.cli import main
from rodstab.errors import SceneError
from rodstab.scene import scene_from_dict
from rodstab.sim import RecordSpec
from rodstab.stability import critical_load
from rodstab.stability.outofplane import critical_load_3d

from test_outofplane import _shooting_critical


def paper_rod(end_to_end, load=0.0, **extra):
    data = {"prestress": {"end_to_end": end_to_end},
            "loads": {"follower_density": load}, "drag": {"law": "stokes"}}
    for key, value in extra.items():
        section, name = key.split(".")
        data.setdefault(section, {})[name] = value
    return scene_from_dict(data)


def elastica_compression(end_to_end, scene):
    ref = reference.elastica_clamped_clamped(end_to_end)
    return float(ref["compression"]) * scene.rod.EI2 / scene.rod.length ** 2


@pytest.mark.parametrize("e", [0.5, 0.8, 0.95])
def test_default_rest_state_meets_its_tolerance_against_mpmath(e):
    sc = paper_rod(e)
    rs = rest_state(sc)
    exact = elastica_compression(e, sc)
    actual = abs(rs.compression - exact)
    assert rs.method == "chebyshev" and rs.converged and rs.state == "planar"
    assert actual <= rs.error_estimate                 # the estimate bounds the error
    assert actual <= 1e-6 * exact                      # and the default tolerance is met


def test_default_rest_state_below_the_out_of_plane_limit_is_3d_and_converged():
    """At L_ee/L = 0.3 (below 0.4104 for GJ/EI = 0.8) the planar elastica is unstable out of
    its plane and the rod rests twisted: `static` reports that 3D state, Richardson-converged
    on grids of 65 ... 513 points.  Reference: the same extrapolation on another ladder of grids
    (49 ... 385 points), which must agree within the two error estimates."""
    from rodstab.accuracy import _spatial_rest
    sc = paper_rod(0.3)
    rs = rest_state(sc)
    assert rs.state == "non-planar" and not rs.planar and rs.converged
    assert rs.out_of_plane_growth > 0
    other = _spatial_rest(sc, 48, rs.rtol, None)
    assert abs(rs.compression - other.compression) <= rs.error_estimate + other.error_estimate
    # and it is not the planar elastica's compression
    assert abs(rs.compression - elastica_compression(0.3, sc)) > 100 * rs.error_estimate


@pytest.mark.parametrize("nodes", [32, 64])
def test_grid_rest_state_estimate_is_richardson_sharp(nodes):
    # the simulator's own grid state (nodes given): 0.24 % off at 64 nodes, L_ee/L = 0.8; the
    # Richardson estimate must bound that error within a factor 3 either way
    sc = paper_rod(0.8, **{"numerics.nodes": nodes})
    rs = rest_state(sc)
    actual = abs(rs.compression - elastica_compression(0.8, sc))
    assert rs.method == "grid" and not rs.converged
    assert actual / 3 <= rs.error_estimate <= 3 * actual


def test_straight_rod_between_held_ends_is_refused():
    with pytest.raises(SceneError, match="prestress.end_to_end"):
        rest_state(scene_from_dict({}))


def test_critical_at_large_slack_needs_no_resolution_and_meets_rtol():
    # L_ee/L = 0.5: the out-of-plane drift comes first; at the scene's former fixed N = 32 this
    # failed ("no trusted eigenvalue").  Reference: the same search at fixed, higher N.
    sc = paper_rod(0.5, 1.0)
    cp = critical_load_3d(sc)
    ref = critical_load_3d(sc, N=64, N_refine=80)
    assert cp.family == ref.family == "out-of-plane" and cp.kind == "drift"
    assert cp.converged and cp.error_estimate <= 1e-8 * cp.value
    assert abs(cp.value - ref.value) <= cp.error_estimate + ref.error_estimate + 1e-9 * cp.value


def test_planar_state_unstable_at_zero_load_is_said_so():
    # the paper's rod (GJ/EI = 0.8) buckled to L_ee/L = 0.3: below the load-free out-of-plane
    # limit, which the shooting reference puts between 1/3 (GJ = EI) and the GJ = EI/2 value
    sc = paper_rod(0.3, 1.0)
    g = sc.rod.GJ / sc.rod.EI2
    limit = _shooting_critical(g, 0.65, 0.85)
    assert limit > 0.3
    cp = critical_load_3d(sc)
    assert not cp.stable_at_zero and cp.value == 0.0
    assert cp.family == "out-of-plane"
    assert cp.other["family"] == "in-plane" and cp.other["value"] > 0


def test_overdamped_drift_equals_inertial_drift():
    # a drift (a real eigenvalue through zero by the pin's neutral rotation) is set by K and
    # C alone: the overdamped rod (mass 0) and the inertial one give the same load
    base = {"ends": {"left": "pinned", "right": "free"}, "loads": {"follower_density": 1.0},
            "drag": {"law": "stokes"}}
    heavy = critical_load(scene_from_dict(base))
    light = critical_load(scene_from_dict({**base, "rod": {"mass_per_length": 0.0}}))
    assert heavy.kind == light.kind == "drift"
    assert light.value == pytest.approx(heavy.value, abs=heavy.error_estimate
                                        + light.error_estimate + 1e-9 * heavy.value)


def test_cli_static_and_critical_carry_error_estimates(capsys):
    assert main(["static", "--json"]) == 3          # the shipped scene is past its fold
    capsys.readouterr()
    from pathlib import Path
    import tempfile
    with tempfile.TemporaryDirectory() as tmp:
        scene = Path(tmp, "s.toml")
        scene.write_text('[prestress]\nend_to_end = 0.5\n[loads]\nfollower_density = 1.0\n'
                         '[drag]\nlaw = "stokes"\n')
        assert main(["static", str(scene), "--json"]) == 0
        st = json.loads(capsys.readouterr().out)
        # reference: the Chebyshev state refined to N = 96 (the default stops near N = 40)
        from rodstab.stability.base_state import equilibrium
        ref = equilibrium(paper_rod(0.5, 1.0), N=96).compression
        assert abs(st["compression"] - ref) <= st["error_estimate"] <= 1e-6 * ref
        assert st["planar"]
        assert main(["critical", str(scene), "--json"]) == 0
        cr = json.loads(capsys.readouterr().out)
        assert cr["state"] == "planar" and cr["error_estimate"] <= 1e-8 * cr["value"]


def test_default_time_step_of_the_paper_rod():
    # sqrt(m L^4 / EI) = 5.32 s for Table 1; / 1000, rounded down to 1-2-5: 0.005 s
    assert default_dt(paper_rod(0.9)) == pytest.approx(0.005)


def test_checked_run_error_bar_covers_the_cantilever_frequency():
    # a unit cantilever in free vibration: first frequency (1.8751..)^2 / (2 pi) Hz.  32 nodes,
    # dt 0.01 (given), its coarse partner 24 nodes: the estimate bounds the discretisation error
    sc = scene_from_dict({"rod": {"length": 1.0, "mass_per_length": 1.0, "bending_stiffness": 1.0,
                                  "diameter": 1e-3},
                          "ends": {"left": "clamped", "right": "free"},
                          "perturbation": {"amplitude": 1e-4},
                          "numerics": {"nodes": 32, "dt": 0.01, "t_end": 40.0, "rho_inf": 1.0}})
    beta = reference.beam_roots("clamped-free", 2)
    exact, second = (float(b) ** 2 / (2 * np.pi) for b in beta)
    run = checked_simulate(sc, RecordSpec(positions_at=(0.5,)))
    s = run.summary
    # the start excites the first two modes: a planar quasi-periodic motion, both frequencies
    # read from the shape (32 nodes: 1.6e-4 and 6e-5 off the closed forms)
    assert s["motion"] == "quasi-periodic" and s["steady"] and s["same_attractor"]
    detail = s["motion_detail"]
    assert detail["planar"]
    assert detail["frequencies_hz"]["shape"] == pytest.approx(exact, rel=1e-3)
    assert detail["frequencies_hz"]["second"] == pytest.approx(second, rel=1e-3)
    actual = abs(s["frequency_hz"] - exact)
    assert actual <= 3 * s["errors"]["frequency_hz"] + 2e-3 * exact
    assert s["errors"]["frequency_hz"] <= 1e-2 * exact


def _calibration(quick):
    from rodstab.calibration import calibrate, summary
    rows = calibrate(quick=quick)
    for r in rows:
        print(f"{r.command:9s} {r.name:50s} err {r.error:.2e} est {r.estimate:.2e} "
              f"ratio {r.ratio:.2g}")
    return rows, summary(rows)


def test_error_estimates_are_calibrated_quick_set():
    # every default answer against mpmath, a closed form, the other solver or a refined run:
    # the estimate bounds the error in >= 90 % of the cases, never 3x too small
    rows, s = _calibration(quick=True)
    assert s["cases"] >= 12
    assert s["bounded_fraction"] >= 0.9 and s["worst_ratio"] <= 3.0


@pytest.mark.slow
def test_error_estimates_are_calibrated_full_set():
    rows, s = _calibration(quick=False)
    assert s["bounded_fraction"] >= 0.9 and s["worst_ratio"] <= 3.0


@pytest.mark.slow            # about a minute; the default run keeps the other checks
def test_onset_error_bar_covers_the_overdamped_filament():
    # the time-domain Hopf of the overdamped clamped-free filament on 32 nodes, its estimate
    # from a second location on 16: against beta_cr = 76.1021... (mpmath)
    from rodstab.accuracy import checked_onset
    sc = scene_from_dict({"rod": {"length": 1.0, "mass_per_length": 0.0,
                                  "bending_stiffness": 1.0, "diameter": 1e-3},
                          "ends": {"left": "clamped", "right": "free"},
                          "loads": {"follower_density": 1.0}, "drag": {"law": "stokes"},
                          "numerics": {"nodes": 32}})
    exact = float(reference.overdamped_follower_filament()[0])
    out = checked_onset(sc, guess=76.0)
    assert out["kind"] == "hopf"
    actual = abs(out["value"] - exact)
    assert actual <= out["error_estimate"] <= 10 * actual + 2e-3 * exact


def test_straight_pinned_free_rod_loses_both_families_at_once():
    # straight and isotropic: bending out of the plane is bending in it, so the out-of-plane
    # drift (a second symmetry mode, the rigid turn about the pin, is left after the deflation)
    # is the in-plane one, within the two error bars
    sc = scene_from_dict({"rod": {"mass_per_length": 0.0},
                          "ends": {"left": "pinned", "right": "free"},
                          "loads": {"follower_density": 1.0}, "drag": {"law": "stokes"}})
    cp = critical_load_3d(sc)
    other = cp.other
    assert cp.kind == other["kind"] == "drift" and other["value"] is not None
    assert abs(other["value"] - cp.value) <= cp.error_estimate + other["error_estimate"]
    assert other["error_estimate"] < 1e-4 * cp.value


def test_until_steady_stops_where_the_closed_form_decay_reaches_rest():
    # a unit cantilever under Stokes drag: every bending mode decays as exp(-zeta_n t / 2m).
    # The run doubles from 10 s until its last half is at rest (mid-span amplitude < 1e-6 L),
    # so it must stop at the first length 10 * 2^k whose third quarter starts below that
    from rodstab.stability.linear import drag_coefficients
    sc = scene_from_dict({"rod": {"length": 1.0, "mass_per_length": 1.0, "bending_stiffness": 1.0,
                                  "diameter": 0.01},
                          "ends": {"left": "clamped", "right": "free"},
                          "drag": {"law": "stokes", "fluid_density": 100.0, "Cn": 1.0, "Ct": 0.1},
                          "perturbation": {"amplitude": 1e-3},
                          "numerics": {"nodes": 16, "dt": 0.01, "t_end": 10.0}})
    rate = drag_coefficients(sc)[0] / 2.0                      # 1/s, zeta_n / 2m
    run = checked_simulate(sc, RecordSpec(positions_at=(0.5,)), until_steady=5)
    x = run.trajectory.records["positions"][:, 0, 0]
    a0 = np.max(np.abs(x[run.trajectory.t < 2.0]))             # initial mid-span amplitude
    lengths = [10.0 * 2 ** k for k in range(6)]
    expected = next(T for T in lengths if a0 * np.exp(-rate * T / 2) < 1e-6)
    assert run.summary["motion"] == "rest" and run.summary["steady"]
    assert run.summary["t_end"] == pytest.approx(expected, abs=0.011)   # (one step past)


def test_checked_simulate_runs_its_coarse_run_beside_the_fine_one_with_the_same_numbers():
    """``parallel=True`` (what `rodstab simulate` uses on two cores) forks the coarse run of the
    error estimate into a second process: both trajectories, and so the summary and its error
    estimates, are those of the serial pair bit for bit."""
    from rodstab.scene import load_scene, resolve_scene
    scene = load_scene(resolve_scene("prestressed_stokes")).with_values(
        **{"numerics.t_end": 4.0, "numerics.nodes": 24, "numerics.dt": 0.02})
    spec = RecordSpec(positions_at=(4.0,))
    serial = checked_simulate(scene, spec)
    beside = checked_simulate(scene, spec, parallel=True)
    assert np.array_equal(serial.trajectory.state, beside.trajectory.state)
    assert np.array_equal(serial.coarse.state, beside.coarse.state)
    assert serial.summary["errors"] == beside.summary["errors"]
