"""Study 2, the critical load F_cr against the slack L_ee/L (paper Fig. 2), Stokes and Morrison.

The physics, scalings and numerics are in the study module, `rodstab/studies/boundary.py`.

Run time (2 cores): quick ~3 min, full ~25 min.

Usage: ``python studies/boundary.py [--quick] [--out DIR]`` (the same as
``rodstab reproduce --only boundary``, without results.md).
"""
from rodstab.studies.common import script_main

if __name__ == "__main__":
    script_main("boundary")
