"""Run time of `rodstab static` as a user gets it: no numerics given, default rtol (1e-6).

The paper's rod (Table 1, Stokes, unloaded), clamped-clamped, at L_ee/L = 0.5, 0.8 (planar
rest states: the Chebyshev statics plus the check of the planar state's stability out of its
plane) and 0.35 (below the load-free out-of-plane limit: the 3D rest state), and the rod
twisted half a turn at 0.9.  Each case is timed ``--repeat`` times and the median printed with
the compression and its error estimate, so that two versions of rodstab run one after the other
on the same machine can be compared.

    python benchmarks/bench_static_default.py [--repeat K]

Times: wall clock (time.perf_counter), one BLAS thread.
"""
from __future__ import annotations

import argparse
import os
import statistics
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from rodstab.accuracy import rest_state  # noqa: E402
from rodstab.studies.common import paper_scene  # noqa: E402

CASES = {"0.5": {"prestress.end_to_end": 0.5}, "0.8": {"prestress.end_to_end": 0.8},
         "0.35 (3D)": {"prestress.end_to_end": 0.35},
         "0.9, half a turn": {"prestress.end_to_end": 0.9, "prestress.twist": 0.5}}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    a = ap.parse_args()
    print(f"{'case':>18} {'method':>9} {'compression (N)':>18} {'estimate':>9} {'median s':>9}")
    for name, values in CASES.items():
        scene = paper_scene(0.5, 0.0).with_values(**values)
        times = []
        for _ in range(a.repeat):
            t0 = time.perf_counter()
            r = rest_state(scene)
            times.append(time.perf_counter() - t0)
        print(f"{name:>18} {r.method:>9} {r.compression:18.10f} {r.error_estimate:9.1e} "
              f"{statistics.median(times):9.3f}")


if __name__ == "__main__":
    main()
