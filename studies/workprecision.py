"""Error against run time: what each solver's resolution buys.

* Spectral N: the fold F_cr at L_ee/L = 0.9 (`critical_load`) for N = 16..48 against N = 64.
* Simulator grid: the end of the simulator's own static branch (the fold its time runs see; the
  onset detector agrees with it to its bracket) for 16..128 nodes against the Chebyshev value.
* Simulator grid and time step: the beating frequency at |F| = 15 N/m, L_ee/L = 0.9, Stokes,
  against the finest run (nodes 64 and dt = 0.0025 for the grid sweep at dt 0.0025 ... the
  reference is the finest of each sweep).

Run time (2 cores): quick ~1 min, full ~6 min.

Usage: ``python studies/workprecision.py [--quick] [--out DIR]`` (the same as
``rodstab reproduce --only workprecision``, without results.md).
"""
import argparse
import json
import os
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from rodstab.studies import workprecision  # noqa: E402

if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true")
    p.add_argument("--out", default="studies_out/workprecision")
    a = p.parse_args()
    r = workprecision.run(a.quick, Path(a.out))
    print(json.dumps({"claims": r["claims"], "outputs": r["outputs"],
                      "runtime_s": r["runtime_s"]}, indent=1, default=str))
