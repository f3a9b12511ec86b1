"""Periodic orbits of the discrete rod: shooting on the simulator's step map, Floquet
multipliers through its exact tangent, and their error estimates.

Layers: `period_map` (the step map over one period and its tangent) <- `shooting` (Newton-Krylov
on the fixed point) and `floquet` (Arnoldi on the monodromy) <- `cycle` (what `rodstab orbit`
reports) <- `commands`.
"""
from .cycle import Cycle, NoCycle, PeriodicOrbit, periodic_orbit
from .period_map import PeriodMap

__all__ = ["Cycle", "NoCycle", "PeriodicOrbit", "PeriodMap", "periodic_orbit"]
