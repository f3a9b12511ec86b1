"""Study: the beating cycle of the paper's rod as a periodic orbit (shooting, Floquet
multipliers, continuation in the load, a scan of its stability in 3D).

The physics and numerics are in the study module, `rodstab/studies/cycles.py`, and in
`docs/orbits.md`.

Run time (2 cores): quick ~1 min, full ~20 min (the branch and the 3D scan).

Usage: ``python studies/cycles.py [--quick] [--out DIR]`` (the same as
``rodstab reproduce --only cycles``, without results.md).
"""
from rodstab.studies.common import script_main

if __name__ == "__main__":
    script_main("cycles")
