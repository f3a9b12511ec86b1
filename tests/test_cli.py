"""The command line as a user meets it: shipped scenes by name, ``rodstab scenes``, ``--version``.

References: Beck's column is straight at rest, so its compression is the tip load itself (closed
form); the package metadata gives the version; the scene files on disk give the shipped names.
"""
import contextlib
import io
import json
from importlib.metadata import version

import pytest

from rodstab.cli import main
from rodstab.scene import SCENES_DIR, load_scene


def run(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(argv)
        except SystemExit as exc:  # argparse's --version and usage errors
            code = exc.code
    return code, out.getvalue(), err.getvalue()


def test_static_by_shipped_name_is_the_closed_form():
    code, out, _ = run(["static", "beck", "--json"])
    assert code == 0
    tip = load_scene(SCENES_DIR / "beck.toml").loads.tip_follower
    assert json.loads(out)["compression"] == pytest.approx(tip, rel=1e-12)


def test_scenes_lists_every_shipped_file_with_its_description():
    code, out, _ = run(["scenes", "--json"])
    listed = json.loads(out)
    assert code == 0
    assert sorted(listed) == sorted(p.stem for p in SCENES_DIR.glob("*.toml"))
    assert all(len(text) > 20 for text in listed.values())
    assert "Beck" in listed["beck"]


def test_unknown_scene_is_one_line_naming_the_key_and_the_choices():
    code, out, err = run(["static", "no_such_scene"])
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1
    assert "scene:" in err and "prestressed_stokes" in err and "beck" in err


def test_a_local_file_wins_over_a_shipped_name(tmp_path, monkeypatch):
    text = (SCENES_DIR / "beck.toml").read_text().replace("tip_follower = 4.58",
                                                          "tip_follower = 2.0")
    assert "tip_follower = 2.0" in text
    (tmp_path / "beck.toml").write_text(text)
    monkeypatch.chdir(tmp_path)
    code, out, _ = run(["static", "beck.toml", "--json"])
    assert code == 0 and json.loads(out)["compression"] == pytest.approx(2.0, rel=1e-12)


def test_version_is_the_installed_package_version():
    code, out, _ = run(["--version"])
    assert code == 0 and out.strip() == f"rodstab {version('rodstab')}"


def test_paths_reports_brackets_that_hold_the_located_points():
    # `paths` samples the load: its first unstable load and its folds carry the sampling error,
    # and the exact points lie inside: Beck's flutter (mpmath) and the paper's rod's fold
    # (located on its defining system by `critical_load`)
    from rodstab import reference
    from rodstab.model import load_scale
    from rodstab.stability import critical_load
    beck = load_scene(SCENES_DIR / "beck.toml")
    exact = float(reference.beck_critical_load()[0]) * load_scale(beck, "tip_follower")
    code, out, _ = run(["paths", "beck", "--to", "12", "--json"])
    d = json.loads(out)
    lo, hi = d["first_unstable_bracket"]
    assert code == 0 and lo <= exact <= hi
    assert d["errors"]["first_unstable_load"] >= abs(d["first_unstable_load"] - exact)
    fold = critical_load(load_scene(SCENES_DIR / "prestressed_stokes.toml")).value
    code, out, _ = run(["paths", "prestressed_stokes", "--to", "12", "--json"])
    d = json.loads(out)
    lo, hi = d["first_unstable_bracket"]
    assert lo <= fold <= hi and d["errors"]["folds"][0] >= abs(d["folds"][0] - fold)


def _rod_file(tmp_path, end_to_end, load):
    path = tmp_path / f"rod_{end_to_end}_{load}.toml"
    path.write_text(f'[prestress]\nend_to_end = {end_to_end}\n[loads]\nfollower_density = {load}\n'
                    f'[drag]\nlaw = "stokes"\n')
    return str(path)


@pytest.mark.parametrize("end_to_end, load, stable", [
    (0.38, 0.0, False), (0.44, 0.0, True),     # either side of the load-free limit 0.4104
    (0.5, 7.0, True), (0.5, 7.4, False),       # either side of the drift at 7.1991355 N/m
])
def test_spectrum_judges_both_families(tmp_path, end_to_end, load, stable):
    # the planar state's stability in 3D: the out-of-plane family decides on either side of the
    # load-free limit (GJ/EI = 0.8: L_ee/L = 0.4104, the 3D statics and shooting,
    # tests/test_static3d.py) and of the out-of-plane drift at L_ee/L = 0.5
    # (critical_load_out_of_plane, regression_values.DRIFT_AT_HALF); the in-plane family is
    # stable at all four points (its fold at 0.5 lies at 12.94 N/m)
    code, out, _ = run(["spectrum", _rod_file(tmp_path, end_to_end, load), "--json"])
    d = json.loads(out)
    assert code == 0 and d["in_plane_stable"] and d["out_of_plane"]["stable"] is stable
    assert d["stable"] is stable
    assert d["unstable_families"] == ([] if stable else ["out-of-plane"])
    if not stable:   # a real eigenvalue: the rod leaves its plane without oscillating
        assert d["out_of_plane"]["least_stable"][1] == 0.0


def test_modes_give_the_out_of_plane_growth_of_the_simulators_pencil(tmp_path):
    # at L_ee/L = 0.38, below the load-free limit, the planar state leaves its plane along a
    # real out-of-plane mode: `modes` (Chebyshev) against the simulator's own discrete pencil
    # (box scheme, O(h^2)) on 65 and 129 nodes, Richardson-extrapolated
    from rodstab.sim import static_state
    from rodstab.sim.static3d import out_of_plane_growth
    path = _rod_file(tmp_path, 0.38, 0.0)
    code, out, _ = run(["modes", path, "--json", "--count", "2"])
    first, error = json.loads(out)["out_of_plane"]["eigenvalues"][0], \
        json.loads(out)["out_of_plane"]["errors"][0]
    scene = load_scene(path)
    g = [out_of_plane_growth(scene, static_state(scene, n).state_vector())[0] for n in (65, 129)]
    pencil = g[1] + (g[1] - g[0]) / 3
    assert code == 0 and first[1] == 0.0 and first[0] > 0
    assert first[0] == pytest.approx(pencil, rel=3e-5)     # measured: 5e-6 (1.5363094, 1.5363172)
    assert error < 1e-6 * first[0]


def test_paths_says_when_the_planar_state_is_unstable_out_of_its_plane(tmp_path):
    # below the load-free limit (L_ee/L = 0.4104 for GJ/EI = 0.8) the in-plane paths are stable
    # up to 10 N/m, yet the planar state is not where the rod rests: `paths` says so
    code, out, _ = run(["paths", _rod_file(tmp_path, 0.38, 10.0), "--json", "--points", "12"])
    d = json.loads(out)
    assert code == 0 and d["first_unstable_load"] is None
    assert d["first_unstable_family"] == "out-of-plane"
    assert d["out_of_plane"]["value"] == 0.0 and d["out_of_plane"]["stable_at_zero"] is False
