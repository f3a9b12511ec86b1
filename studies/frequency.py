"""Study 5, beating frequency against the load (paper Fig. 5a, b).

The physics, scalings and numerics are in the study module, `rodstab/studies/frequency.py`.

Run time (2 cores): quick ~2 min, full ~15 min.

Usage: ``python studies/frequency.py [--quick] [--out DIR]`` (the same as
``rodstab reproduce --only frequency``, without results.md).
"""
from rodstab.studies.common import script_main

if __name__ == "__main__":
    script_main("frequency")
