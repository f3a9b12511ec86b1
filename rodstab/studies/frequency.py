"""Study 5, beating frequency against the load (paper Fig. 5a, b).

Physics: the Table 1 rod at several slacks, both drags, loads from just past F_cr to ~3.5 F_cr,
each run started from the unloaded pre-stressed state with the load applied at t = 0.  Steady
state only: the run is split into 8 s windows, and it is steady from the first window from which
every window's dominant frequency is within 1 % and its RMS within 3 % of the last window's
(`rodstab.studies.common.steady_window`); a run whose last two windows disagree is discarded
(listed as "not steady").  Morrison: log-log fit f ~ F^alpha over F >= 2 F_cr, the standard
error of alpha from the regression residuals.  Stokes: the "second critical limit" is the
largest jump of f between neighbouring loads; which mode takes over is read from the number of
nodes (interior minima of the RMS transverse excursion along s) before and after it.
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from .common import Claim, beating_runs, write_csv
from .shapes import numerics

NAME = "frequency"
F_CR = {0.95: 10.95, 0.9: 11.18, 0.8: 11.64, 0.7: 12.08}   # spectral folds (N/m), for the fits


def oscillation_nodes(run) -> int | None:
    """Interior nodes of the beating: local minima of the RMS transverse (e1) excursion along
    s over the steady part (the clamped ends excluded)."""
    if run.steady_from is None:
        return None
    i0 = int(np.searchsorted(run.t, run.steady_from))
    x = run.x[i0:, :, 0]
    rms = np.std(x, axis=0)
    inner = rms[1:-1]
    mins = (inner[1:-1] < inner[:-2]) & (inner[1:-1] < inner[2:]) & \
        (inner[1:-1] < 0.5 * inner.max())
    return int(np.sum(mins))


def power_fit(F, f):
    """Slope, intercept and slope standard error of log f against log F."""
    X, Y = np.log(F), np.log(f)
    A = np.stack([X, np.ones_like(X)], 1)
    coef, res, *_ = np.linalg.lstsq(A, Y, rcond=None)
    dof = max(X.size - 2, 1)
    s2 = float(np.sum((A @ coef - Y) ** 2)) / dof
    cov = s2 * np.linalg.inv(A.T @ A)
    return float(coef[0]), float(coef[1]), float(np.sqrt(cov[0, 0]))


def run(quick: bool, out: Path, workers: int = 2) -> dict:
    t_all = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    num = numerics(quick)
    slacks = (0.9, 0.7) if quick else (0.95, 0.9, 0.8, 0.7)
    loads = (13.0, 15.0, 18.0, 25.0, 35.0) if quick else \
        (12.0, 13.0, 14.0, 15.0, 16.0, 18.0, 20.0, 22.0, 25.0, 28.0, 32.0, 36.0, 40.0, 50.0)
    cases = [(e, F, d, num["nodes"], num["dt"], num["t_end"]) for d in ("stokes", "morrison")
             for e in slacks for F in loads if F > F_CR[e]]
    runs = beating_runs(cases, workers)
    rows, table = [], []
    for r in runs:
        nodes_ = oscillation_nodes(r)
        rows.append({"end_to_end": r.end_to_end, "F": r.F, "drag": r.drag,
                     "frequency_hz": r.frequency_hz, "nodes": nodes_})
        table.append((r.end_to_end, r.drag, r.F, r.frequency_hz, r.steady_from, r.amplitude,
                      nodes_, r.runtime_s, r.newton_mean, r.failure or
                      ("" if r.steady_from is not None else "not steady")))
    write_csv(out / "frequency.csv", ["L_ee_over_L", "drag", "F", "frequency_hz",
                                      "steady_from_s", "amplitude_m", "oscillation_nodes",
                                      "runtime_s", "newton_mean", "note"], table)
    # Morrison power law over F >= 2 F_cr
    fits = {}
    allF, allf = [], []
    for e in slacks:
        pts = [(r["F"], r["frequency_hz"]) for r in rows if r["drag"] == "morrison"
               and r["end_to_end"] == e and r["frequency_hz"] and r["F"] >= 2 * F_CR[e]]
        if len(pts) >= 2:
            F, f = np.array(pts).T
            a, c, da = power_fit(F, f)
            fits[e] = {"alpha": a, "c": c, "alpha_err": da, "F": list(F)}
            allF += list(F)
            allf += list(f)
    if len(allF) >= 2:
        a, c, da = power_fit(np.array(allF), np.array(allf))
        for v in fits.values():
            v["alpha_all"], v["alpha_all_err"] = a, da
    # Stokes second critical limit
    jumps = {}
    for e in slacks:
        pts = sorted([(r["F"], r["frequency_hz"], r["nodes"]) for r in rows
                      if r["drag"] == "stokes" and r["end_to_end"] == e and r["frequency_hz"]])
        if len(pts) >= 2:
            ratios = [(pts[i + 1][1] / pts[i][1], i) for i in range(len(pts) - 1)]
            q, i = max(ratios)
            jumps[e] = {"ratio": q, "F_below": pts[i][0], "F_above": pts[i + 1][0],
                        "f_below": pts[i][1], "f_above": pts[i + 1][1],
                        "nodes_below": pts[i][2], "nodes_above": pts[i + 1][2]}
    from ..plots.studies import plot_frequency
    png = plot_frequency(rows, fits, out / "frequency.png")
    claims = []
    if fits:
        v = next(iter(fits.values()))
        a, da = v.get("alpha_all", v["alpha"]), v.get("alpha_all_err", v["alpha_err"])
        claims.append(Claim("Morrison: f ~ |F|^alpha for |F| >> F_cr with 1 < alpha < 4/3, "
                            "closer to 1", "1 < alpha < 4/3",
                            f"alpha = {a:.3f} +- {da:.3f} (pooled, F >= 2 F_cr); per slack "
                            + ", ".join(f"{e}: {w['alpha']:.3f}+-{w['alpha_err']:.3f}"
                                        for e, w in fits.items()), "-",
                            "confirmed" if 1 < a < 4 / 3 and a - 1 < 4 / 3 - a else
                            ("partly" if 1 < a < 4 / 3 else "refuted")).as_dict())
        spread = {}
        for F in loads:
            fs = [r["frequency_hz"] for r in rows if r["drag"] == "morrison" and r["F"] == F
                  and r["frequency_hz"]]
            if len(fs) == len(slacks):
                spread[F] = (max(fs) - min(fs)) / np.mean(fs)
        if len(spread) >= 2:
            Fs = sorted(spread)
            claims.append(Claim("Morrison: the pre-stress matters less as |F|/F_cr grows",
                                "Fig. 5b", f"relative spread over slacks {spread[Fs[0]]:.3f} at "
                                f"{Fs[0]:g} N/m, {spread[Fs[-1]]:.3f} at {Fs[-1]:g} N/m", "-",
                                "confirmed" if spread[Fs[-1]] < spread[Fs[0]] else "refuted"
                                ).as_dict())
    if jumps:
        best = max(jumps.items(), key=lambda kv: kv[1]["ratio"])
        e, j = best
        claims.append(Claim("Stokes: the frequency jumps at a second critical limit (absent "
                            "under Morrison)", "sudden increase (Fig. 5a)",
                            f"largest jump x{j['ratio']:.2f} between {j['F_below']:g} and "
                            f"{j['F_above']:g} N/m at L_ee/L = {e}; oscillation nodes "
                            f"{j['nodes_below']} -> {j['nodes_above']}", "-",
                            "confirmed" if j["ratio"] > 1.3 else "not checked",
                            "a higher mode (more nodes) takes over" if
                            (j["nodes_above"] or 0) > (j["nodes_below"] or 0) else
                            "no change in the number of nodes").as_dict())
    discarded = sum(1 for r in runs if r.steady_from is None)
    return {"name": NAME, "claims": claims,
            "numbers": {"fits": {str(k): v for k, v in fits.items()},
                        "jumps": {str(k): v for k, v in jumps.items()}, "discarded": discarded,
                        "numerics": num},
            "outputs": [str(out / "frequency.csv"), str(png)],
            "runtime_s": time.perf_counter() - t_all}
