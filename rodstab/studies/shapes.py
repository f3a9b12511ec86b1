"""Study 3, beating shapes (paper Fig. 3): ten configurations over one period at |F| = 15 N/m.

Physics: the Table 1 rod clamped-clamped at several slacks (L - L_ee)/L, started as the paper does
from the unloaded pre-stressed state with the load applied at t = 0; past the fold the rod beats.
Stokes drag on top, Morrison below.  The period is that of the mid-span shear force over the
steady part of the run (criterion in `rodstab.studies.common.steady_window`), and the ten shapes
are picked at equal fractions of the last full period.  An animation (GIF, pillow) of one beat is
written for L_ee/L = 0.9 with Stokes drag.  Run time: quick (32 nodes, 40 s) ~1 min, full
(64 nodes, 60 s) ~2 min on 2 cores.
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ..files import write_csv
from .common import Claim, beating_runs, where

NAME = "shapes"


def numerics(quick: bool) -> dict:
    """Grid, step and length of the beating runs shared by shapes, harmonics and frequency."""
    # At L_ee/L = 0.9, 15 N/m (Stokes) a cold start's cycle depends on the numerics: from 96
    # nodes at dt 0.005 (128 at dt 0.0025-0.01) up it reaches 1.37 Hz, converged to 1e-3 in
    # nodes (96 / 128 / 256) and dt; 64 nodes or fewer carry it onto a slow branch (1.10 Hz)
    # that the converged equations do not have there.  Quick runs are shorter, never coarser
    # than that.
    return {"nodes": 96, "dt": 0.005, "t_end": 40.0} if quick else \
        {"nodes": 128, "dt": 0.005, "t_end": 60.0}


def one_period(run, n_frames: int = 10):
    """``n_frames`` shapes at equal fractions of the last full period, and the dense frames."""
    if run.frequency_hz is None or run.shapes.size == 0:
        return None, None
    T = 1.0 / run.frequency_hz
    times = run.shape_times
    t_stop = times[-1]
    sel = [int(np.argmin(np.abs(times - (t_stop - T + T * k / n_frames)))) for k in range(1, n_frames + 1)]
    dense = [i for i in range(times.size) if times[i] >= t_stop - T]
    return run.shapes[sel], run.shapes[dense]


def run(quick: bool, out: Path, workers: int = 2) -> dict:
    t_all = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    num = numerics(quick)
    slacks = (0.9, 0.7) if quick else (0.95, 0.9, 0.8, 0.7)
    cases = [(e, 15.0, d, num["nodes"], num["dt"], num["t_end"]) for d in ("stokes", "morrison")
             for e in slacks]
    runs = beating_runs(cases, workers)
    rows, panels = [], []
    gif = None
    from ..plots.studies import animate_beat, plot_shapes
    for r in runs:
        ten, dense = one_period(r)
        rows.append((r.end_to_end, r.drag, r.frequency_hz, r.steady_from, r.amplitude,
                     r.runtime_s, r.newton_mean, r.failure or ""))
        if ten is not None:
            panels.append({"end_to_end": r.end_to_end, "drag": r.drag, "shapes": ten,
                           "frequency_hz": r.frequency_hz})
            if where([r], end_to_end=0.9, drag="stokes"):
                gif = animate_beat(dense, out / "beat_0.9_stokes.gif",
                                   f"one beat, L_ee/L = 0.9, Stokes, {r.frequency_hz:.3f} Hz")
    write_csv(out / "shapes.csv", ["L_ee_over_L", "drag", "frequency_hz", "steady_from_s",
                                   "midspan_amplitude_m", "runtime_s", "newton_mean", "failure"],
              rows)
    png = plot_shapes(panels, out / "shapes.png")
    fS = {r.end_to_end: r.frequency_hz for r in where(runs, drag="stokes")}
    fM = {r.end_to_end: r.frequency_hz for r in where(runs, drag="morrison")}
    differ = all(fS[e] and fM[e] and abs(fS[e] / fM[e] - 1) > 0.05 for e in slacks)
    claims = [Claim("Beating configurations differ significantly between Stokes and Morrison",
                    "Fig. 3 (qualitative)",
                    "; ".join(f"{e}: S {fS[e] or 0:.3f} Hz, M {fM[e] or 0:.3f} Hz" for e in slacks),
                    "-", "confirmed" if differ else "refuted",
                    "frequencies at |F| = 15 N/m differ by more than 5 % at every slack"
                    ).as_dict()]
    outputs = [str(out / "shapes.csv"), str(png)] + ([str(gif)] if gif else [])
    notes = [] if gif else ["GIF skipped: pillow is not installed"]
    return {"name": NAME, "claims": claims, "numbers": {"frequency_stokes": fS,
                                                         "frequency_morrison": fM, "numerics": num},
            "outputs": outputs, "notes": notes, "runtime_s": time.perf_counter() - t_all}
