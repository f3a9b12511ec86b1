"""Stiff and extreme cases: where the numerics hold and where they stop.

Each case is one short run of the paper's rod (Stokes, |F| = 15 N/m, L_ee/L = 0.9 unless the case
changes it) and reports whether Newton converged, the error of the beating frequency against a
refined run (dt/4) where one applies, Newton iterations per step and the cost.  Cases:
rho_inf = 0, 0.5, 1; dt up to a fifth of the beating period; slenderness L/d up to 1e4 (d
shrunk with E, density and beta = F L^3/EI fixed); L_ee/L down to 0.3, with the self-contact
distance (closest approach of centreline points more than 2 d apart along s) checked against
the diameter at every recorded shape: a run stops with a clear message at contact, since the
model has no contact forces; F up to ten times F_cr; no drag at all.  A failure is a message in
the table and a limit in the README.

Run time (2 cores): quick ~1-2 min, full ~4 min.

Usage: ``python studies/extreme.py [--quick] [--out DIR]`` (the same as
``rodstab reproduce --only extreme``, without results.md).
"""
import argparse
import json
import os
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from rodstab.studies import extreme  # noqa: E402

if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true")
    p.add_argument("--out", default="studies_out/extreme")
    a = p.parse_args()
    r = extreme.run(a.quick, Path(a.out))
    print(json.dumps({"claims": r["claims"], "outputs": r["outputs"],
                      "runtime_s": r["runtime_s"]}, indent=1, default=str))
