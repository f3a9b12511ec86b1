"""Stiff and extreme cases: where the numerics hold and where they stop.

The physics, scalings and numerics are in the study module, `rodstab/studies/extreme.py`.

Run time (2 cores): quick ~1-2 min, full ~4 min.

Usage: ``python studies/extreme.py [--quick] [--out DIR]`` (the same as
``rodstab reproduce --only extreme``, without results.md).
"""
from rodstab.studies.common import script_main

if __name__ == "__main__":
    script_main("extreme")
