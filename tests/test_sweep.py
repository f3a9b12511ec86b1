"""Sweeps: spec parsing, content keys, local parallel = serial = direct calls, store reuse."""
import csv
import math

import numpy as np
import pytest

import rodstab
from rodstab.errors import SceneError
from rodstab.reference import beck_critical_load
from rodstab.sweep import (LocalExecutor, SerialExecutor, Store, load_spec, prepare,
                           run_sweep, spec_from_dict, write_table)
from rodstab.sweep.quantities import summary_quantity

# short time runs of the paper's rod (about 0.05-0.2 s each at 16 nodes)
SHORT = {"name": "short", "quantity": "summary", "base": "prestressed_stokes",
         "scene": {"numerics": {"nodes": 16, "t_end": 1.0}},
         "axes": {"loads.follower_density": [4.0, 8.0, 15.0], "drag.law": ["stokes", "morrison"]}}


def _numbers(result: dict) -> dict:
    """A result without its run time (the only entry that differs between identical runs)."""
    return {k: v for k, v in result.items() if k != "runtime_s"}


def test_ranges_and_grid_order():
    spec = spec_from_dict({"quantity": "summary", "axes": {
        "loads.follower_density": {"start": 0.0, "stop": 1.0, "step": 0.1},
        "prestress.end_to_end": {"start": 0.5, "stop": 0.9, "num": 5},
        "rod.length": {"start": 1.0, "stop": 100.0, "num": 3, "log": True}}})
    axes = dict(spec.axes)
    # k * step from start, stop included (0.1 * 10 == 1.0 here, a running sum would give 0.9999...)
    assert axes["loads.follower_density"] == tuple(k * 0.1 for k in range(11))
    assert axes["loads.follower_density"][-1] == 1.0
    assert axes["prestress.end_to_end"] == pytest.approx((0.5, 0.6, 0.7, 0.8, 0.9), abs=1e-15)
    assert axes["rod.length"] == pytest.approx((1.0, 10.0, 100.0), rel=1e-14)
    pts = spec.expand()
    assert len(pts) == 11 * 5 * 3
    # grid order: the last axis varies fastest
    assert [p.values["rod.length"] for p in pts[:3]] == pytest.approx([1.0, 10.0, 100.0])
    assert pts[3].values["prestress.end_to_end"] == pytest.approx(0.6)
    assert pts[-1].scene.rod.length == pytest.approx(100.0)


def test_zip_mode_and_explicit_points():
    spec = spec_from_dict({"quantity": "summary", "mode": "zip",
                           "axes": {"loads.follower_density": [1.0, 2.0],
                                    "prestress.end_to_end": [0.9, 0.8]},
                           "points": [{"drag.law": "stokes"}, {"drag.law": "morrison"}]})
    pts = spec.expand()
    assert len(pts) == 4
    assert [(p.scene.drag.law, p.scene.loads.follower_density, p.scene.prestress.end_to_end)
            for p in pts] == [("stokes", 1.0, 0.9), ("stokes", 2.0, 0.8),
                              ("morrison", 1.0, 0.9), ("morrison", 2.0, 0.8)]


@pytest.mark.parametrize("data, key", [
    ({"quantity": "summary", "axis": {}}, "spec.axis"),
    ({"quantity": "frequency"}, "spec.quantity"),
    ({"quantity": "summary", "mode": "diagonal"}, "spec.mode"),
    ({"quantity": "summary", "base": "no_such_scene"}, "spec.base"),
    ({"quantity": "summary", "axes": {"loads.follower_density": []}},
     "spec.axes.loads.follower_density"),
    ({"quantity": "summary", "axes": {"loads.follower_density": {"start": 0, "stop": 1}}},
     "spec.axes.loads.follower_density"),
    ({"quantity": "summary", "axes": {"loads.follower_density": {"start": 0, "stop": 1,
                                                                 "step": -1}}},
     "spec.axes.loads.follower_density.step"),
    ({"quantity": "summary", "axes": {"prestress.end_to_end": [0.9, 1.5]}}, "prestress.end_to_end"),
    ({"quantity": "summary", "axes": {"loads.folower_density": [1.0]}}, "loads.folower_density"),
    ({"quantity": "summary", "mode": "zip", "axes": {"loads.follower_density": [1.0, 2.0],
                                                     "drag.law": ["stokes"]}}, "spec.axes"),
    ({"quantity": "critical", "options": {"parm": "tip_follower"}}, "spec.options.parm"),
])
def test_bad_specs_name_the_key(data, key):
    with pytest.raises(SceneError) as info:
        spec = spec_from_dict(data)
        prepare(spec)
    assert info.value.key == key
    assert str(info.value).startswith(f"{key}: ") and "\n" not in str(info.value)


def test_bad_point_names_the_point():
    spec = spec_from_dict({"quantity": "summary", "axes": {"prestress.end_to_end": [0.9, 0.0]}})
    with pytest.raises(SceneError, match=r"sweep point 1: prestress.end_to_end = 0\.0"):
        spec.expand()


def test_keys_are_canonical():
    """Equal inputs share a key (8 == 8.0, omitted default == explicit); any change separates."""
    def key(data, **kw):
        return prepare(spec_from_dict({"quantity": "critical", **data}, **kw))[1][0]
    base = key({"base": {"rod": {"length": 8}}})
    assert key({"base": {"rod": {"length": 8.0}}}) == base
    assert key({"options": {"param": "follower_density", "family": "both"}}) == base
    assert key({"options": {"N": 32}}) != base           # a fixed degree is another computation
    assert key({"base": {"rod": {"length": 8.0 + 1e-12}}}) != base
    assert key({"base": {"numerics": {"chebyshev_points": 33}}}) != base
    assert key({"options": {"N_refine": 40}}) != base
    # the rodstab version is part of the key
    old = rodstab.__version__
    try:
        rodstab.__version__ = "0.0.0-test"
        assert key({}) != base
    finally:
        rodstab.__version__ = old


def test_summary_points_equal_direct_runs_serial_and_parallel(tmp_path):
    serial = run_sweep(SHORT, tmp_path / "s", executor=SerialExecutor())
    local = run_sweep(SHORT, tmp_path / "p", executor=LocalExecutor(2))
    assert serial.computed == local.computed == 6 and serial.failed == 0
    for a, b in zip(serial.points, local.points):
        assert a.key == b.key and a.values == b.values
        assert _numbers(a.result) == _numbers(b.result)   # bit for bit across processes
    # the independent reference: the quantity called directly on the point's scene
    spec = spec_from_dict(SHORT)
    for p, res in zip(spec.expand(), serial.points):
        direct = summary_quantity(p.scene, {})
        assert _numbers(direct) == _numbers(res.result)
    f = serial.column("frequency_hz")
    # F = 15 N/m is past the fold (11.18 N/m at L_ee/L = 0.9): the rod moves; below it is at rest
    assert np.all(np.isnan(f[:2])) and serial.column("amplitude")[4] > 100 * serial.column("amplitude")[0]


def test_second_run_reads_the_store(tmp_path):
    first = run_sweep(SHORT, tmp_path)
    again = run_sweep(SHORT, tmp_path)
    assert (again.computed, again.from_store) == (0, 6)
    assert [p.result for p in again.points] == [p.result for p in first.points]
    assert all(p.source == "store" for p in again.points)
    # one more axis value: only the new points are computed
    more = {**SHORT, "axes": {**SHORT["axes"], "loads.follower_density": [4.0, 8.0, 15.0, 6.0]}}
    third = run_sweep(more, tmp_path)
    assert (third.computed, third.from_store) == (2, 6)
    events = Store(tmp_path).events()
    assert sum(e[2] == "submit" for e in events) == 8
    assert sum(e[2] == "done" for e in events) == 8


def test_duplicate_points_computed_once(tmp_path):
    spec = {**SHORT, "axes": {"loads.follower_density": [4.0, 4.0, 4]}}
    res = run_sweep(spec, tmp_path)
    assert len(res.points) == 3 and res.computed == 1
    assert res.points[0].result == res.points[2].result


def test_failed_point_is_kept_with_when_and_why(tmp_path):
    """A diverging time run is a finished point: its failure and partial summary are stored."""
    spec = {"quantity": "summary", "base": "prestressed_stokes",
            "scene": {"numerics": {"nodes": 16, "t_end": 4.0, "dt": 0.05, "rho_inf": 1.0}},
            "axes": {"loads.follower_density": [300.0]}}
    res = run_sweep(spec, tmp_path)
    (p,) = res.points
    assert p.status == "failed" and res.failed == 1
    assert "Newton" in p.result["failure"] and 0.0 < p.result["failure_time"] < 4.0
    # the part computed before the failed step: every whole step before the one that failed
    done = math.floor(p.result["failure_time"] / 0.05 + 1e-9)
    assert done >= 2 and math.isclose(p.result["t_end"], 0.05 * done)
    again = run_sweep(spec, tmp_path)
    assert again.computed == 0 and again.points[0].result == p.result


def test_critical_sweep_matches_beck(tmp_path):
    """Beck's column over the length: P_cr L^2 / EI = 20.0509536... (mpmath reference)."""
    spec = {"quantity": "critical", "options": {"N": 16, "N_refine": 24},
            "base": {"rod": {"bending_stiffness": 1.0, "mass_per_length": 1.0,
                             "diameter": 1e-4, "length": 1.0},
                     "ends": {"left": "clamped", "right": "free"},
                     "loads": {"tip_follower": 1.0}},
            "axes": {"rod.length": [1.0, 2.0]}}
    res = run_sweep(spec, tmp_path, workers=1)
    assert [p.result["kind"] for p in res.points] == ["flutter", "flutter"]
    ref = beck_critical_load()[0]   # (p_cr, Omega_cr^2)
    for p in res.points:
        L = p.values["rod.length"]
        assert p.result["value"] * L ** 2 == pytest.approx(ref, rel=1e-6)


def test_onset_is_refused_cleanly_when_absent(monkeypatch):
    """A build without rodstab.onset.find_onset refuses the quantity in one line."""
    import rodstab.sweep.quantities as qmod
    monkeypatch.setitem(qmod.QUANTITIES, "onset", qmod.Quantity(
        name="onset", func=qmod.onset_quantity, resolve=qmod._resolve_onset, primary="value",
        available=lambda: "needs rodstab.onset.find_onset, which this build does not have"))
    with pytest.raises(SceneError) as info:
        prepare(spec_from_dict({"quantity": "onset"}))
    assert info.value.key == "spec.quantity" and "find_onset" in str(info.value)
    assert "onset" not in qmod.available_quantities()


def length_cubed_over_ei(scene, options):
    """A custom quantity (module level, so that workers import it by name)."""
    return {"value": scene.rod.length ** 3 / scene.rod.EI2 * options.get("scale", 1.0)}


def test_custom_quantity_by_import_path(tmp_path):
    spec = {"quantity": f"{__name__}:length_cubed_over_ei", "options": {"scale": 2.0},
            "base": {"rod": {"bending_stiffness": 4.0}}, "axes": {"rod.length": [1.0, 3.0]}}
    res = run_sweep(spec, tmp_path, executor=LocalExecutor(2))
    assert [p.result["value"] for p in res.points] == [2 * 1.0 / 4.0, 2 * 27.0 / 4.0]
    with pytest.raises(SceneError) as info:
        prepare(spec_from_dict({"quantity": "rodstab.nowhere:f"}))
    assert info.value.key == "spec.quantity"


def test_table_and_plot(tmp_path):
    res = run_sweep(SHORT, tmp_path / "store", workers=1)
    path = write_table(res, tmp_path / "t.csv")
    rows = list(csv.DictReader(open(path)))
    assert len(rows) == 6
    for row, p in zip(rows, res.points):
        assert float(row["loads.follower_density"]) == p.values["loads.follower_density"]
        assert row["drag.law"] == p.values["drag.law"]
        assert float(row["amplitude"]) == p.result["amplitude"]   # repr round-trips exactly
        assert row["status"] == "ok" and row["key"] == p.key
    from rodstab.plots.sweep import plot_sweep
    png = plot_sweep(res, tmp_path / "t.png", column="amplitude")
    assert png.stat().st_size > 5000


def test_spec_file_and_cli(tmp_path):
    (tmp_path / "s.toml").write_text(
        'quantity = "summary"\nbase = "prestressed_stokes"\n'
        '[scene]\nnumerics = { nodes = 16, t_end = 1.0 }\n'
        '[axes]\nloads.follower_density = [4.0, 15.0]\n')   # unquoted dotted key: nested table
    spec = load_spec(tmp_path / "s.toml")
    assert spec.name == "s" and dict(spec.axes) == {"loads.follower_density": (4.0, 15.0)}
    from rodstab.cli import main
    out = tmp_path / "out"
    assert main(["sweep", str(tmp_path / "s.toml"), "--workers", "1", "--out", str(out),
                 "--json", "--quiet"]) == 0
    rows = list(csv.DictReader(open(out / "s.csv")))
    direct = summary_quantity(spec.expand()[1].scene, {})
    assert float(rows[1]["amplitude"]) == direct["amplitude"]
    assert (out / "s.png").exists() and len(list((out / "store").glob("points/*/*.json"))) == 2


def test_critical_sweep_chooses_its_resolution_and_reports_the_first_family(tmp_path):
    # the paper's rod at L_ee/L = 0.5 (Stokes) loses stability out of its plane first (a drift
    # at 7.1991355 N/m, the out-of-plane module at N = 40 / 56; the calibration set meets it
    # to 1e-13 at N = 96 / 112); with no N the sweep picks the resolution as `critical` does
    from regression_values import DRIFT_AT_HALF
    spec = {"quantity": "critical", "base": {"prestress": {"end_to_end": 0.5}},
            "axes": {"drag.law": ["stokes"]}}
    p = run_sweep(spec, tmp_path, workers=1).points[0].result
    assert (p["family"], p["kind"]) == ("out-of-plane", "drift")
    assert p["value"] == pytest.approx(DRIFT_AT_HALF, abs=1e-6)
    assert 0 < p["error_estimate"] < 1e-6
