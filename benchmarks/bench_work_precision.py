"""Work-precision of both solvers: error against run time over the simulator's grid and time
step and over the spectral N (`rodstab.studies.workprecision`), printed as a table.

Usage: ``python benchmarks/bench_work_precision.py [--quick] [--out DIR]``.
"""
import argparse
import os
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from rodstab.studies import workprecision  # noqa: E402

if __name__ == "__main__":
    p = argparse.ArgumentParser()
    p.add_argument("--quick", action="store_true")
    p.add_argument("--out", default="bench_out")
    a = p.parse_args()
    r = workprecision.run(a.quick, Path(a.out))
    print(f"{'quantity':>18} {'knob':>16} {'setting':>8} {'value':>12} {'rel. error':>11} {'time (s)':>9}")
    for row in r["numbers"]["rows"]:
        err = f"{row['error']:.2e}" if row["error"] is not None else "-"
        val = f"{row['value']:.6g}" if row["value"] is not None else "-"
        print(f"{row['quantity']:>18} {row['knob']:>16} {row['setting']:>8g} {val:>12} {err:>11} "
              f"{row['runtime_s']:>9.2f}")
    print(f"total {r['runtime_s']:.1f} s")
