"""Error against run time: what each solver's resolution buys.

* Spectral N: the fold F_cr at L_ee/L = 0.9 (`critical_load`) for N = 32..56 against N = 64.
* Simulator grid: the end of the simulator's own static branch (the fold its time runs see; the
  onset detector agrees with it to its bracket) for 16..128 nodes against the Chebyshev value.
* Simulator grid and time step: the beating frequency (fundamental of the shape cycle) at
  |F| = 15 N/m, L_ee/L = 0.9, Stokes, against the finest run of each sweep (grid at
  dt = 0.005 s; time step at 32 nodes).
* Error estimates: `rodstab.calibration` (its quick set when quick), each default answer's
  reported estimate against its actual error from an independent reference, and run time.
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ..sim import RecordSpec, simulate
from ..sim.static import static_branch_end
from ..files import write_csv
from .common import Claim, beat_modes, paper_scene, run_many

NAME = "workprecision"


def static_fold(nodes: int, lo: float = 10.0, hi: float = 14.0, bisections: int = 18):
    """End of the simulator's static branch in F (N/m) at L_ee/L = 0.9, and the time it took."""
    t0 = time.perf_counter()
    fold = static_branch_end(paper_scene(0.9, 0.0, "stokes"), nodes, lo, hi, bisections)
    return fold, time.perf_counter() - t0


def _beat(nodes, dt, t_end):
    """Beating frequency (Hz) at 15 N/m, L_ee/L = 0.9, Stokes: the fundamental of the shape
    cycle over the second half (`common.beat_modes`; the mid-span shear force's strongest line
    can be a harmonic), and the run time."""
    from types import SimpleNamespace
    sc = paper_scene(0.9, 15.0, "stokes")
    s_pts = tuple(np.linspace(0.0, sc.rod.length, 33))
    spec = RecordSpec(every=max(1, int(round(0.01 / dt))), closure=False, shear_midspan=False,
                      positions_at=s_pts)
    tr = simulate(sc, t_end=t_end, dt=dt, nodes=nodes, record=spec)
    bm = beat_modes(SimpleNamespace(t=tr.t, x=tr.records["positions"], steady_from=None))
    return bm["frequency_hz"], tr.runtime_s


def _fold_rows(quick: bool, sc, ref: float) -> list[dict]:
    """The fold's error against Chebyshev N and against the simulator's nodes."""
    from ..stability import critical_load
    rows = []
    # below N = 32 no eigenvalue of this buckled rod is trusted (UnresolvedSpectrum)
    for N in ((32, 40) if quick else (32, 40, 48, 56)):
        t0 = time.perf_counter()
        cp = critical_load(sc, "follower_density", N=N, N_refine=N)
        rows.append({"quantity": "F_cr fold", "knob": "Chebyshev N", "setting": N,
                     "value": cp.value, "error": abs(cp.value / ref - 1),
                     "runtime_s": time.perf_counter() - t0})
    for n in ((16, 32, 64) if quick else (16, 32, 64, 128, 256)):
        v, rt = static_fold(n)
        rows.append({"quantity": "F_cr fold", "knob": "simulator nodes", "setting": n,
                     "value": v, "error": abs(v / ref - 1), "runtime_s": rt})
    return rows


def _beat_rows(quick: bool, workers: int) -> list[dict]:
    """The beating frequency's error against the nodes and against dt (the finest as
    reference)."""
    t_end = 30.0 if quick else 60.0
    grid = [(n, 0.005, t_end) for n in ((16, 32, 64) if quick else (16, 32, 64, 128))]
    steps = [(32, dt, t_end) for dt in ((0.04, 0.02, 0.01, 0.005) if quick else
                                       (0.04, 0.02, 0.01, 0.005, 0.0025))]
    # the 32-node run at dt 0.005 s belongs to both scans: run it once
    unique = list(dict.fromkeys(grid + steps))
    done = dict(zip(unique, run_many(_beat, unique, workers)))
    rows = []
    for knob, cases in (("simulator nodes", grid), ("dt", steps)):
        out = [done[c] for c in cases]
        f_ref = out[-1][0]
        for (n, dt, _), (f, rt) in zip(cases, out):
            rows.append({"quantity": "beating frequency", "knob": knob,
                         "setting": n if knob == "simulator nodes" else dt, "value": f,
                         "error": abs(f / f_ref - 1) if f and f_ref else None, "runtime_s": rt})
    return rows


def compute(quick: bool, workers: int = 2) -> dict:
    """The work-precision rows of both solvers and the observed order of the box scheme."""
    t_all = time.perf_counter()
    from ..stability import critical_load
    sc = paper_scene(0.9, 0.0, "stokes")
    ref = critical_load(sc, "follower_density", N=48, N_refine=64).value
    rows = _fold_rows(quick, sc, ref) + _beat_rows(quick, workers)
    fold = [r for r in rows if r["knob"] == "simulator nodes" and r["quantity"] == "F_cr fold"]
    order = -np.polyfit(np.log([r["setting"] for r in fold]),
                        np.log([r["error"] for r in fold]), 1)[0]
    return {"rows": rows, "spectral_ref": ref, "order": order,
            "runtime_s": time.perf_counter() - t_all}


def claims(r: dict) -> list[dict]:
    return [Claim("Box scheme second order in space (fold location)", "second order",
                  f"observed order {r['order']:.2f}", f"reference N=64: {r['spectral_ref']:.6f} N/m",
                  "confirmed" if abs(r["order"] - 2) < 0.3 else "partly").as_dict()]


def run(quick: bool, out: Path, workers: int = 2) -> dict:
    t_all = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    r = compute(quick, workers)
    keys = ["quantity", "knob", "setting", "value", "error", "runtime_s"]
    csv_path = write_csv(out / "work_precision.csv", keys, [[w[k] for k in keys] for w in r["rows"]])
    from ..plots.studies import plot_work_precision
    png = plot_work_precision(r["rows"], out / "work_precision.png")
    cal, cal_outputs = calibration(quick, out)
    return {"name": NAME, "claims": claims(r) + [cal],
            "numbers": {"rows": r["rows"], "spectral_ref": r["spectral_ref"]},
            "outputs": [str(csv_path), str(png)] + cal_outputs,
            "runtime_s": time.perf_counter() - t_all}


def calibration(quick: bool, out: Path):
    """The calibration table (calibration.csv, calibration.png) and its claim: the estimates
    bound the actual errors in at least 90 % of the cases and are never 3x too small."""
    from ..calibration import as_dicts, calibrate, summary
    from ..plots.studies import plot_calibration
    rows = calibrate(quick=quick)
    s = summary(rows)
    d = as_dicts(rows)
    write_csv(out / "calibration.csv", list(d[0]), [list(r.values()) for r in d])
    png = plot_calibration(rows, out / "calibration.png")
    worst = max(rows, key=lambda r: r.ratio)
    claim = Claim("rodstab's error estimates are honest (not a claim of the paper)",
                  "-", f"{s['cases']} default answers: the estimate bounds the actual error in "
                  f"{100 * s['bounded_fraction']:.0f} %, worst error / estimate "
                  f"{s['worst_ratio']:.2g} ({worst.name}, {worst.command})",
                  "references: mpmath, closed forms, the other solver, refined runs",
                  "confirmed" if s["honest"] else "refuted",
                  "criterion: bounded in >= 90 % of the cases, never more than 3x too small; "
                  "see calibration.csv")
    return claim.as_dict(), [str(out / "calibration.csv"), str(png)]
