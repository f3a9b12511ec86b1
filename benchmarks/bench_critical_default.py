"""Run time of `rodstab critical` as a user gets it: both families, no numerics given.

The paper's rod (Table 1, Stokes), clamped-clamped, at L_ee/L = 0.5 and 0.7 (the out-of-plane
drift first) and 0.9 (the in-plane fold first), through `critical_load_3d` with the resolution
chosen to its default rtol (1e-8).  Each case is timed ``--repeat`` times and the median is
printed, with the value and its error estimate, so that two versions of rodstab run one after
the other on the same machine can be compared (old and new in one session: run this script
from each checkout in turn).

    python benchmarks/bench_critical_default.py [--repeat K] [--slacks 0.5,0.7,0.9]

Times: wall clock (time.perf_counter) and process CPU (time.process_time), one BLAS thread.
"""
from __future__ import annotations

import argparse
import os
import statistics
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from rodstab.stability.outofplane import critical_load_3d  # noqa: E402
from rodstab.studies.common import paper_scene  # noqa: E402


def one(e: float):
    t0, c0 = time.perf_counter(), time.process_time()
    cp = critical_load_3d(paper_scene(e, 0.0), "follower_density")
    return cp, time.perf_counter() - t0, time.process_time() - c0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--slacks", default="0.5,0.7,0.9")
    a = ap.parse_args()
    print(f"{'L_ee/L':>7} {'family':>13} {'kind':>6} {'F (N/m)':>16} {'estimate':>9} "
          f"{'wall s':>7} {'cpu s':>7}")
    for e in (float(x) for x in a.slacks.split(",")):
        runs = [one(e) for _ in range(a.repeat)]
        cp = runs[-1][0]
        wall = statistics.median(r[1] for r in runs)
        cpu = statistics.median(r[2] for r in runs)
        print(f"{e:7.2f} {cp.family:>13} {cp.kind:>6} {cp.value:16.10f} "
              f"{cp.error_estimate:9.1e} {wall:7.2f} {cpu:7.2f}", flush=True)


if __name__ == "__main__":
    main()
