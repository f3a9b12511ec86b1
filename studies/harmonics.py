"""Study 4, harmonics of the beating (paper Fig. 4): FFT of the mid-span shear force.

The physics, scalings and numerics are in the study module, `rodstab/studies/harmonics.py`.

Run time (2 cores): quick ~10 s (shares the shapes runs), full ~1 min.

Usage: ``python studies/harmonics.py [--quick] [--out DIR]`` (the same as
``rodstab reproduce --only harmonics``, without results.md).
"""
from rodstab.studies.common import script_main

if __name__ == "__main__":
    script_main("harmonics")
