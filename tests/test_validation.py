"""Bad scenes: every malformed value gives one line naming its key (property-based, hypothesis).

Each generated scene is a valid one with exactly one defect; the error must name that defect's
dotted key -- the independent reference is the generator, which knows which key it broke.
"""
import contextlib
import io
import json
import math
import os
import subprocess
import sys

import pytest

from hypothesis import HealthCheck, given, settings  # a test dependency: never skipped
from hypothesis import strategies as st

from rodstab.errors import SceneError
from rodstab.scene import (DRAG_LAWS, END_KINDS, MAX_NODES, PLANES, SECTIONS,
                           scene_from_dict)

POSITIVE = ["rod.length", "rod.diameter", "rod.youngs_modulus", "rod.shear_modulus", "rod.I1",
            "rod.I2", "rod.I3", "rod.bending_stiffness", "rod.torsional_stiffness", "numerics.dt",
            "numerics.newton_tol"]
NONNEGATIVE = ["rod.mass_per_length", "drag.fluid_density", "drag.Cn", "drag.Ct",
               "perturbation.amplitude", "numerics.t_end"]
ANY_NUMBER = ["loads.follower_density", "loads.tip_follower", "prestress.end_to_end",
              "numerics.rho_inf"]
INTEGERS = {"numerics.nodes": 4, "numerics.chebyshev_points": 8, "numerics.newton_max_iter": 1}
CHOICES = {"ends.left": END_KINDS, "ends.right": END_KINDS, "drag.law": DRAG_LAWS,
           "perturbation.plane": PLANES}
NUMBERS = POSITIVE + NONNEGATIVE + ANY_NUMBER


def base():
    """A valid scene dict naming every section (the paper's pre-stressed rod, short run)."""
    return {"rod": {"length": 8.0, "diameter": 0.0096}, "ends": {"left": "clamped"},
            "prestress": {"end_to_end": 0.9}, "loads": {"follower_density": 5.0},
            "drag": {"law": "stokes"}, "perturbation": {"amplitude": 1e-3},
            "numerics": {"nodes": 16, "dt": 0.01, "t_end": 1.0}}


def with_value(key, value):
    data = base()
    section, _, name = key.partition(".")
    data[section][name] = value
    return data


small_text = st.text(alphabet="abcdefghijklmnopqrstuvwxyz_ ", min_size=0, max_size=8)
wrong_type = st.one_of(small_text, st.booleans(), st.lists(st.integers(0, 9), max_size=2),
                       st.dictionaries(st.sampled_from("ab"), st.integers(0, 9), max_size=1))
# integers past the float range are not finite numbers either (float() overflows on them)
non_finite = st.one_of(st.sampled_from([math.nan, math.inf, -math.inf]),
                       st.integers(10**309, 10**400), st.integers(-10**400, -10**309))


@st.composite
def malformed(draw, toml_safe=False):
    """(scene dict, the key its one defect must be reported under)."""
    kind = draw(st.sampled_from(["type", "nonfinite", "sign", "end_to_end", "free_prestress",
                                 "name", "misspelled_key", "misspelled_section", "huge_int",
                                 "int_type", "section_type"]))
    if kind == "type":
        key = draw(st.sampled_from(NUMBERS + list(INTEGERS)))
        value = draw(wrong_type if not toml_safe else st.one_of(small_text, st.booleans()))
        return with_value(key, value), key
    if kind == "nonfinite":
        key = draw(st.sampled_from(NUMBERS))
        value = draw(non_finite if not toml_safe else st.sampled_from([math.nan, math.inf,
                                                                       -math.inf]))
        return with_value(key, value), key
    if kind == "sign":
        key = draw(st.sampled_from(POSITIVE + NONNEGATIVE + list(INTEGERS)))
        if key in INTEGERS:
            value = draw(st.integers(max_value=INTEGERS[key] - 1, min_value=-10**30))
        elif key in POSITIVE:
            value = draw(st.one_of(st.just(0.0), st.just(0), st.floats(max_value=0.0,
                                                                       allow_nan=False,
                                                                       allow_infinity=False)))
        else:
            value = draw(st.floats(max_value=-1e-300, allow_nan=False, allow_infinity=False))
        return with_value(key, value), key
    if kind == "end_to_end":
        value = draw(st.one_of(st.floats(max_value=0.0, allow_nan=False, allow_infinity=False),
                               st.floats(min_value=1.0, exclude_min=True, allow_nan=False,
                                         allow_infinity=False)))
        return with_value("prestress.end_to_end", value), "prestress.end_to_end"
    if kind == "free_prestress":
        data = with_value("prestress.end_to_end", draw(st.floats(0.01, 0.999)))
        data["ends"][draw(st.sampled_from(["left", "right"]))] = "free"
        return data, "prestress.end_to_end"
    if kind == "name":
        key = draw(st.sampled_from(sorted(CHOICES)))
        value = draw(small_text.filter(lambda s: s not in CHOICES[key]))
        return with_value(key, value), key
    if kind in ("misspelled_key", "misspelled_section"):
        key = draw(st.sampled_from(NUMBERS + list(INTEGERS) + list(CHOICES)))
        section, _, name = key.partition(".")
        word = section if kind == "misspelled_section" else name
        i = draw(st.integers(0, len(word) - 1))
        op = draw(st.sampled_from(["drop", "double", "swap", "replace"]))
        if op == "drop":
            bad = word[:i] + word[i + 1:]
        elif op == "double":
            bad = word[:i] + word[i] + word[i:]
        elif op == "swap" and i + 1 < len(word) and word[i] != word[i + 1]:
            bad = word[:i] + word[i + 1] + word[i] + word[i + 2:]
        else:
            bad = word[:i] + ("x" if word[i] != "x" else "y") + word[i + 1:]
        data = base()
        if kind == "misspelled_section":
            allowed = list(SECTIONS)
            if bad in allowed or not bad:
                bad = section + "s"
            data[bad] = {name: data.get(section, {}).get(name, 1.0)}
            return data, bad
        allowed = [f.name for f in __import__("dataclasses").fields(SECTIONS[section])]
        if bad in allowed or not bad:
            bad = name + "_"
        data[section][bad] = 1.0
        return data, f"{section}.{bad}"
    if kind == "huge_int":
        return with_value("numerics.nodes", draw(st.integers(MAX_NODES + 1, 10**40))), \
            "numerics.nodes"
    if kind == "int_type":
        key = draw(st.sampled_from(list(INTEGERS)))
        return with_value(key, draw(st.floats(4.5, 100.0).filter(lambda v: v != int(v)))), key
    section = draw(st.sampled_from(list(SECTIONS)))
    data = base()
    data[section] = draw(st.one_of(st.integers(), small_text, st.booleans())) \
        if not toml_safe else draw(st.one_of(st.integers(-5, 5), small_text))
    return data, section


def _check_message(msg: str, key: str):
    assert msg.startswith(f"{key}: "), msg
    assert "\n" not in msg and len(msg) < 400, msg


def test_base_is_valid():
    sc = scene_from_dict(base())
    assert sc.prestress.end_to_end == 0.9 and sc.numerics.nodes == 16


@settings(max_examples=120, deadline=None, derandomize=True)
@given(malformed())
def test_scene_from_dict_names_the_key(case):
    data, key = case
    with pytest.raises(SceneError) as info:
        scene_from_dict(data)
    assert info.value.key == key
    _check_message(str(info.value), key)


def _toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v == math.inf else
                                            "-inf" if v == -math.inf else repr(v))
    if isinstance(v, str):
        return json.dumps(v)
    raise TypeError(v)


def to_toml(data) -> str:
    lines = []
    for section, values in data.items():
        if not isinstance(values, dict):
            lines.insert(0, f"{json.dumps(section)} = {_toml_value(values)}")
            continue
        lines.append(f"[{json.dumps(section)}]")
        lines += [f"{json.dumps(k)} = {_toml_value(v)}" for k, v in values.items()]
    return "\n".join(lines) + "\n"


@settings(max_examples=25, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(malformed(toml_safe=True))
def test_cli_static_names_the_key(tmp_path, case):
    """Through the command line's own entry point: exit 2, one line on stderr, no stdout."""
    from rodstab.cli import main
    data, key = case
    path = tmp_path / "bad.toml"
    path.write_text(to_toml(data))
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(["static", str(path), "--json"])
    assert code == 2 and out.getvalue() == ""
    line = err.getvalue()
    assert line.count("\n") == 1
    _check_message(line.strip().removeprefix("rodstab static: "), key)


SUBPROCESS_CASES = {
    "nan.toml": ("[rod]\nlength = nan\n", "rod.length"),
    "e2e.toml": ("[prestress]\nend_to_end = 1.5\n", "prestress.end_to_end"),
    "free.toml": ('[ends]\nright = "free"\n[prestress]\nend_to_end = 0.9\n', "prestress.end_to_end"),
    "typo.toml": ("[loads]\nfollower_densty = 3.0\n", "loads.follower_densty"),
    "drag.toml": ('[drag]\nlaw = "oseen"\n', "drag.law"),
    "broken.toml": ("[rod\nlength = 1\n", "scene"),
    "binary.toml": (b"\xff\xfe\x00\x81", "scene"),
    "steps.toml": ("[numerics]\ndt = 1e-12\nt_end = 60.0\n", "numerics.dt"),
}


def test_cli_subprocess_one_line_errors(tmp_path):
    """A handful through the real command (a fresh interpreter each): exit 2, one line, no NaN."""
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1"}
    procs = {}
    for name, (text, key) in SUBPROCESS_CASES.items():
        path = tmp_path / name
        (path.write_bytes if isinstance(text, bytes) else path.write_text)(text)
        procs[name] = subprocess.Popen([sys.executable, "-m", "rodstab", "static", str(path),
                                        "--json"], stdout=subprocess.PIPE,
                                       stderr=subprocess.PIPE, env=env)
    for name, p in procs.items():
        out, err = p.communicate(timeout=60)
        key = SUBPROCESS_CASES[name][1]
        assert p.returncode == 2, (name, err)
        assert out == b"" and err.count(b"\n") == 1, (name, err)
        _check_message(err.decode().strip().removeprefix("rodstab static: "), key)


@pytest.mark.parametrize("argv, key", [
    (["static", "--nodes", "2"], "numerics.nodes"),
    (["simulate", "--dt", "-0.1"], "numerics.dt"),
    (["simulate", "--t-end", "0.001", "--dt", "0.01"], "numerics.dt"),
    (["simulate", "--nodes", "10000000"], "numerics.nodes"),
])
def test_cli_overrides_are_validated(argv, key):
    from rodstab.cli import main
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        assert main(argv + ["--json"]) == 2
    _check_message(err.getvalue().strip().split(": ", 1)[1], key)
