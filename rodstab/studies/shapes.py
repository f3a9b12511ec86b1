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
from .common import Claim, RunCache, beating_runs, where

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


def compute(quick: bool, workers: int = 2, cache: RunCache | None = None) -> dict:
    """The beating runs at 15 N/m for both drags and each slack (no files)."""
    t_all = time.perf_counter()
    num = numerics(quick)
    slacks = (0.9, 0.7) if quick else (0.95, 0.9, 0.8, 0.7)
    cases = [(e, 15.0, d, num["nodes"], num["dt"], num["t_end"]) for d in ("stokes", "morrison")
             for e in slacks]
    runs = beating_runs(cases, workers, cache)
    return {"numerics": num, "slacks": slacks, "runs": runs,
            "frequency_stokes": {r.end_to_end: r.frequency_hz for r in where(runs, drag="stokes")},
            "frequency_morrison": {r.end_to_end: r.frequency_hz
                                   for r in where(runs, drag="morrison")},
            "runtime_s": time.perf_counter() - t_all}


def claims(r: dict) -> list[dict]:
    """The beats of the two drags differ when their frequencies differ by more than 5 %."""
    fS, fM, slacks = r["frequency_stokes"], r["frequency_morrison"], r["slacks"]
    differ = all(fS[e] and fM[e] and abs(fS[e] / fM[e] - 1) > 0.05 for e in slacks)
    return [Claim("Beating configurations differ significantly between Stokes and Morrison",
                  "Fig. 3 (qualitative)",
                  "; ".join(f"{e}: S {fS[e] or 0:.3f} Hz, M {fM[e] or 0:.3f} Hz" for e in slacks),
                  "-", "confirmed" if differ else "refuted",
                  "frequencies at |F| = 15 N/m differ by more than 5 % at every slack").as_dict()]


def write(r: dict, out: Path) -> list[str]:
    rows = [(b.end_to_end, b.drag, b.frequency_hz, b.steady_from, b.amplitude, b.runtime_s,
             b.newton_mean, b.failure or "") for b in r["runs"]]
    return [str(write_csv(out / "shapes.csv", ["L_ee_over_L", "drag", "frequency_hz",
                                               "steady_from_s", "midspan_amplitude_m",
                                               "runtime_s", "newton_mean", "failure"], rows))]


def plot(r: dict, out: Path) -> list[str]:
    """Ten shapes over one beat per run, and a GIF of the 0.9 Stokes beat."""
    from ..plots.studies import animate_beat, plot_shapes
    panels, gif = [], None
    for b in r["runs"]:
        ten, dense = one_period(b)
        if ten is None:
            continue
        panels.append({"end_to_end": b.end_to_end, "drag": b.drag, "shapes": ten,
                       "frequency_hz": b.frequency_hz})
        if where([b], end_to_end=0.9, drag="stokes"):
            gif = animate_beat(dense, out / "beat_0.9_stokes.gif",
                               f"one beat, L_ee/L = 0.9, Stokes, {b.frequency_hz:.3f} Hz")
    return [str(plot_shapes(panels, out / "shapes.png"))] + ([str(gif)] if gif else [])


def run(quick: bool, out: Path, workers: int = 2, cache: RunCache | None = None) -> dict:
    t_all = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    r = compute(quick, workers, cache)
    figures = plot(r, out)
    notes = [] if any(f.endswith(".gif") for f in figures) else \
        ["GIF skipped: pillow is not installed"]
    return {"name": NAME, "claims": claims(r),
            "numbers": {"frequency_stokes": r["frequency_stokes"],
                        "frequency_morrison": r["frequency_morrison"],
                        "numerics": r["numerics"]},
            "outputs": write(r, out) + figures, "notes": notes,
            "runtime_s": time.perf_counter() - t_all}
