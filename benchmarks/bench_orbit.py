"""The beating cycle of the shipped scene as a periodic orbit: frequency against resolution, and
the cost of the pieces.

Prints, for the paper's rod at L_ee/L = 0.9, 15 N/m, Stokes drag:

* the orbit's frequency and amplitude at (nodes, dt) = (96, 0.00667), (128, 0.005),
  (171, 0.00375), (256, 0.0025), (384, 0.00167) and the two single refinements (128, 0.0025),
  (256, 0.005), each started from the 128-node orbit, with its wall time, and the Richardson
  limit of the two finest;
* the wall time of one nonlinear period and of one tangent product at 128 nodes.

    python benchmarks/bench_orbit.py

Run time: about 2 minutes, one thread.
"""
from __future__ import annotations

import os
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from rodstab.orbit import PeriodMap, periodic_orbit  # noqa: E402
from rodstab.scene import load_scene  # noqa: E402

LEVELS = [(96, 0.02 / 3), (128, 0.005), (171, 0.00375), (256, 0.0025), (384, 0.005 / 3),
          (128, 0.0025), (256, 0.005)]


def main() -> None:
    scene = load_scene("rodstab/scenes/prestressed_stokes.toml")
    t0 = time.perf_counter()
    start = periodic_orbit(scene, nodes=128, dt=0.005, check=False, families=())
    print(f"settling run and first orbit: {time.perf_counter() - t0:.1f} s")
    pmap = PeriodMap(scene, start.fine.nodes, start.fine.steps)
    guess = (pmap, start.fine.shooting.state, start.period)
    print(f"{'nodes':>6} {'dt (s)':>9} {'steps':>6} {'frequency (Hz)':>15} {'amplitude (m)':>14} "
          f"{'time (s)':>9}")
    freqs = {}
    for n, dt in LEVELS:
        t = time.perf_counter()
        o = periodic_orbit(scene, nodes=n, dt=dt, check=False, families=(), guess=guess)
        freqs[(n, dt)] = o.frequency_hz
        print(f"{n:6d} {dt:9.5f} {o.fine.steps:6d} {o.frequency_hz:15.7f} {o.amplitude:14.6f} "
              f"{time.perf_counter() - t:9.1f}")
    f1, f2 = freqs[LEVELS[3]], freqs[LEVELS[4]]
    print(f"Richardson limit of 256 and 384 nodes: {f2 + (f2 - f1) / 1.25:.6f} Hz")
    x, T = start.fine.shooting.state, start.period
    t = time.perf_counter()
    pmap.advance(x, T, linearise=True)
    period_s = time.perf_counter() - t
    v = np.random.default_rng(0).standard_normal(x.size)
    t = time.perf_counter()
    for _ in range(10):
        pmap.tangent(v)
    print(f"128 nodes, {pmap.steps} steps: one linearised period {period_s:.2f} s, one tangent "
          f"product {(time.perf_counter() - t) / 10 * 1e3:.1f} ms")


if __name__ == "__main__":
    main()
