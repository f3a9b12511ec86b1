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
    assert names[:9] == ["beck", "boundary", "shapes", "harmonics", "frequency", "cycles",
                         "filaments", "extreme", "workprecision"]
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


def test_reproduce_keeps_going_past_a_failed_study_and_exits_3(tmp_path, monkeypatch, capsys):
    from types import SimpleNamespace

    from rodstab.cli import main

    def broken(quick, out):
        raise RuntimeError("boom at t = 1.5 s")

    def fine(quick, out):
        return {"name": "fine", "claims": [], "numbers": {"x": 1.0}, "outputs": []}
    monkeypatch.setattr("rodstab.studies.reproduce.available",
                        lambda: {"broken": SimpleNamespace(run=broken),
                                 "fine": SimpleNamespace(run=fine)})
    assert main(["reproduce", "--quick", "--out", str(tmp_path), "--json"]) == 3
    captured = capsys.readouterr()
    assert "1 of 2 studies failed (broken)" in captured.err
    d = json.loads(captured.out)
    assert d["studies"]["fine"]["error"] is None and "boom" in d["studies"]["broken"]["error"]
    assert "FAILED: RuntimeError: boom at t = 1.5 s" in (tmp_path / "results.md").read_text()
    assert json.loads((tmp_path / "results.json").read_text())["fine"]["numbers"]["x"] == 1.0


def _fake_run(t, x, steady_from=0.0):
    from types import SimpleNamespace
    return SimpleNamespace(t=t, x=x, steady_from=steady_from)


def test_beat_modes_of_a_two_mode_beat():
    # x1 = sin(pi s/L) cos(wt) + 0.3 sin(2 pi s/L) sin(wt): POD gives clamped-beam modes 1 and 2
    # with energies 1 : 0.09 (sampled sines and cos/sin over whole periods are orthogonal)
    from rodstab.studies.common import beat_modes, sign_changes
    L, f0 = 2.0, 1.7
    s = np.linspace(0.0, L, 33)
    t = np.arange(0.0, 20.0 / f0, 0.02)
    w = 2 * np.pi * f0
    x = np.zeros((t.size, s.size, 3))
    x[..., 0] = (np.outer(np.cos(w * t), np.sin(np.pi * s / L))
                 + 0.3 * np.outer(np.sin(w * t), np.sin(2 * np.pi * s / L)))
    bm = beat_modes(_fake_run(t, x))
    assert bm["frequency_hz"] == pytest.approx(f0, rel=2e-3)
    assert bm["mode_numbers"][:2] == [1, 2] and bm["dominant_mode"] == 1
    assert bm["energy"][0] == pytest.approx(1 / 1.09, rel=1e-3)
    assert bm["energy"][1] == pytest.approx(0.09 / 1.09, rel=1e-2)
    assert bm["samples_per_period"] == pytest.approx(1 / (f0 * 0.02), rel=2e-3)
    assert sign_changes(np.sin(3 * np.pi * s / L)) == 2


def test_common_slope_fit_matches_within_group_regression():
    # one slope, an intercept per group: the slope is the within-group regression slope and its
    # standard error sqrt(s2 / Sxx_within) with s2 = RSS / (n - 1 - groups)
    from rodstab.studies.frequency import common_slope_fit
    rng = np.random.default_rng(3)
    groups = []
    for c in (0.1, -0.4, 0.25):
        F = np.geomspace(20.0, 70.0, 7)
        groups.append((F, np.exp(c + 1.1 * np.log(F) + 0.01 * rng.standard_normal(F.size))))
    a, cs, da = common_slope_fit(groups)
    xs = [np.log(F) - np.log(F).mean() for F, _ in groups]
    ys = [np.log(f) - np.log(f).mean() for _, f in groups]
    sxx = sum(float(x @ x) for x in xs)
    slope = sum(float(x @ y) for x, y in zip(xs, ys)) / sxx
    rss = sum(float(np.sum((y - slope * x) ** 2)) for x, y in zip(xs, ys))
    se = np.sqrt(rss / (21 - 1 - 3) / sxx)
    assert a == pytest.approx(slope, rel=1e-10)
    assert da == pytest.approx(se, rel=1e-8)
    assert cs[1] == pytest.approx(np.log(groups[1][1]).mean() - slope * np.log(groups[1][0]).mean(),
                                  rel=1e-9)


def test_chord_rotation_states():
    from rodstab.studies.filaments import chord_rotation
    t = np.arange(0.0, 10.0, 0.001)
    pin = np.zeros((t.size, 3))
    omega = -3.0
    tip = 0.8 * np.stack([np.sin(omega * t), 0 * t, np.cos(omega * t)], 1)   # rigid rotation
    m = chord_rotation(t, pin, tip)
    assert m["state"] == "rotating" and m["rate"] == pytest.approx(omega, rel=1e-10)
    assert m["turns"] == pytest.approx(omega * 5.0 / (2 * np.pi), rel=1e-3)
    phi = 0.4 * np.sin(2.0 * t)                                              # beating
    tip = np.stack([np.sin(phi), 0 * t, np.cos(phi)], 1)
    m = chord_rotation(t, pin, tip)
    h = t.size // 2
    slope = np.polyfit(t[h:], phi[h:], 1)[0]          # an incomplete beat tilts the line a little
    assert m["state"] == "beating" and m["rate"] == pytest.approx(slope, rel=1e-9)
    assert abs(m["turns"]) < 0.1
    m = chord_rotation(t, pin, np.tile([0.0, 0.0, 1.0], (t.size, 1)))         # at rest
    assert m["state"] == "static"


def test_first_jump_is_the_largest_neighbour_ratio_below_the_scan():
    from rodstab.studies.frequency import first_jumps

    def row(F, f, drag="stokes", e=0.9, mode=1):
        return {"end_to_end": e, "drag": drag, "F": F, "frequency_hz": f,
                "modes": {"dominant_mode": mode}}
    rows = [row(12, 0.83), row(13, 0.95), row(14, 1.04), row(15, 1.37), row(16, 1.47),
            row(30, 2.1), row(32, 4.4, mode=2),          # above `below`: the second limit
            row(13, 0.5, "morrison"), row(15, 1.5, "morrison"),
            row(12, 1.0, e=0.7), row(13, 1.1, e=0.7)]     # no jump above 1.25 at 0.7
    j = first_jumps(rows)
    assert set(j) == {0.9}
    assert (j[0.9]["F_below"], j[0.9]["F_above"]) == (14, 15)
    assert j[0.9]["ratio"] == pytest.approx(1.37 / 1.04, rel=1e-12)


def test_run_cache_computes_each_case_once(monkeypatch):
    # the studies sharing beating runs get the same run for the same case: counted calls of
    # the run function (the reference is the count itself)
    from rodstab.studies import common
    calls = []

    def fake_run(*case):
        calls.append(case)
        return ("run", case)
    monkeypatch.setattr(common, "_beating_run", fake_run)
    cache = common.RunCache()
    a = (0.9, 15.0, "stokes", 16, 0.01, 1.0)
    b = (0.7, 15.0, "stokes", 16, 0.01, 1.0)
    first = cache.beating_runs([a, b, a], workers=1)
    again = cache.beating_runs([b], workers=1)
    assert calls == [a, b] and len(cache) == 2
    assert first[0] is first[2] and again[0] is first[1]
    # without a cache nothing is kept between calls
    common.beating_runs([a], workers=1)
    common.beating_runs([a], workers=1)
    assert calls == [a, b, a, a]
