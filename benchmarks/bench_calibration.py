"""Calibration of rodstab's error estimates: each default answer, its estimate, its actual error.

Every case of `rodstab.calibration.cases` runs the way a user runs it (no numerics given, or
the stated grid) and is compared with an independent reference (mpmath, a closed form, the other
solver, a refined run).  Prints the table, the fraction of cases whose estimate bounds the
error and the worst ratio (error / estimate); ``--out`` writes ``calibration.csv`` and
``calibration.png`` (error against estimate, the diagonal and 3x lines).

    python benchmarks/bench_calibration.py [--full] [--out DIR]

Run time: about 1 minute (quick set), 2 minutes (``--full``), one thread.
"""
from __future__ import annotations

import argparse
import csv
import os
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from rodstab.calibration import as_dicts, calibrate, summary  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--full", action="store_true", help="every case, not only the quick set")
    ap.add_argument("--out", help="folder for calibration.csv and calibration.png")
    args = ap.parse_args()
    rows = calibrate(quick=not args.full)
    print(f"{'command':9} {'case':52} {'value':>16} {'error':>9} {'estimate':>9} {'ratio':>8} "
          f"{'time':>7}")
    for r in rows:
        print(f"{r.command:9} {r.name:52} {r.value:16.10g} {r.error:9.2e} {r.estimate:9.2e} "
              f"{r.ratio:8.2g} {r.runtime_s:6.1f}s")
    s = summary(rows)
    print(f"{s['cases']} cases: estimate bounds the error in {100 * s['bounded_fraction']:.0f} %, "
          f"worst error / estimate {s['worst_ratio']:.2g} (honest: {s['honest']})")
    if args.out:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        with open(out / "calibration.csv", "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(as_dicts(rows)[0]))
            w.writeheader()
            w.writerows(as_dicts(rows))
        from rodstab.plots.studies import plot_calibration
        print(plot_calibration(rows, out / "calibration.png"))


if __name__ == "__main__":
    main()
