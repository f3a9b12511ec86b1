"""Beating frequency of the paper's rod against the grid and the time step, and run time.

The Table 1 rod, clamped-clamped at L_ee/L = 0.9, 15 N/m follower density, Stokes drag, from
its unloaded pre-stressed state with the load applied at t = 0 (the paper's protocol).  The
frequency is the fundamental of the shape cycle (`rodstab.studies.common.beat_modes`) over the
second half of each run.  Then the cycle reached on 96 nodes at dt = 0.01 s is carried over
(its final state as the initial state) to dt = 0.005 and 0.0025 s: whether the slow beating
branch born at the fold survives finer steps.

    python benchmarks/bench_beating_convergence.py [--quick]

Measured (one BLAS thread, 2 cores, other jobs running), wall s in brackets:
cold starts at dt = 0.005 s, 90 s: 96 nodes 1.3731 Hz (30), 128 nodes 1.3716 (46 for 120 s),
256 nodes 1.3728 (65); 64 nodes 1.0981 (34 for 120 s), 32 nodes 1.141.  128 nodes, 60 s:
dt 0.01 1.3688 (12 for 40 s), 0.0025 1.3705 (40).  Carried over on 96 nodes: dt 0.01 (cold)
1.0936, then dt 0.005 1.0887 (the slow branch persists), then dt 0.0025 1.3705 in 60 s (it does
not; --quick, 40 s: 1.1850, still leaving it).
"""
from __future__ import annotations

import argparse
import os
from types import SimpleNamespace

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from rodstab.sim import RecordSpec, simulate  # noqa: E402
from rodstab.studies.common import beat_modes, paper_scene  # noqa: E402


def beat(nodes: int, dt: float, t_end: float, initial=None):
    """(fundamental in Hz over the second half, final state, wall s) of one run."""
    sc = paper_scene(0.9, 15.0, "stokes")
    spec = RecordSpec(every=max(1, int(round(0.01 / dt))), closure=False, shear_midspan=False,
                      positions_at=tuple(np.linspace(0.0, sc.rod.length, 33)))
    tr = simulate(sc, t_end=t_end, dt=dt, nodes=nodes, record=spec, initial=initial)
    h = tr.t.size // 2
    bm = beat_modes(SimpleNamespace(t=tr.t[h:], x=tr.records["positions"][h:], steady_from=None))
    return bm["frequency_hz"], tr.state, tr.runtime_s


if __name__ == "__main__":
    p = argparse.ArgumentParser()
    p.add_argument("--quick", action="store_true", help="fewer grids, 40 s runs")
    a = p.parse_args()
    t_end = 40.0 if a.quick else 90.0
    grids = (32, 128) if a.quick else (16, 32, 64, 96, 128, 256)
    print(f"{'nodes':>6} {'dt (s)':>8} {'start':>12} {'f (Hz)':>9} {'wall s':>7}")
    for n in grids:
        f, _, rt = beat(n, 0.005, t_end)
        print(f"{n:>6} {0.005:>8g} {'cold':>12} {f:>9.4f} {rt:>7.1f}")
    for dt in ((0.01,) if a.quick else (0.01, 0.0025)):
        f, _, rt = beat(128, dt, t_end)
        print(f"{128:>6} {dt:>8g} {'cold':>12} {f:>9.4f} {rt:>7.1f}")
    f, state, rt = beat(96, 0.01, t_end)
    print(f"{96:>6} {0.01:>8g} {'cold':>12} {f:>9.4f} {rt:>7.1f}")
    for dt in (0.005, 0.0025):
        f, state, rt = beat(96, dt, t_end, initial=state)
        print(f"{96:>6} {dt:>8g} {'carried':>12} {f:>9.4f} {rt:>7.1f}")
