"""Study helpers against closed forms, and `rodstab reproduce --quick --only beck` end to end."""
import json

import numpy as np
import pytest

from rodstab import reference
from rodstab.studies import available
from rodstab.studies.common import steady_window
from rodstab.studies.extreme import self_distance
from rodstab.studies.frequency import power_fit
from rodstab.studies.harmonics import harmonic_content


def test_registry_lists_the_paper_studies():
    names = list(available())
    assert names[:8] == ["beck", "boundary", "shapes", "harmonics", "frequency", "filaments",
                         "extreme", "workprecision"]
    assert all(callable(m.run) for m in available().values())


def test_steady_window_discards_transient():
    t = np.arange(0.0, 60.0, 0.01)
    f_true = 1.1
    # a decaying transient at another frequency, then a steady sinusoid
    x = np.sin(2 * np.pi * f_true * t) + 3.0 * np.exp(-t / 3.0) * np.sin(2 * np.pi * 0.3 * t)
    t0, f = steady_window(t, x)
    assert t0 is not None and t0 >= 8.0          # the first window (transient) is discarded
    assert f == pytest.approx(f_true, rel=2e-3)
    # a chirp is never steady
    assert steady_window(t, np.sin(2 * np.pi * (0.5 + 0.02 * t) * t))[0] is None


def test_harmonic_content_of_known_signal():
    t = np.arange(0.0, 40.0, 0.01)
    f0 = 1.0
    x = np.cos(2 * np.pi * f0 * t) + 0.2 * np.cos(2 * np.pi * 3 * f0 * t)
    _, _, ratio, outside = harmonic_content(t, x, f0)
    assert ratio == pytest.approx(0.2, rel=1e-2)
    assert outside == pytest.approx(0.04 / 1.04, rel=2e-2)


def test_self_distance_closed_form():
    # an almost closed circle of radius R: its two ends, far apart along s, are the closest
    # pair (chord of the missing arc); an open half circle's closest far pair is the chord of
    # the smallest arc separation above the gap
    R, n = 1.0, 721
    s = np.linspace(0.0, 2 * np.pi * R * 0.999, n)
    pos = np.stack([R * np.cos(s / R), np.zeros(n), R * np.sin(s / R)], 1)
    missing = 2 * np.pi * R * 0.001
    assert self_distance(pos, s, gap=0.5) == pytest.approx(2 * R * np.sin(missing / (2 * R)), rel=1e-9)
    half = s < np.pi * R
    h = s[1] - s[0]
    arc = (np.floor(0.5 / h) + 1) * h
    assert self_distance(pos[half], s[half], gap=0.5) == pytest.approx(2 * R * np.sin(arc / (2 * R)), rel=1e-9)


def test_power_fit_recovers_exponent():
    F = np.array([20.0, 30.0, 40.0, 60.0])
    a, c, da = power_fit(F, 0.3 * F ** (4 / 3))
    assert a == pytest.approx(4 / 3, abs=1e-12) and da < 1e-10


@pytest.mark.slow
def test_reproduce_quick_only_beck(tmp_path, capsys):
    from rodstab.cli import main
    assert main(["reproduce", "--quick", "--only", "beck", "--out", str(tmp_path), "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["studies"]["beck"]["error"] is None
    res = json.loads((tmp_path / "results.json").read_text())["beck"]["numbers"]
    exact = float(reference.beck_critical_load()[0])
    assert abs(res["spectral"] / exact - 1) < 1e-5          # rotary inertia shifts it 1e-6
    assert abs(res["richardson"] / exact - 1) < 5e-3
    assert (tmp_path / "results.md").read_text().count("Beck") >= 2
