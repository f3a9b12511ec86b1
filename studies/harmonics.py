"""Study 4, harmonics of the beating (paper Fig. 4): FFT of the mid-span shear force.

Physics: at |F| = 15 N/m and L_ee/L = 0.7 and 0.9, with Stokes and Morrison drag, the spectrum of
the in-plane shear force f1(L/2, t) over the steady part of the run (Hann window).  The paper's
claim: higher harmonics are damped more by Morrison drag.  Measured here by the ratio of the
largest harmonic peak above the fundamental (k f0, k = 2..6, +-0.3 f0) to the fundamental's,
and by the fraction of the signal's power outside +-0.3 f0 of the fundamental.  Runs shared with
the shapes study (same numerics).

Run time (2 cores): quick ~10 s (shares the shapes runs), full ~1 min.

Usage: ``python studies/harmonics.py [--quick] [--out DIR]`` (the same as
``rodstab reproduce --only harmonics``, without results.md).
"""
import argparse
import json
import os
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from rodstab.studies import harmonics  # noqa: E402

if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true")
    p.add_argument("--out", default="studies_out/harmonics")
    a = p.parse_args()
    r = harmonics.run(a.quick, Path(a.out))
    print(json.dumps({"claims": r["claims"], "outputs": r["outputs"],
                      "runtime_s": r["runtime_s"]}, indent=1, default=str))
