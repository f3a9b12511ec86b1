"""Error against run time: what each solver's resolution buys.

The physics, scalings and numerics are in the study module, `rodstab/studies/workprecision.py`.

Run time (2 cores): quick ~1.5 min, full ~8 min (with the calibration of the error estimates).

Usage: ``python studies/workprecision.py [--quick] [--out DIR]`` (the same as
``rodstab reproduce --only workprecision``, without results.md).
"""
from rodstab.studies.common import script_main

if __name__ == "__main__":
    script_main("workprecision")
