"""Branches of 3D rest states in a parameter (L_ee/L, GJ/EI, ...), with their stability.

The non-planar branch is followed by the Chebyshev 3D statics (`rodstab.stability.statics3d`):
Newton at each parameter value from the state at the previous one, at a fixed degree.  Where
the branch meets the planar one (the out-of-plane pitchfork) its non-planarity goes to zero
and Newton lands on the planar state: the branch ends there.  The planar branch at the same
values comes from the planar statics.

Stability is the least stable eigenvalue of the Chebyshev 3D pencil about each state
(`rodstab.stability.pencil3d`, at the statics' degree; the neutral turn about the chord of a
rod free to turn left out), among those below the resolved band of a grid of ``nodes`` points.
The planar state is solved by the same Chebyshev 3D statics, from the planar grid state, so
that both branches' growth rates are converged alike.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..errors import ConvergenceError
from ..files import PlainData
from ..scene import Scene
from .statics3d import ChebyshevRest3D, chebyshev_rest_state, solve_degree

__all__ = ["SpatialBranch", "spatial_branch", "BRANCH_DEGREE", "STABILITY_NODES"]

#: degree of the Chebyshev statics along a branch (the S-shaped states converge to 1e-12 by 48)
BRANCH_DEGREE = 48
#: grid of the stability check along a branch
STABILITY_NODES = 33
#: non-planarity (relative to L) below which the branch has reached the planar one
MERGED = 1e-6


@dataclass(frozen=True)
class SpatialBranch(PlainData):
    """A branch of 3D rest states over a parameter, beside the planar branch.

    Attributes
    ----------
    key : str
        The dotted scene key varied.
    values : ndarray
        Its values, in the order followed.
    compression, torque, non_planarity : ndarray
        N, N m, m of the non-planar branch at each value (nan past its end).
    growth : ndarray
        1/s, the real part of the least stable eigenvalue of the Chebyshev 3D pencil (below
        the resolved band of ``nodes`` grid points).
    planar_compression, planar_growth : ndarray
        The planar branch's compression and the real part of its least stable eigenvalue (out
        of its plane or in it), from the same Chebyshev statics and pencil.
    ended_at : float or None
        The first value at which the branch had merged into the planar one.
    degree, nodes : int
    runtime_s : float
    """

    key: str
    values: np.ndarray
    compression: np.ndarray
    torque: np.ndarray
    non_planarity: np.ndarray
    growth: np.ndarray
    planar_compression: np.ndarray
    planar_growth: np.ndarray
    ended_at: float | None
    degree: int
    nodes: int
    runtime_s: float

    def stable(self) -> np.ndarray:
        """Whether the non-planar state at each value is stable (resolved eigenvalues in the
        left half-plane)."""
        return self.growth < 0.0


def grid_state(scene: Scene, rest: ChebyshevRest3D, nodes: int):
    """The simulator's rest state on ``nodes`` points from a Chebyshev one: its forces and
    curvatures resampled, then Newton on the grid's statics (the turn about the chord as the
    border where the rod turns freely)."""
    from ..sim.static3d import SpatialRest, refine
    L, EI = scene.rod.length, scene.rod.EI1
    s = np.linspace(0.0, L, nodes)
    fields = rest.at(s)
    y = np.zeros((nodes, 12))
    y[:, 6:9], y[:, 9:12] = fields["force"], fields["curvature"]
    e3 = np.array([0.0, 0.0, 1.0])
    turn = np.concatenate([np.cross(e3, y[:, 6:9]) * L ** 2 / EI,
                           np.cross(e3, y[:, 9:12]) * L], axis=1)
    start = SpatialRest(s=s, state=y, positions=fields["positions"], frames=None, planar=False,
                        non_planarity=0.0, plane_angle=0.0, growth=float("nan"), iterations=0,
                        residual=0.0, runtime_s=0.0, turn=turn)
    return refine(scene, start, nodes)


def chebyshev_growth(scene: Scene, rest: ChebyshevRest3D, nodes: int) -> float:
    """Real part (1/s) of the least stable eigenvalue of the Chebyshev 3D pencil about
    ``rest``, below the resolved band of ``nodes`` grid points."""
    from ..sim.static3d import resolved_band
    from .pencil3d import least_stable
    return least_stable(scene, rest, resolved_band(scene, nodes)).real


def planar_chebyshev(scene: Scene, planar, degree: int) -> ChebyshevRest3D:
    """The planar rest state by the Chebyshev 3D statics, from the grid's planar state."""
    from ..sim.static3d import _Statics
    grid = _Statics(scene, planar.s.size, 0.5).result(planar.state_vector(), float("nan"), 0,
                                                      time.perf_counter())
    return solve_degree(scene, degree, grid)


def spatial_branch(scene: Scene, key: str, values, *, start: ChebyshevRest3D | None = None,
                   degree: int = BRANCH_DEGREE, nodes: int = STABILITY_NODES) -> SpatialBranch:
    """Follow the scene's non-planar rest state over ``values`` of the scene key ``key``.

    Parameters
    ----------
    scene : Scene
    key : str
        Dotted scene key, e.g. ``prestress.end_to_end``.
    values : sequence of float
        In the order to follow them; the first must have a non-planar rest state (or give
        ``start``).
    start : ChebyshevRest3D, optional
        The state at the first value.
    degree, nodes : int
        Chebyshev degree of the statics and the pencil; the grid whose resolved band bounds
        the eigenvalues.

    Returns
    -------
    SpatialBranch

    Raises
    ------
    ConvergenceError
        Newton failed at a value (``partial``: the branch up to it).
    """
    from ..sim.static import static_state
    t0 = time.perf_counter()
    values = np.asarray(values, float)
    L = scene.rod.length
    rows = {name: np.full(values.size, np.nan) for name in
            ("compression", "torque", "non_planarity", "growth", "planar_compression",
             "planar_growth")}
    ended_at, rest = None, start
    for i, v in enumerate(values):
        sc = scene.with_values(**{key: float(v)})
        planar = planar_chebyshev(sc, static_state(sc, nodes), degree)
        rows["planar_compression"][i] = planar.compression
        rows["planar_growth"][i] = chebyshev_growth(sc, planar, nodes)
        if ended_at is not None:
            continue
        try:
            rest = (chebyshev_rest_state(sc, degrees=(degree, degree + 16)) if rest is None
                    else solve_degree(sc, degree, rest))
        except ConvergenceError as exc:
            exc.partial = _branch(key, values, rows, ended_at, degree, nodes, t0)
            raise
        npl = rest.plane()[0]
        if npl < MERGED * L:
            ended_at = float(v)
            continue
        rows["compression"][i], rows["torque"][i] = rest.compression, rest.torque
        rows["non_planarity"][i] = npl
        rows["growth"][i] = chebyshev_growth(sc, rest, nodes)
    return _branch(key, values, rows, ended_at, degree, nodes, t0)


def _branch(key, values, rows, ended_at, degree, nodes, t0) -> SpatialBranch:
    return SpatialBranch(key=key, values=values, ended_at=ended_at, degree=degree, nodes=nodes,
                         runtime_s=time.perf_counter() - t0, **rows)
