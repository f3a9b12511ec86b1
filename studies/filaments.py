"""Study 6, fixed-free and pinned-free filaments (the paper's discussion, after its ref. on

The physics, scalings and numerics are in the study module, `rodstab/studies/filaments.py`.

Run time (2 cores): quick ~1 min, full ~4 min.

Usage: ``python studies/filaments.py [--quick] [--out DIR]`` (the same as
``rodstab reproduce --only filaments``, without results.md).
"""
from rodstab.studies.common import script_main

if __name__ == "__main__":
    script_main("filaments")
