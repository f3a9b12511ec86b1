"""Study 3, beating shapes (paper Fig. 3): ten configurations over one period at |F| = 15 N/m.

Physics: the Table 1 rod clamped-clamped at several slacks (L - L_ee)/L, started as the paper does
from the unloaded pre-stressed state with the load applied at t = 0; past the fold the rod beats.
Stokes drag on top, Morrison below.  The period is that of the mid-span shear force over the
steady part of the run (criterion in `rodstab.studies.common.steady_window`), and the ten shapes
are picked at equal fractions of the last full period.  An animation (GIF, pillow) of one beat is
written for L_ee/L = 0.9 with Stokes drag.  Run time: quick (32 nodes, 40 s) ~1 min, full
(64 nodes, 60 s) ~2 min on 2 cores.

Run time (2 cores): quick ~30 s, full ~2 min.

Usage: ``python studies/shapes.py [--quick] [--out DIR]`` (the same as
``rodstab reproduce --only shapes``, without results.md).
"""
import argparse
import json
import os
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from rodstab.studies import shapes  # noqa: E402

if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true")
    p.add_argument("--out", default="studies_out/shapes")
    a = p.parse_args()
    r = shapes.run(a.quick, Path(a.out))
    print(json.dumps({"claims": r["claims"], "outputs": r["outputs"],
                      "runtime_s": r["runtime_s"]}, indent=1, default=str))
