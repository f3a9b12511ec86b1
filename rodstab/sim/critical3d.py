"""What a follower load does to a non-planar rest state of a rod free to turn about its chord.

Below the load-free out-of-plane limit the rod does not rest in its plane (`rodstab.sim.static3d`):
its rest state is a twisted, non-planar shape, one of a family turned about the chord.  The
static equations R(y; F) = 0 are then singular along that turn (J n = 0), and a solution at a
load F next to F = 0 exists only if the load's residual is orthogonal to the left null vector l
(the Fredholm alternative): l . dR/dF = 0.  A follower load acts along the tangent, so on a
non-planar shape it has a moment about the chord, and l . dR/dF is not zero: there is no rest
state under any load, however small.  The rod turns steadily about its chord instead, at a rate
proportional to the load at first (a drift), which `tests/test_critical3d.py` measures in time
runs.  This module decides that from the discrete statics alone.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..errors import SceneError
from ..model import UNITS, load, load_scale
from ..scene import Scene
from .static3d import SpatialRest, _Statics, spatial_rest_state, turns_freely

__all__ = ["SpatialCritical", "spatial_critical_load", "drift_solvability"]

#: |l . dR/dF| (scaled, per unit dimensionless load) above which a load has no rest state
#: nearby; rounding leaves it near 1e-12 where the load has no moment about the chord
SOLVABILITY_TOL = 1e-8


@dataclass(frozen=True)
class SpatialCritical:
    """The first loss of stability of a non-planar rest state.

    Attributes
    ----------
    param : str
    value : float
        The load (``units``) at which the rest state is lost: 0 for a drift.
    units : str
    kind : str
        ``drift``: the load turns the rod about its chord from the first increment on.
    frequency : float
        0 (the drift starts with a vanishing rate).
    error_estimate : float
        0: the Fredholm condition decides it on every grid.
    solvability : tuple of float
        |l . dR/dF| on each grid (scaled; above `SOLVABILITY_TOL`).
    nodes : tuple of int
    non_planarity : float
        m, of the unloaded rest state on the finer grid.
    runtime_s : float
    """

    param: str
    value: float
    units: str
    kind: str
    frequency: float
    error_estimate: float
    solvability: tuple
    nodes: tuple
    non_planarity: float
    runtime_s: float

    def to_dict(self) -> dict:
        """The `rodstab critical` keys, with ``state`` ``non-planar``."""
        return {"param": self.param, "value": self.value, "units": self.units,
                "kind": self.kind, "frequency": self.frequency,
                "error_estimate": self.error_estimate, "state": "non-planar",
                "family": "3d", "method": "Fredholm condition on the simulator's statics",
                "solvability": list(self.solvability), "nodes": list(self.nodes),
                "non_planarity": self.non_planarity, "runtime_s": self.runtime_s}


def drift_solvability(scene: Scene, rest: SpatialRest, param: str) -> float:
    """|l . dR/dp| at a rest state of a rod free to turn about its chord, per unit of the
    load's scale: zero when a small load keeps a rest state nearby, nonzero when it turns the
    rod (l the left null vector of the scaled static Jacobian)."""
    problem = _Statics(scene, rest.state.shape[0], 0.5)
    J = problem.jacobian(rest.state) / problem.row[:, None] * problem.col[None, :]
    left = np.linalg.svd(J)[0][:, -1]
    scale = load_scale(scene, param)
    base = problem.residual(rest.state) / problem.row
    problem.follower = problem.follower + scale
    dR = problem.residual(rest.state) / problem.row - base   # linear in the load
    return float(abs(left @ dR))


def spatial_critical_load(scene: Scene, param: str, *, grids=(33, 65)) -> SpatialCritical:
    """First loss of stability of the scene's unloaded non-planar rest state under ``param``.

    Parameters
    ----------
    scene : Scene
        Left end clamped, right end clamped or pinned, isotropic section; its unloaded rest
        state non-planar (below the load-free out-of-plane limit).
    param : str
        ``follower_density``.
    grids : tuple of int
        Grids (points) on which the Fredholm condition is evaluated.

    Returns
    -------
    SpatialCritical

    Raises
    ------
    SceneError
        The unloaded rest state is planar, or the rod is not free to turn about its chord, or
        the load is not a follower density (the only load of a rod held at both ends).
    """
    t0 = time.perf_counter()
    if not load(param).distributed:
        raise SceneError("param", f"a rod held at both ends carries follower_density only, "
                                  f"got {param!r}")
    unloaded = scene.with_values(**{f"loads.{param}": 0.0})
    if not turns_freely(unloaded):
        raise SceneError("ends", "the loss of stability of a non-planar rest state is computed "
                                 "for rods free to turn about their chord only (isotropic, "
                                 "clamped, right end clamped or pinned)")
    values, rest = [], None
    for n in grids:
        rest = spatial_rest_state(unloaded, n)
        if rest.planar:
            raise SceneError("prestress.end_to_end", "the unloaded rest state is planar: the "
                                                     "planar stability analysis applies")
        values.append(drift_solvability(unloaded, rest, param))
    if min(values) <= SOLVABILITY_TOL:
        raise SceneError(param, "the load keeps a rest state next to the non-planar one (its "
                                "moment about the chord vanishes); its stability along the "
                                "load is not computed yet")
    return SpatialCritical(param=param, value=0.0, units=UNITS[param], kind="drift",
                           frequency=0.0, error_estimate=0.0, solvability=tuple(values),
                           nodes=tuple(grids), non_planarity=rest.non_planarity,
                           runtime_s=time.perf_counter() - t0)
