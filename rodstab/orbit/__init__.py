"""Periodic orbits of the discrete rod: shooting on the simulator's step map, Floquet
multipliers through its exact tangent, and their error estimates.

Layers: `period_map` (the step map over one period and its tangent) <- `shooting` (Newton-Krylov
on the fixed point) and `floquet` (Arnoldi on the monodromy) <- `cycle` (what `rodstab orbit`
reports) <- `commands`.  `spatial` (cycles of the full 3D rod, with the turn about the chord)
sits beside `cycle` on the same layers, `period_branch` (those cycles followed in their
period, through folds in the load) on `spatial`, and `spatial_continuation` (what
`rodstab orbits --spatial` reports: that branch with its folds, period doublings, tori and
branch points located) on `period_branch`.  `secant` is the search all the branches locate
their bifurcations with.
"""
from .cycle import Cycle, NoCycle, PeriodicOrbit, periodic_orbit
from .period_branch import PeriodFold, follow_period, locate_period_fold
from .period_map import ChordTurn, PeriodMap
from .spatial import (SpatialBranch, SpatialCycle, SpatialOrbit, follow_spatial_cycle,
                      spatial_orbit)
from .spatial_continuation import (SpatialBifurcation, SpatialContinuation,
                                   continue_spatial_cycle)

__all__ = ["ChordTurn", "Cycle", "NoCycle", "PeriodFold", "PeriodicOrbit", "PeriodMap",
           "SpatialBifurcation", "SpatialBranch", "SpatialContinuation", "SpatialCycle",
           "SpatialOrbit", "continue_spatial_cycle", "follow_period",
           "follow_spatial_cycle", "locate_period_fold", "periodic_orbit", "spatial_orbit"]
