"""Accuracy against run time of `critical_load_3d` (both families) over the Chebyshev degree N.

The paper's rod (Table 1, Stokes), clamped-clamped, at L_ee/L = 0.5 (out-of-plane drift first),
0.7 (drift first, 0.27 N/m below the fold) and 0.9 (in-plane fold first).  For each N the first
loss is located at N itself (``N_refine = N``), so the time is that of one search; the error is
against the same search at N = 72.  The load sweep uses max_step = 2 (dimensionless F L^3/EI),
as the regimes3d study does; the default 8 finds the same points (the search tests the last
stretch below a fold by arclength continuation).

    python benchmarks/bench_outofplane.py [--quick]

Times: wall clock (time.perf_counter) and process CPU (time.process_time), one BLAS thread.
Run time: ``--quick`` (0.5 and 0.9, N = 32, 40) about 3 min wall, most of it the two N = 72
references; the full script 4.4 min.  Measured (full; error against N = 72, wall s):
0.5 drift 7.1991354583: N = 40 9.0e-8 (10 s), N = 56 1.8e-11 (20 s); 0.7 drift 11.8153612840:
N = 40 1.4e-8 (11 s), N = 56 4.8e-12 (28 s); 0.9 fold 11.1832530490: N = 32 2.5e-9 (5 s),
N = 40 7.8e-11 (10 s), N = 56 3.7e-13 (26 s).  N <= 32 finds no trusted out-of-plane
eigenvalue at 0.5 and 0.7 and says so (raise numerics.chebyshev_points).
"""
from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from rodstab.stability.outofplane import critical_load_3d  # noqa: E402
from rodstab.studies.common import paper_scene  # noqa: E402

REFERENCE_N = 72


def one(e: float, N: int):
    t0, c0 = time.perf_counter(), time.process_time()
    cp = critical_load_3d(paper_scene(e, 0.0), N=N, N_refine=N, max_step=2.0)
    return cp, time.perf_counter() - t0, time.process_time() - c0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    a = ap.parse_args()
    slacks = (0.5, 0.9) if a.quick else (0.5, 0.7, 0.9)
    degrees = (32, 40) if a.quick else (24, 32, 40, 56)
    print(f"{'L_ee/L':>7} {'N':>3} {'family':>13} {'kind':>6} {'F (N/m)':>16} "
          f"{'|F - F_ref|':>11} {'wall s':>7} {'cpu s':>7}")
    for e in slacks:
        ref, tw, tc = one(e, REFERENCE_N)
        print(f"{e:7.2f} {REFERENCE_N:3d} {ref.family:>13} {ref.kind:>6} {ref.value:16.10f} "
              f"{'(ref)':>11} {tw:7.2f} {tc:7.2f}", flush=True)
        for N in degrees:
            try:
                cp, tw, tc = one(e, N)
            except Exception as exc:  # a failed search at low N is a result too
                print(f"{e:7.2f} {N:3d} failed: {exc}")
                continue
            same = cp.family == ref.family and cp.kind == ref.kind
            err = abs(cp.value - ref.value)
            print(f"{e:7.2f} {N:3d} {cp.family:>13} {cp.kind:>6} {cp.value:16.10f} "
                  f"{err:11.2e} {tw:7.2f} {tc:7.2f}{'' if same else '  (other family/kind)'}",
                  flush=True)


if __name__ == "__main__":
    main()
