"""Study 3, beating shapes (paper Fig. 3): ten configurations over one period at |F| = 15 N/m.

The physics, scalings and numerics are in the study module, `rodstab/studies/shapes.py`.

Run time (2 cores): quick ~30 s, full ~2 min.

Usage: ``python studies/shapes.py [--quick] [--out DIR]`` (the same as
``rodstab reproduce --only shapes``, without results.md).
"""
from rodstab.studies.common import script_main

if __name__ == "__main__":
    script_main("shapes")
