"""Study 1, Beck's column (paper, section "Benchmark").

Physics: a cantilever under a compressive tangential tip force P, no drag. The straight state
loses stability by flutter (two bending frequencies merge) at P_cr = 20.0510 EI/L^2 (mpmath:
`rodstab.reference.beck_critical_load`); the paper prints 20.51 as the classical value and its
own ramped-load simulation 20.10.  Scalings: P in EI/L^2, time in T = sqrt(m L^4/EI) = 5.32 s for
the Table 1 rod.

Three estimates, each with its error against the exact value and its run time:

* spectral: `rodstab.stability.critical_load` (Chebyshev, N and N + 16);
* time domain, fixed loads: `rodstab.onset.find_onset` (growth rates by the matrix pencil,
  sigma^2 = a (P - P_cr) above onset, bisection) on two grids and their Richardson extrapolation
  (the box scheme is second order in h), rho_inf = 1 (no numerical damping, so the neutral
  modes below onset stay neutral);
* time domain, the paper's protocol: one slowly ramped tip load; the local growth rate of the
  envelope is fitted in sliding windows (matrix pencil) and sigma^2 against P(t) is extrapolated
  to zero over the part of the ramp just above onset.

Run time (2 cores): quick ~25 s, full ~1 min.

Usage: ``python studies/beck.py [--quick] [--out DIR]`` (the same as
``rodstab reproduce --only beck``, without results.md).
"""
import argparse
import json
import os
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from rodstab.studies import beck  # noqa: E402

if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true")
    p.add_argument("--out", default="studies_out/beck")
    a = p.parse_args()
    r = beck.run(a.quick, Path(a.out))
    print(json.dumps({"claims": r["claims"], "outputs": r["outputs"],
                      "runtime_s": r["runtime_s"]}, indent=1, default=str))
