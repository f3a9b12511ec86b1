"""Study 1, Beck's column (paper, section "Benchmark").

The physics, scalings and numerics are in the study module, `rodstab/studies/beck.py`.

Run time (2 cores): quick ~25 s, full ~1 min.

Usage: ``python studies/beck.py [--quick] [--out DIR]`` (the same as
``rodstab reproduce --only beck``, without results.md).
"""
from rodstab.studies.common import script_main

if __name__ == "__main__":
    script_main("beck")
