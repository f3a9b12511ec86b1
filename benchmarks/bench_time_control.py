"""Work-precision of fixed and controlled time steps (`simulate(..., time_rtol=...)`).

Two problems, each run here with both kinds of step:

- ``swing``: the unit cantilever released in its first mode with a tip swing of 0.6 L (17 nodes,
  2 s, rho_inf = 0.5); error of the tip position at t = 2 s against fixed steps of 1/1600 and
  1/3200 s with one Richardson step.
- ``beating`` (``--beating``): the shipped ``prestressed_stokes`` scene (the paper's rod at
  L_ee/L = 0.9, 15 N/m, Stokes drag), 128 nodes, 40 s; error of the frequency against the
  converged cycle, 1.3707 Hz (the periodic orbit at up to 384 nodes, docs/orbits.md).

Usage: ``python benchmarks/bench_time_control.py [--beating]``.  Wall times by
time.perf_counter, one BLAS thread.
"""
import argparse
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import numpy as np  # noqa: E402

from conftest import cantilever_mode, unit_rod, velocity_start  # noqa: E402
from rodstab.analysis import summary  # noqa: E402
from rodstab.scene import load_scene, resolve_scene  # noqa: E402
from rodstab.sim import RecordSpec, simulate  # noqa: E402

BETA1 = 1.8751040687119611
CONVERGED_BEAT_HZ = 1.3707


def _timed(scene, **kw):
    t = time.perf_counter()
    tr = simulate(scene, **kw)
    return tr, time.perf_counter() - t


def swing_rows():
    scene = unit_rod(ends={"left": "clamped", "right": "free"},
                     numerics={"newton_tol": 1e-12})
    y0 = velocity_start(cantilever_mode(BETA1, np.linspace(0, 1, 17))[1])
    opts = dict(initial=y0, nodes=17, t_end=2.0, record=RecordSpec(positions_at=(1.0,)))
    tip = {}
    for dt in (1 / 1600, 1 / 3200):
        tip[dt] = _timed(scene, dt=dt, **opts)[0].records["positions"][-1, 0]
    ref = tip[1 / 3200] + (tip[1 / 3200] - tip[1 / 1600]) / 3
    rows = []
    for dt in (1 / 50, 1 / 100, 1 / 200, 1 / 400):
        tr, wall = _timed(scene, dt=dt, **opts)
        rows.append(("fixed", f"dt 1/{round(1 / dt)}", tr.stats["steps"],
                     np.linalg.norm(tr.records["positions"][-1, 0] - ref), wall))
    for rtol in (1e-2, 1e-3, 1e-4, 1e-5):
        tr, wall = _timed(scene, dt=0.1, time_rtol=rtol, **opts)
        rows.append(("controlled", f"rtol {rtol:g}", tr.stats["steps"],
                     np.linalg.norm(tr.records["positions"][-1, 0] - ref), wall))
    return rows


def beating_rows():
    scene = load_scene(resolve_scene("prestressed_stokes"))
    opts = dict(nodes=128, t_end=40.0, record=RecordSpec(shear_midspan=True))
    rows = []
    for kw, label in ((dict(dt=0.005), "dt 0.005"), (dict(dt=0.0025), "dt 0.0025"),
                      (dict(dt=0.02, time_rtol=1e-3), "rtol 1e-3"),
                      (dict(dt=0.02, time_rtol=3e-4), "rtol 3e-4")):
        tr, wall = _timed(scene, **kw, **opts)
        f = summary(tr)["frequency_hz"]
        rows.append(("controlled" if "time_rtol" in kw else "fixed", label, tr.stats["steps"],
                     abs(f - CONVERGED_BEAT_HZ), wall))
        print(f"  ({label}: {f:.6f} Hz)", flush=True)
    return rows


def show(title, rows, unit):
    print(title)
    print(f"{'steps':>10} {'setting':>12} {'accepted':>9} {'error (' + unit + ')':>12} "
          f"{'wall (s)':>9}")
    for kind, setting, steps, err, wall in rows:
        print(f"{kind:>10} {setting:>12} {steps:>9d} {err:>12.2e} {wall:>9.2f}")


if __name__ == "__main__":
    p = argparse.ArgumentParser()
    p.add_argument("--beating", action="store_true", help="also the shipped beating scene "
                                                          "(about 3 minutes)")
    a = p.parse_args()
    show("large swing of a cantilever, 17 nodes, 2 s: tip position at t = 2 s", swing_rows(), "m")
    if a.beating:
        show("prestressed_stokes, 128 nodes, 40 s: frequency", beating_rows(), "Hz")
