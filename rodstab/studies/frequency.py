"""Study 5, beating frequency against the load (paper Fig. 5a, b).

Physics: the Table 1 rod at several slacks, both drags, loads from just past F_cr to ~3.5 F_cr,
each run started from the unloaded pre-stressed state with the load applied at t = 0.  Steady
state only: the run is split into 8 s windows, and it is steady from the first window from which
every window's dominant frequency is within 1 % and its RMS within 3 % of the last window's
(`rodstab.studies.common.steady_window`); a run whose last two windows disagree is discarded
(listed as "not steady").

The beating frequency is the fundamental of the shape cycle: the dominant frequency of the time
coefficient of the leading proper orthogonal (POD) mode of the transverse displacement x1(s, t)
(the chord between the clamps is the e3 axis) over the steady part.  The mid-span shear force is
not used for it: past the second critical limit its power sits in the 3rd and higher harmonics,
and at the shared 0.02 s record interval (Nyquist 25 Hz) those alias (21.4 Hz "measured" at
35 N/m, L_ee/L = 0.9, where the shape beats at ~4.8 Hz).

Morrison: log-log fit f ~ F^alpha over a dense grid F = 2 ... 6 F_cr at 2-3 slacks, one common
slope with an intercept per slack, the standard error of alpha from the regression residuals.
Stokes "second critical limit": a dedicated load scan at L_ee/L = 0.9 and 0.95 (finer time step
than the shared runs: the high mode's harmonics need it); the limit is the largest jump of the
fundamental between neighbouring loads, and which mode takes over is read from the POD: the mode
number of a POD mode is its number of interior sign changes + 1 (clamped-clamped beam modes), and
the dominant mode is that of the most energetic POD mode.
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ..scene import load_scene
from ..files import write_csv
from .common import SCENES, Claim, RunCache, beat_modes, beating_runs, run_many, where
from .shapes import numerics

NAME = "frequency"


def spectral_onsets(slacks) -> dict:
    """The rest state's first in-plane loss of stability (N/m) at each slack, from the spectral
    module (its fold: the drag does not move it), for choosing loads and scaling the fits."""
    from ..stability import critical_load
    base = load_scene(SCENES / "prestressed_stokes.toml")
    return {e: critical_load(base.with_values(**{"prestress.end_to_end": e}),
                             "follower_density").value for e in sorted(set(slacks))}


def common_slope_fit(groups):
    """One slope, one intercept per group: log f = alpha log F + c_g (least squares).

    ``groups`` is a list of (F, f) arrays.  Returns (alpha, [c_g], standard error of alpha)
    from the residuals with n - (1 + n_groups) degrees of freedom.
    """
    X = np.concatenate([np.log(F) for F, _ in groups])
    Y = np.concatenate([np.log(f) for _, f in groups])
    cols = [X]
    for g, (F, _) in enumerate(groups):
        ind = np.concatenate([np.full(len(Fh), 1.0 if h == g else 0.0)
                              for h, (Fh, _) in enumerate(groups)])
        cols.append(ind)
    A = np.stack(cols, 1)
    coef, *_ = np.linalg.lstsq(A, Y, rcond=None)
    dof = max(X.size - A.shape[1], 1)
    s2 = float(np.sum((A @ coef - Y) ** 2)) / dof
    cov = s2 * np.linalg.inv(A.T @ A)
    return float(coef[0]), [float(c) for c in coef[1:]], float(np.sqrt(cov[0, 0]))


def power_fit(F, f):
    """Slope, intercept and slope standard error of log f against log F."""
    X, Y = np.log(F), np.log(f)
    A = np.stack([X, np.ones_like(X)], 1)
    coef, res, *_ = np.linalg.lstsq(A, Y, rcond=None)
    dof = max(X.size - 2, 1)
    s2 = float(np.sum((A @ coef - Y) ** 2)) / dof
    cov = s2 * np.linalg.inv(A.T @ A)
    return float(coef[0]), float(coef[1]), float(np.sqrt(cov[0, 0]))


def continued_beat(end_to_end: float, F_from: float, F_to: float, nodes: int, dt: float,
                   t_seed: float, t_end: float) -> dict:
    """Cold start at ``F_from`` (unloaded pre-stressed rod, load at t = 0) for ``t_seed`` s, then
    the load set to ``F_to`` from the final state for ``t_end`` s: which beating state does the
    rod keep?  The dominant POD mode and the fundamental of the second run's last half."""
    from types import SimpleNamespace

    from ..errors import ConvergenceError
    from ..sim import RecordSpec, simulate
    from .common import paper_scene
    sc = paper_scene(end_to_end, F_from, "stokes")
    s_pts = tuple(np.linspace(0.0, sc.rod.length, 33))
    every = max(1, int(round(0.02 / dt)))
    t0 = time.perf_counter()
    try:
        spec = RecordSpec(every=every, positions_at=s_pts, shear_midspan=False, closure=False)
        seed = simulate(sc, t_end=t_seed, dt=dt, nodes=nodes, record=spec)
        seed_modes = beat_modes(SimpleNamespace(t=seed.t, x=seed.records["positions"],
                                                steady_from=None))
        tr = simulate(paper_scene(end_to_end, F_to, "stokes"), t_end=t_end, dt=dt, nodes=nodes,
                      initial=seed.state, record=spec)
    except ConvergenceError as exc:
        return {"end_to_end": end_to_end, "F_from": F_from, "F_to": F_to, "failure": str(exc),
                "runtime_s": time.perf_counter() - t0}
    bm = beat_modes(SimpleNamespace(t=tr.t, x=tr.records["positions"], steady_from=None))
    return {"end_to_end": end_to_end, "F_from": F_from, "F_to": F_to,
            "seed_mode": seed_modes["dominant_mode"], "seed_hz": seed_modes["frequency_hz"],
            "mode": bm["dominant_mode"], "frequency_hz": bm["frequency_hz"],
            "energy": bm["energy"][:2], "failure": None, "runtime_s": time.perf_counter() - t0}


def largest_step(freqs) -> tuple[float, int] | None:
    """(largest ratio freqs[i + 1] / freqs[i], its i) over a sequence in load order; None for
    fewer than two values."""
    if len(freqs) < 2:
        return None
    return max((b / a, i) for i, (a, b) in enumerate(zip(freqs[:-1], freqs[1:])))


def first_jumps(rows, below: float = 28.0) -> dict:
    """Per slack (Stokes), the largest ratio of the fundamentals of neighbouring loads of the
    shared grid below ``below`` N/m (where the dedicated jump scan starts), when above 1.25:
    ``F_below``, ``F_above``, ``f_below``, ``f_above``, ``ratio``, ``mode_below``, ``mode_above``.
    """
    out = {}
    for e in sorted({w["end_to_end"] for w in rows}):
        pts = sorted((w["F"], w["frequency_hz"], w["modes"]["dominant_mode"])
                     for w in where(rows, end_to_end=e, drag="stokes")
                     if w["frequency_hz"] and w["F"] < below)
        step = largest_step([f for _, f, _ in pts])
        if step is not None and step[0] > 1.25:
            (Fa, fa, ma), (Fb, fb, mb) = pts[step[1]], pts[step[1] + 1]
            out[e] = {"F_below": Fa, "F_above": Fb, "f_below": fa, "f_above": fb,
                      "ratio": step[0], "mode_below": ma, "mode_above": mb}
    return out


def jump_numerics(quick: bool) -> dict:
    """Grid, step, length and loads of the Stokes second-critical-limit scan.

    The mode past the limit beats at ~5 Hz with strong 3rd-6th harmonics: dt = 0.005 s keeps
    ~40 steps per fundamental period (quick), 0.0025 s when not quick; the positions are recorded
    every 0.02 s (`common._beating_run`), >= 9 samples per fundamental period.
    """
    if quick:
        # 0.95 only: at 0.9 the jump needs dt = 0.0025 s (at 0.005 s no jump up to 34 N/m)
        # 30 s: ~150 periods of the 5 Hz mode, its POD settled from ~10 s on
        return {"nodes": 96, "dt": 0.005, "t_end": 30.0, "loads": {0.95: (20.0, 26.0, 29.0)}}
    return {"nodes": 128, "dt": 0.0025, "t_end": 60.0,
            "loads": {0.9: (28.0, 30.0, 32.0, 34.0, 35.0, 36.0, 37.0, 38.0, 40.0, 44.0),
                      0.95: (16.0, 18.0, 20.0, 22.0, 24.0, 26.0, 28.0, 30.0, 34.0)}}


def morrison_numerics(quick: bool) -> dict:
    """Dense Morrison grid for alpha: F = k F_cr, k = 2 ... 6."""
    ks = (2.0, 2.5, 3.0, 3.5, 4.0, 5.0, 6.0)
    if quick:
        return {"nodes": 32, "dt": 0.01, "t_end": 32.0, "slacks": (0.9,),
                "k": (2.0, 3.0, 4.0, 5.0, 6.0)}
    return {"nodes": 128, "dt": 0.005, "t_end": 60.0, "slacks": (0.9, 0.8, 0.7), "k": ks}


def _row(r) -> dict:
    bm = beat_modes(r)
    return {"end_to_end": r.end_to_end, "F": r.F, "drag": r.drag,
            "frequency_hz": r.frequency_hz,
            "shear_dominant_hz": r.shear_hz, "modes": bm, "run": r}


def _table_row(w) -> tuple:
    r, bm = w["run"], w["modes"]
    return (r.end_to_end, r.drag, r.F, r.nodes, r.dt, r.t_end, w["frequency_hz"],
            w["shear_dominant_hz"], r.steady_from, r.amplitude, bm["dominant_mode"],
            " ".join(str(m) for m in bm["mode_numbers"]),
            " ".join(f"{e:.3f}" for e in bm["energy"]), bm["nodes_median"],
            bm["samples_per_period"], r.runtime_s, r.newton_mean,
            r.failure or ("" if r.steady_from is not None else "not steady"))


HEADER = ["L_ee_over_L", "drag", "F", "nodes", "dt", "t_end", "frequency_hz",
          "shear_dominant_hz", "steady_from_s", "amplitude_m", "dominant_mode", "pod_mode_numbers",
          "pod_energy", "median_sign_changes", "samples_per_period", "runtime_s", "newton_mean",
          "note"]


def _grids(quick: bool) -> dict:
    """The study's three sets of beating runs and their numerics: the shared load grid (both
    drags), the dedicated scan across the Stokes jump, the dense Morrison grid."""
    slacks = (0.9, 0.7) if quick else (0.95, 0.9, 0.8, 0.7)
    loads = (13.0, 15.0, 25.0) if quick else \
        (12.0, 13.0, 14.0, 15.0, 16.0, 18.0, 20.0, 22.0, 25.0, 28.0, 32.0, 36.0, 40.0, 50.0)
    num, jn, mn = numerics(quick), jump_numerics(quick), morrison_numerics(quick)
    # quick: Morrison on the shared grid only at the shapes' 15 N/m (its exponent comes from
    # the dense Morrison grid), and the 0.7 slack only there too (the first jump is read at 0.9)
    drag_loads = {"stokes": loads, "morrison": (15.0,) if quick else loads}
    at_slack = {e: (15.0,) if quick and e != 0.9 else loads for e in slacks}
    f_cr = spectral_onsets(tuple(slacks) + tuple(mn["slacks"]))
    cases = {
        "grid": [(e, F, d, num["nodes"], num["dt"], num["t_end"]) for d in ("stokes", "morrison")
                 for e in slacks for F in drag_loads[d] if F > f_cr[e] and F in at_slack[e]],
        "jump_scan": [(e, F, "stokes", jn["nodes"], jn["dt"], jn["t_end"])
                      for e, Fs in jn["loads"].items() for F in Fs],
        "morrison": [(e, round(k * f_cr[e], 2), "morrison", mn["nodes"], mn["dt"], mn["t_end"])
                     for e in mn["slacks"] for k in mn["k"]]}
    return {"slacks": slacks, "loads": loads, "num": num, "jn": jn, "mn": mn, "f_cr": f_cr,
            "cases": cases}


def morrison_law(mrows, mn: dict, f_cr: dict) -> dict:
    """The Morrison power law on the dense grid: per slack and with one common slope (an
    intercept per slack), the same over 3.5-6 F_cr alone, and the largest neighbour ratio."""
    fits, groups = {}, []
    for e in mn["slacks"]:
        pts = sorted((w["F"], w["frequency_hz"]) for w in where(mrows, end_to_end=e)
                     if w["frequency_hz"])
        if len(pts) >= 3:
            F, f = np.array(pts).T
            a, c, da = power_fit(F, f)
            fits[e] = {"alpha": a, "c": c, "alpha_err": da, "F": list(F), "f": list(f)}
            groups.append((F, f))
    pooled = None
    if len(groups) >= 2 or (groups and len(groups[0][0]) >= 3):
        a, _, da = common_slope_fit(groups)
        pooled = {"alpha": a, "alpha_err": da, "n": int(sum(len(F) for F, _ in groups))}
        for v in fits.values():
            v["alpha_all"], v["alpha_all_err"] = a, da
    # upper half of the range alone: is alpha still drifting with F/F_cr?
    upper = [(F[F >= 3.5 * f_cr[e] - 1e-9], f[F >= 3.5 * f_cr[e] - 1e-9])
             for e, (F, f) in zip([e for e in mn["slacks"] if e in fits], groups)]
    upper = [g for g in upper if len(g[0]) >= 2]
    pooled_upper = None
    if upper and sum(len(F) for F, _ in upper) > len(upper) + 1:
        a, _, da = common_slope_fit(upper)
        pooled_upper = {"alpha": a, "alpha_err": da}
    ratios = [step[0] for step in
              (largest_step([w["frequency_hz"] for w in sorted(where(mrows, end_to_end=e),
                                                               key=lambda w: w["F"])
                             if w["frequency_hz"]]) for e in fits) if step is not None]
    return {"fits": fits, "pooled": pooled, "pooled_upper": pooled_upper,
            "max_ratio": max(ratios) if ratios else None}


def stokes_jumps(jrows, slacks) -> dict:
    """Per slack of the dedicated scan, the largest ratio of neighbouring loads' fundamentals
    (from the shapes' leading POD coefficient) and what changes across it."""
    jumps = {}
    for e in slacks:
        pts = sorted((w for w in where(jrows, end_to_end=e) if w["modes"]["frequency_hz"]),
                     key=lambda w: w["F"])
        step = largest_step([w["modes"]["frequency_hz"] for w in pts])
        if step is None:
            continue
        q, i = step
        lo, hi = pts[i], pts[i + 1]
        jumps[e] = {"ratio": q, "F_below": lo["F"], "F_above": hi["F"],
                    "f_below": lo["modes"]["frequency_hz"], "f_above": hi["modes"]["frequency_hz"],
                    "mode_below": lo["modes"]["dominant_mode"],
                    "mode_above": hi["modes"]["dominant_mode"],
                    "modes_below": lo["modes"]["mode_numbers"][:2],
                    "modes_above": hi["modes"]["mode_numbers"][:2],
                    "energy_below": lo["modes"]["energy"][:2],
                    "energy_above": hi["modes"]["energy"][:2],
                    "steady_below": lo["run"].steady_from is not None,
                    "steady_above": hi["run"].steady_from is not None,
                    "samples_per_period_above": hi["modes"]["samples_per_period"],
                    # loads of the scan whose dominant mode is not that of the lowest load
                    "high_mode_loads": [w["F"] for w in pts if w["modes"]["dominant_mode"]
                                        != pts[0]["modes"]["dominant_mode"]],
                    "scan": [(w["F"], w["modes"]["frequency_hz"], w["modes"]["dominant_mode"])
                             for w in pts]}
    return jumps


def continue_across(jumps: dict, jn: dict, workers: int) -> list[dict]:
    """Hysteresis at each jump: each state continued across it from the other load's final
    state; marks the jumps where both states survive (``bistable``)."""
    cases = []
    for e, j in jumps.items():
        if j["ratio"] > 1.3:
            cases += [(e, j["F_below"], j["F_above"]), (e, j["F_above"], j["F_below"])]
    t_half = 0.5 * jn["t_end"]
    cont = run_many(continued_beat, [(e, a, b, jn["nodes"], jn["dt"], t_half, t_half)
                                     for e, a, b in cases], workers)
    for e, j in jumps.items():
        cs = [c for c in where(cont, end_to_end=e) if c["failure"] is None]
        j["continued"] = [(c["F_from"], c["F_to"], c["seed_mode"], c["mode"], c["frequency_hz"])
                          for c in cs]
        j["bistable"] = len(cs) == 2 and all(c["mode"] == c["seed_mode"] for c in cs)
    return cont


def slack_spreads(rows, fits: dict, loads, slacks) -> tuple[dict, dict]:
    """Relative spread of the Morrison frequency over the slacks at each load: on the shared
    grid, and on the dense grid with each slack's f(F) interpolated (log-log) at common loads."""
    spread = {}
    for F in loads:
        fs = [w["frequency_hz"] for w in where(rows, drag="morrison", F=F) if w["frequency_hz"]]
        if len(fs) == len(slacks):
            spread[F] = (max(fs) - min(fs)) / np.mean(fs)
    dense = {}
    if len(fits) >= 2:
        lo_F = max(min(v["F"]) for v in fits.values())
        hi_F = min(max(v["F"]) for v in fits.values())
        if hi_F > lo_F:
            for F in np.geomspace(lo_F, hi_F, 5):
                fs = [float(np.exp(np.interp(np.log(F), np.log(v["F"]), np.log(v["f"]))))
                      for v in fits.values()]
                dense[float(F)] = (max(fs) - min(fs)) / np.mean(fs)
    return spread, dense


def compute(quick: bool, workers: int = 2, cache: RunCache | None = None) -> dict:
    """Every number of the study (no files); the beating runs from ``cache`` where given."""
    t_all = time.perf_counter()
    g = _grids(quick)
    runs, runtime = {}, {}
    for name, cases in g["cases"].items():
        t0 = time.perf_counter()
        runs[name] = [_row(r) for r in beating_runs(cases, workers, cache)]
        runtime[name] = time.perf_counter() - t0
    law = morrison_law(runs["morrison"], g["mn"], g["f_cr"])
    jumps = stokes_jumps(runs["jump_scan"], g["jn"]["loads"])
    t0 = time.perf_counter()
    cont = continue_across(jumps, g["jn"], workers)
    runtime["hysteresis"] = time.perf_counter() - t0
    spread, dense = slack_spreads(runs["grid"], law["fits"], g["loads"], g["slacks"])
    return {**g, **law, "runs": runs, "jumps": jumps, "continued": cont, "spread": spread,
            "dense_spread": dense, "first_jumps": first_jumps(runs["grid"]),
            "runtime": runtime, "runtime_s": time.perf_counter() - t_all}


def _morrison_claims(r: dict) -> list[dict]:
    out, mn, fits, pooled, upper = [], r["mn"], r["fits"], r["pooled"], r["pooled_upper"]
    if pooled:
        a, da = pooled["alpha"], pooled["alpha_err"]
        lo, hi = a - 2 * da, a + 2 * da
        verdict = ("confirmed" if 1 < lo and hi < 4 / 3 and a - 1 < 4 / 3 - a else
                   "partly" if 1 < a < 4 / 3 or (lo < 4 / 3 and hi > 1) else "refuted")
        out.append(Claim(
            "Morrison: f ~ |F|^alpha for |F| >> F_cr with 1 < alpha < 4/3, closer to 1",
            "1 < alpha < 4/3",
            f"alpha = {a:.3f} +- {da:.3f} (common slope over {pooled['n']} runs, F = 2-6 F_cr, "
            f"{mn['nodes']} nodes, dt {mn['dt']:g} s, {mn['t_end']:g} s runs); per slack "
            + ", ".join(f"{e}: {w['alpha']:.3f}+-{w['alpha_err']:.3f}" for e, w in fits.items())
            + (f"; over 3.5-6 F_cr alone {upper['alpha']:.3f}+-{upper['alpha_err']:.3f}"
               if upper else ""),
            "-", verdict,
            "standard errors from the least-squares residuals (fixed-slack intercepts); "
            "verdict on alpha +- 2 s.e.").as_dict())
    spread, dense = r["spread"], r["dense_spread"]
    if len(spread) >= 2:
        Fs = sorted(spread)
        falls = spread[Fs[-1]] < spread[Fs[0]]
        text = (f"relative spread over slacks {spread[Fs[0]]:.3f} at {Fs[0]:g} N/m, "
                f"{spread[Fs[-1]]:.3f} at {Fs[-1]:g} N/m (shared grid)")
        dense_falls = None
        if dense:
            Ds = sorted(dense)
            dense_falls = dense[Ds[-1]] < dense[Ds[0]]
            text += "; dense grid " + ", ".join(f"{dense[F]:.3f} at {F:.1f}" for F in Ds) + " N/m"
        verdict = ("confirmed" if falls and dense_falls in (None, True) else
                   "partly" if falls or dense_falls else "refuted")
        out.append(Claim("Morrison: the pre-stress matters less as |F|/F_cr grows",
                         "Fig. 5b", text, "-", verdict,
                         "" if dense_falls in (None, True) else
                         "the slack curves cross near 2 F_cr and part again above it: the "
                         "spread is smallest at the crossing, not in the limit F >> F_cr"
                         ).as_dict())
    return out


def _first_jump_claim(r: dict) -> dict:
    first, num, morr = r["first_jumps"], r["num"], r["max_ratio"]
    return Claim(
        "Stokes: a first jump soon past the fold, within mode 1 (a slow beating branch from "
        "the fold ends; not in the paper's text, which may mean it by its second limit)",
        "frequency 'undergoes a sudden increase' (Fig. 5a); the slack ordering of the "
        "frequencies changes at 18 N/m",
        "; ".join(f"L_ee/L = {e}: x{j['ratio']:.2f} between {j['F_below']:g} and "
                  f"{j['F_above']:g} N/m ({j['f_below']:.3f} -> {j['f_above']:.3f} Hz), "
                  f"mode {j['mode_below']} -> {j['mode_above']}"
                  for e, j in sorted(first.items(), reverse=True))
        + f" ({num['nodes']} nodes, dt {num['dt']:g} s)", "-",
        "new", "the largest ratio of neighbouring loads' fundamentals below the dedicated "
        "jump scan, Stokes, shared load grid; Morrison's largest is "
        + (f"x{morr:.2f}" if morr else "-")).as_dict()


def _second_jump_claim(r: dict) -> dict:
    jumps, jn, morr = r["jumps"], r["jn"], r["max_ratio"]
    parts, notes = [], []
    for e, j in jumps.items():
        parts.append(f"L_ee/L = {e}: x{j['ratio']:.2f} between {j['F_below']:g} and "
                     f"{j['F_above']:g} N/m ({j['f_below']:.3f} -> {j['f_above']:.3f} Hz), "
                     f"dominant mode {j['mode_below']} -> {j['mode_above']} (POD pair "
                     f"{j['modes_below']} -> {j['modes_above']})")
        lo_loads = [F for F, _, m in j["scan"] if F > j["F_above"] and m == j["mode_below"]]
        if lo_loads:
            notes.append(f"at {e} the cold start gives the low mode again at {lo_loads} N/m")
        for Fa, Fb, m0, m1, fq in j.get("continued", []):
            notes.append(f"at {e}: mode-{m0} state continued {Fa:g} -> {Fb:g} N/m "
                         + ("keeps" if m1 == m0 else "ends in") + f" mode {m1} ({fq:.3f} Hz)")
    best = max(jumps.values(), key=lambda j: j["ratio"])
    higher = all((j["mode_above"] or 0) > (j["mode_below"] or 0) for j in jumps.values())
    bistable = any(j.get("bistable") for j in jumps.values())
    # a jump with a higher mode and none under Morrison confirms the observation; when the
    # two states coexist on both sides the "limit" is where the cold start (the paper's
    # protocol) changes basin, not a sharp critical load: partly
    verdict = ("partly" if bistable else "confirmed") if (
        best["ratio"] > 1.3 and higher and (morr is None or morr < 1.3)) else \
        ("partly" if best["ratio"] > 1.3 else "refuted")
    return Claim(
        "Stokes: the frequency jumps at a second critical limit (absent under Morrison); "
        "a higher mode takes over",
        "sudden increase (Fig. 5a), 'may be related to activation of higher order modes'",
        "; ".join(parts) + f" ({jn['nodes']} nodes, dt {jn['dt']:g} s, {jn['t_end']:g} s runs)",
        "-", verdict,
        "fundamental from the leading POD coefficient of x1(s,t) (>= "
        f"{min(j['samples_per_period_above'] or 0 for j in jumps.values()):.0f} samples per "
        "period); mode number = interior sign changes + 1; largest Morrison neighbour ratio "
        + (f"x{morr:.2f}" if morr else "-")
        + ("; " + "; ".join(notes) if notes else "")
        + "".join(f"; at {e} both beating states coexist on both sides of the jump (bistable "
                  "window): there the limit is where the cold start changes basin, not a sharp "
                  "critical load" for e, j in jumps.items() if j.get("bistable"))).as_dict()


def claims(r: dict) -> list[dict]:
    """The paper's claims against the numbers of `compute`; every verdict computed from them."""
    out = _morrison_claims(r)
    if r["first_jumps"]:
        out.append(_first_jump_claim(r))
    if r["jumps"]:
        out.append(_second_jump_claim(r))
    return out


def write(r: dict, out: Path) -> list[str]:
    """The study's tables, one per set of runs and the continuations across the jumps."""
    runs = r["runs"]
    paths = [write_csv(out / name, HEADER, [_table_row(w) for w in runs[key]])
             for name, key in (("frequency.csv", "grid"), ("frequency_jump.csv", "jump_scan"),
                               ("frequency_morrison.csv", "morrison"))]
    paths.append(write_csv(
        out / "frequency_hysteresis.csv",
        ["L_ee_over_L", "F_from", "F_to", "seed_mode", "seed_hz", "mode", "frequency_hz",
         "runtime_s", "failure"],
        [(c["end_to_end"], c["F_from"], c["F_to"], c.get("seed_mode"), c.get("seed_hz"),
          c.get("mode"), c.get("frequency_hz"), c["runtime_s"], c["failure"] or "")
         for c in r["continued"]]))
    return [str(p) for p in paths]


def _plot(r: dict, out: Path) -> Path:
    from ..plots.studies import plot_frequency

    def points(ws):
        return [{"end_to_end": w["end_to_end"], "F": w["F"], "drag": w["drag"],
                 "frequency_hz": w["frequency_hz"], "mode": w["modes"]["dominant_mode"]}
                for w in ws]
    runs = r["runs"]
    return plot_frequency(points(runs["grid"]), r["fits"], out / "frequency.png",
                          scan=points(runs["jump_scan"]), dense=points(runs["morrison"]))


def _numbers(r: dict) -> dict:
    jn = r["jn"]
    return {"fits": {str(k): v for k, v in r["fits"].items()}, "pooled": r["pooled"],
            "pooled_upper": r["pooled_upper"], "morrison_max_ratio": r["max_ratio"],
            "spread": {str(k): v for k, v in r["spread"].items()},
            "dense_spread": {str(k): v for k, v in r["dense_spread"].items()},
            "jumps": {str(k): v for k, v in r["jumps"].items()},
            "discarded": sum(1 for ws in r["runs"].values() for w in ws
                             if w["frequency_hz"] is None),
            "numerics": r["num"],
            "jump_numerics": {**jn, "loads": {str(k): v for k, v in jn["loads"].items()}},
            "morrison_numerics": r["mn"], "runtime_s": r["runtime"],
            "jump_rows": [{k: v for k, v in w.items() if k != "run"}
                          for w in r["runs"]["jump_scan"]]}


def run(quick: bool, out: Path, workers: int = 2, cache: RunCache | None = None) -> dict:
    t_all = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    r = compute(quick, workers, cache)
    return {"name": NAME, "claims": claims(r), "numbers": _numbers(r),
            "outputs": write(r, out) + [str(_plot(r, out))], "runtime_s": time.perf_counter() - t_all}
