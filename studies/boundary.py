"""Study 2, the critical load F_cr against the slack L_ee/L (paper Fig. 2), Stokes and Morrison.

Physics: the Table 1 rod, clamped at both ends and pre-buckled to L_ee < L, under a uniform
compressive follower load F (N/m).  The spectral module finds that the buckled equilibrium's
first loss of stability is a fold of the static branch (a real eigenvalue through zero), so F_cr
does not depend on the drag law at all (drag vanishes at rest); past it the rod jumps into
large-amplitude beating.  Scalings: F in N/m (EI/L^3 = 0.0571 N/m for this rod).

Curves: `rodstab.stability.stability_boundary` (Chebyshev).  Points: `rodstab.onset.find_onset`
(time runs only) on two grids and their Richardson extrapolation (the box scheme is second order;
the single-grid error of the fold is 1.6 % at 32 nodes, 0.4 % at 64, 0.1 % at 128), with the
bracket of the finer grid.  Hysteresis: from a beating state the load is lowered in steps of
3 % of the onset and the beating is seen to persist below the fold (bistable window).

Run time (2 cores): quick ~3 min, full ~25 min.

Usage: ``python studies/boundary.py [--quick] [--out DIR]`` (the same as
``rodstab reproduce --only boundary``, without results.md).
"""
import argparse
import json
import os
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from rodstab.studies import boundary  # noqa: E402

if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true")
    p.add_argument("--out", default="studies_out/boundary")
    a = p.parse_args()
    r = boundary.run(a.quick, Path(a.out))
    print(json.dumps({"claims": r["claims"], "outputs": r["outputs"],
                      "runtime_s": r["runtime_s"]}, indent=1, default=str))
