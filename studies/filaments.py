"""Study 6, fixed-free and pinned-free filaments (the paper's discussion, after its ref. on
active filaments): a cantilever under a uniform compressive follower load.

Physics and scalings: beta = F L^3/EI.  Overdamped (no inertia, Stokes drag zeta on the normal
velocity): time in zeta L^4/EI; the straight state loses stability by a Hopf bifurcation at
beta_cr = 76.10 (mpmath, `rodstab.reference.overdamped_follower_filament`; the paper quotes 75.5
from the literature), and far above it the frequency is quoted to grow as |F|^(4/3).  Here a unit
rod (L = EI = 1, zeta = 1) is used.  Inertial: the Table 1 rod clamped-free with Stokes drag
(scene ``cantilever_follower``), Hopf onset from both solvers.  Pinned-free (scene
``pinned_free``): past onset the rod does not beat but rotates steadily about the pin; the mean
rotation rate of the chord (pin to free end) and its steadiness are measured.

Run time (2 cores): quick ~1 min, full ~4 min.

Usage: ``python studies/filaments.py [--quick] [--out DIR]`` (the same as
``rodstab reproduce --only filaments``, without results.md).
"""
import argparse
import json
import os
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from rodstab.studies import filaments  # noqa: E402

if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true")
    p.add_argument("--out", default="studies_out/filaments")
    a = p.parse_args()
    r = filaments.run(a.quick, Path(a.out))
    print(json.dumps({"claims": r["claims"], "outputs": r["outputs"],
                      "runtime_s": r["runtime_s"]}, indent=1, default=str))
