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


def run(quick: bool, out: Path, workers: int = 2) -> dict:
    t_all = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    from ..stability import critical_load
    rows = []
    sc = paper_scene(0.9, 0.0, "stokes")
    ref = critical_load(sc, "follower_density", N=48, N_refine=64).value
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
    t_end = 30.0 if quick else 60.0
    grid = [(n, 0.005, t_end) for n in ((16, 32, 64) if quick else (16, 32, 64, 128))]
    steps = [(32, dt, t_end) for dt in ((0.04, 0.02, 0.01, 0.005) if quick else
                                       (0.04, 0.02, 0.01, 0.005, 0.0025))]
    res = run_many(_beat, grid + steps, workers)
    rg, rs = res[:len(grid)], res[len(grid):]
    for (n, dt, _), (f, rt) in zip(grid, rg):
        rows.append({"quantity": "beating frequency", "knob": "simulator nodes", "setting": n,
                     "value": f, "error": abs(f / rg[-1][0] - 1) if f and rg[-1][0] else None,
                     "runtime_s": rt})
    for (n, dt, _), (f, rt) in zip(steps, rs):
        rows.append({"quantity": "beating frequency", "knob": "dt", "setting": dt, "value": f,
                     "error": abs(f / rs[-1][0] - 1) if f and rs[-1][0] else None,
                     "runtime_s": rt})
    keys = ["quantity", "knob", "setting", "value", "error", "runtime_s"]
    write_csv(out / "work_precision.csv", keys, [[r[k] for k in keys] for r in rows])
    from ..plots.studies import plot_work_precision
    png = plot_work_precision(rows, out / "work_precision.png")
    fold_rows = [r for r in rows if r["knob"] == "simulator nodes" and r["quantity"] == "F_cr fold"]
    order = np.polyfit(np.log([r["setting"] for r in fold_rows]),
                       np.log([r["error"] for r in fold_rows]), 1)[0]
    claims = [Claim("Box scheme second order in space (fold location)", "second order",
                    f"observed order {-order:.2f}", f"reference N=64: {ref:.6f} N/m",
                    "confirmed" if abs(-order - 2) < 0.3 else "partly").as_dict()]
    cal, cal_outputs = calibration(quick, out)
    claims.append(cal)
    return {"name": NAME, "claims": claims, "numbers": {"rows": rows, "spectral_ref": ref},
            "outputs": [str(out / "work_precision.csv"), str(png)] + cal_outputs,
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
