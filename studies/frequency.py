"""Study 5, beating frequency against the load (paper Fig. 5a, b).

Physics: the Table 1 rod at several slacks, both drags, loads from just past F_cr to ~3.5 F_cr,
each run started from the unloaded pre-stressed state with the load applied at t = 0.  Steady
state only: the run is split into 8 s windows, and it is steady from the first window from which
every window's dominant frequency is within 1 % and its RMS within 3 % of the last window's
(`rodstab.studies.common.steady_window`); a run whose last two windows disagree is discarded
(listed as "not steady").  Morrison: log-log fit f ~ F^alpha over F >= 2 F_cr, the standard
error of alpha from the regression residuals.  Stokes: the "second critical limit" is the
largest jump of f between neighbouring loads; which mode takes over is read from the number of
nodes (interior minima of the RMS transverse excursion along s) before and after it.

Run time (2 cores): quick ~2 min, full ~15 min.

Usage: ``python studies/frequency.py [--quick] [--out DIR]`` (the same as
``rodstab reproduce --only frequency``, without results.md).
"""
import argparse
import json
import os
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from rodstab.studies import frequency  # noqa: E402

if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true")
    p.add_argument("--out", default="studies_out/frequency")
    a = p.parse_args()
    r = frequency.run(a.quick, Path(a.out))
    print(json.dumps({"claims": r["claims"], "outputs": r["outputs"],
                      "runtime_s": r["runtime_s"]}, indent=1, default=str))
