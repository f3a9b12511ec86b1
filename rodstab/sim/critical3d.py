"""What a follower load does to a non-planar rest state.

Below the load-free out-of-plane limit the rod does not rest in its plane (`rodstab.sim.static3d`):
its rest state is a twisted, non-planar shape, one of a family turned about the chord.  The
static equations R(y; F) = 0 are then singular along that turn (J n = 0), and a solution at a
load F next to F = 0 exists only if the load's residual is orthogonal to the left null vector l
(the Fredholm alternative): l . dR/dF = 0.  A follower load acts along the tangent, so on a
non-planar shape it has a moment about the chord, and l . dR/dF is not zero: there is no rest
state under any load, however small.  The rod turns steadily about its chord instead, at a rate
proportional to the load at first (a drift), which `tests/test_critical3d.py` measures in time
runs.  This module decides that from the discrete statics alone, and gives the drift's rate.

The rate.  With the simulator's pencil (A, M) about the rest state (M x' = A x at linear order,
`rodstab.sim.linearize`), the load's residual r_F and the turn n (the centreline turned about
the chord by one radian and the material frame back about the tangent: d f = e3 x f,
d k = e3 x k in the body frame, v = w = 0; A n = 0), a load F moves the rod along the turn at
the rate omega: M (omega n) = A x_p - F r_F, and the left null vector l of A gives
omega = -F (l . r_F) / (l . M n).  The same holds for a twisted rod (``prestress.twist``),
whose rest states form the same family: its rest state is non-planar at any slack, so any
follower load turns it.

A rod not free to turn about its chord (an anisotropic section, a hinge) keeps a rest state
under load.  `loaded_critical_load` follows it along the load by Chebyshev collocation
(`rodstab.stability.loadarc3d`, walked by `rodstab.sim.loaded3d`) and finds where the branch
folds or the least stable eigenvalue of its Chebyshev 3D pencil crosses (a Hopf pair or a real
divergence), converged in the degree; `grid_loaded_critical_load` does the same on the
simulator's grids, Richardson-extrapolated over two, for a rod outside the Chebyshev statics.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..errors import ConvergenceError, SceneError
from ..model import UNITS, end, load, load_scale
from ..scene import Scene
from .discrete import FULL
from .integrator import operator_for
from .linearize import discrete_pencil
from .static3d import (SpatialRest, _Statics, refine, resolved_band, spatial_rest_state,
                       turns_freely)

__all__ = ["SpatialCritical", "spatial_critical_load", "loaded_critical_load",
           "grid_loaded_critical_load", "drift_solvability", "drift_rate", "turned_by_load",
           "LOADED_NODES", "SPECTRAL_DEGREES"]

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
        ``drift``: the load turns the rod about its chord from the first increment on; for a
        rest state kept under load (`loaded_critical_load`) ``fold`` (the branch ends: past it
        the rod turns), ``hopf``/``flutter`` or ``divergence``.
    frequency : float
        rad/s at onset: 0 for a drift (it starts with a vanishing rate), a fold and a
        divergence.
    error_estimate : float
        0 for a drift: the Fredholm condition decides it on every grid; else the difference of
        the last two Chebyshev degrees (the Richardson correction on the grids).
    drift_rate : float or None
        rad/s per unit of the load (``units``): the rate at which a small load turns the rod
        about its chord (right-handed about e3, the chord from the left end to the right),
        Richardson-extrapolated from the grids ``rate_nodes``.
    drift_rate_error : float or None
        Its error estimate: the difference of the last two extrapolations.
    rate_nodes : tuple of int
    solvability : tuple of float
        |l . dR/dF| on each grid (scaled; above `SOLVABILITY_TOL`).
    nodes : tuple of int
        The grids, or for a state followed by Chebyshev collocation its degrees.
    non_planarity : float
        m, of the unloaded rest state at the finest resolution.
    runtime_s : float
    method : str
    note : str
        Where the two resolutions disagree on the kind, or the estimate misses ``rtol``.
    stable_at_zero : bool
        False when the unloaded rest state is already unstable (value 0).
    rtol : float or None
        The relative tolerance the error estimate is held to (None for a drift).
    """

    param: str
    value: float
    units: str
    kind: str
    frequency: float
    error_estimate: float
    drift_rate: float
    drift_rate_error: float
    rate_nodes: tuple
    solvability: tuple
    nodes: tuple
    non_planarity: float
    runtime_s: float
    method: str = "Fredholm condition on the simulator's statics"
    note: str = ""
    stable_at_zero: bool = True
    rtol: float | None = None

    @property
    def converged(self) -> bool:
        """The error estimate meets ``rtol`` (a drift, decided on every grid, always does)."""
        return self.rtol is None or self.error_estimate <= self.rtol * abs(self.value)

    def to_dict(self) -> dict:
        """The `rodstab critical` keys, with ``state`` ``non-planar``."""
        d = {"param": self.param, "value": self.value, "units": self.units,
             "kind": self.kind, "frequency": self.frequency,
             "error_estimate": self.error_estimate, "state": "non-planar", "family": "3d",
             "method": self.method, "nodes": list(self.nodes),
             "non_planarity": self.non_planarity, "stable_at_zero": self.stable_at_zero,
             "converged": self.converged, **({"rtol": self.rtol} if self.rtol else {})}
        if self.kind == "drift":
            d.update(drift_rate=self.drift_rate, drift_rate_error=self.drift_rate_error,
                     rate_nodes=list(self.rate_nodes), solvability=list(self.solvability))
        if self.note:
            d["note"] = self.note
        d["runtime_s"] = self.runtime_s
        return d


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


def turned_by_load(scene: Scene, nodes: int = 33) -> tuple[bool, SpatialRest | None]:
    """(whether the scene's follower load turns its unloaded non-planar rest state about the
    chord, so that no rest state exists under the load; that unloaded state on ``nodes``
    points, or None where the question does not arise: no follower load, or a rod not free to
    turn about its chord)."""
    if scene.loads.follower_density == 0.0 or not turns_freely(scene):
        return False, None
    unloaded = scene.with_values(**{"loads.follower_density": 0.0})
    rest = spatial_rest_state(unloaded, nodes)
    if rest.planar:
        return False, rest
    return drift_solvability(unloaded, rest, "follower_density") > SOLVABILITY_TOL, rest


def drift_rate(scene: Scene, rest: SpatialRest, param: str) -> float:
    """Rate (rad/s per unit of ``param``'s units) at which a small load turns a rest state of
    a rod free to turn about its chord (see the module's text), on the rest state's grid."""
    y = rest.state
    A, M = discrete_pencil(scene, y, FULL)
    op = operator_for(scene, y.shape[0])
    still = np.zeros_like(y)
    F0 = scene.loads.follower_density
    # the residual is linear in the follower density: its change under one N/m
    r_F = (op.residual(still, y, F0 + 1.0) - op.residual(still, y, F0)).ravel()
    r = np.zeros(A.shape[0])
    left = (A.shape[0] - r_F.size) // 2                              # the left end's rows
    r[left:left + r_F.size] = r_F
    e3 = np.array([0.0, 0.0, 1.0])
    turn = np.zeros_like(y)
    turn[:, 6:9], turn[:, 9:12] = np.cross(e3, y[:, 6:9]), np.cross(e3, y[:, 9:12])
    turn = turn.ravel()
    Mn = M @ turn
    # l: A' l = 0 normalised by l . M n = 1, from the bordered system [A' n; (M n)' 0], regular
    # where the rate is finite (n is not in the range of A', being its null space's complement)
    n = A.shape[0]
    bordered = np.zeros((n + 1, n + 1))
    bordered[:n, :n], bordered[:n, n], bordered[n, :n] = A.T, turn, Mn
    try:
        l = np.linalg.solve(bordered, np.r_[np.zeros(n), 1.0])[:n]
    except np.linalg.LinAlgError:
        raise SceneError(param, "the load's turn rate is not defined here (the turn about the "
                                "chord meets no damping or inertia)") from None
    return float(-(l @ r))


#: grids of a rest state's critical load under load (Richardson on the two).  A third,
#: 129 points, is not used: its pencil takes 5 s a point, and its resolved band reaches grid
#: modes whose real parts come out positive (a Hopf at 2554 rad/s on a turned anisotropic
#: state at 0.35 where 33 and 65 points find the fold)
LOADED_NODES, GRID_LOADED_RTOL = (33, 65), 1e-3
#: Chebyshev degrees of a rest state's critical load under load, raised until two agree to
#: LOADED_RTOL; the grid whose unloaded rest state starts them and whose resolved band bounds
#: the eigenvalues; the fraction of a degree's critical load from which the next starts
SPECTRAL_DEGREES, LOADED_RTOL = (24, 32, 48, 64, 96), 1e-8
BRANCH_NODES, SHORT_OF = 33, 0.9
#: grids of the drift rate's Richardson ladder (box scheme, O(h^2))
RATE_NODES = (33, 65, 129)


def _extrapolated_rate(scene: Scene, rests: list, param: str) -> tuple[float, float]:
    """(value, error estimate) of the drift rate from rest states on `RATE_NODES`."""
    rates = np.array([drift_rate(scene, rest, param) for rest in rests])
    rich = (4 * rates[1:] - rates[:-1]) / 3
    return float(rich[-1]), float(abs(rich[-1] - rich[-2]))


def spatial_critical_load(scene: Scene, param: str, *, grids=(33, 65)) -> SpatialCritical:
    """First loss of stability of the scene's unloaded non-planar rest state under ``param``.

    Parameters
    ----------
    scene : Scene
        Left end clamped, right end held; its unloaded rest state non-planar (below the
        load-free out-of-plane limit, or twisted).
    param : str
        ``follower_density``.
    grids : tuple of int
        Grids (points) on which the Fredholm condition is evaluated.

    Returns
    -------
    SpatialCritical
        A drift at zero load where the load turns the rod (free to turn about its chord, the
        load with a moment about it); else `loaded_critical_load`.

    Raises
    ------
    SceneError
        The unloaded rest state is planar, or the load is not a follower density (the only
        load of a rod held at both ends).
    """
    t0 = time.perf_counter()
    if not load(param).distributed:
        raise SceneError("param", f"a rod held at both ends carries follower_density only, "
                                  f"got {param!r}")
    unloaded = scene.with_values(**{f"loads.{param}": 0.0})
    if not turns_freely(unloaded):
        # the load does not turn it: the rest state is kept under load, and lost on the way
        return loaded_critical_load(scene, param)
    values, rests = [], {}
    for n in grids:
        rest = _rest_on(unloaded, n, rests)
        if rest.planar:
            raise SceneError("prestress.end_to_end", "the unloaded rest state is planar: the "
                                                     "planar stability analysis applies")
        values.append(drift_solvability(unloaded, rest, param))
    if min(values) <= SOLVABILITY_TOL:
        # the load has no moment about the chord: the rest state is kept under load
        return loaded_critical_load(scene, param)
    rate, rate_error = _extrapolated_rate(
        unloaded, [_rest_on(unloaded, n, rests) for n in RATE_NODES], param)
    return SpatialCritical(param=param, value=0.0, units=UNITS[param], kind="drift",
                           frequency=0.0, error_estimate=0.0, drift_rate=rate,
                           drift_rate_error=rate_error, rate_nodes=RATE_NODES,
                           solvability=tuple(values), nodes=tuple(grids),
                           non_planarity=rests[max(grids)].non_planarity,
                           runtime_s=time.perf_counter() - t0)


def _rest_on(scene: Scene, nodes: int, found: dict) -> SpatialRest:
    """The rest state on ``nodes`` points: found before, refined from the finest coarser grid
    found, or solved."""
    if nodes not in found:
        coarser = [n for n in found if n < nodes]
        found[nodes] = (refine(scene, found[max(coarser)], nodes) if coarser
                        else spatial_rest_state(scene, nodes))
    return found[nodes]


def loaded_critical_load(scene: Scene, param: str = "follower_density") -> SpatialCritical:
    """First loss of stability of a non-planar rest state kept under load: followed along the
    load by Chebyshev collocation of the 3D statics with the Chebyshev 3D pencil
    (`rodstab.stability.loadarc3d`), the degree raised through `SPECTRAL_DEGREES` until two
    agree to `LOADED_RTOL`; the error estimate is their difference.  Each degree after the
    first starts from the coarser one's point short of its critical load.  A rod whose left
    end is not clamped (outside the Chebyshev statics) is followed on the simulator's grids
    instead (`grid_loaded_critical_load`)."""
    t0 = time.perf_counter()
    if not load(param).distributed:
        raise SceneError("param", f"a rod held at both ends carries follower_density only, "
                                  f"got {param!r}")
    if not end(scene.ends.left, "ends.left").clamps:
        return grid_loaded_critical_load(scene, param)
    from ..stability.loadarc3d import ChebyshevLoadArc
    from .loaded3d import loaded_branch_critical
    unloaded = scene.with_values(**{f"loads.{param}": 0.0})
    start = spatial_rest_state(unloaded, BRANCH_NODES)
    band = resolved_band(scene, BRANCH_NODES)
    levels, first, quiet = [], None, 0.0
    for N in SPECTRAL_DEGREES:
        arc = ChebyshevLoadArc(scene, N, start, band, first=first)
        found = _crossing_refined(scene, arc, levels[-1]) if levels else None
        if found is None:
            found = loaded_branch_critical(scene, N, arc=arc, quiet_below=quiet)
        if first is not None and not found["stable_at_zero"]:
            # unstable already where the coarser degree was not: walk this one from zero
            arc = ChebyshevLoadArc(scene, N, start, band)
            found = loaded_branch_critical(scene, N, arc=arc)
        levels.append(found)
        start = arc.rest
        if len(levels) >= 2 and _agree(levels[-2], found):
            break
        first, quiet = _short_of(found)
    fine = levels[-1]
    error = abs(fine["value"] - levels[-2]["value"]) if len(levels) > 1 else float("inf")
    kinds = {f["kind"] for f in levels[-2:]}
    notes = [] if len(kinds) == 1 else [
        f"the degrees disagree on the kind ({', '.join(f['kind'] for f in levels[-2:])} at "
        f"degrees {', '.join(str(f['nodes']) for f in levels[-2:])})"]
    if not error <= LOADED_RTOL * abs(fine["value"]):
        notes.append(f"not converged to rtol {LOADED_RTOL:g}: degrees "
                     f"{levels[-2]['nodes']} and {fine['nodes']} differ by "
                     f"{error / max(abs(fine['value']), 1e-300):.1e} of the value")
    return SpatialCritical(param=param, value=float(fine["value"]), units=UNITS[param],
                           kind=fine["kind"], frequency=float(fine["frequency"]),
                           error_estimate=float(error), drift_rate=None,
                           drift_rate_error=None, rate_nodes=(), solvability=(),
                           nodes=tuple(f["nodes"] for f in levels),
                           non_planarity=float(fine["rest"].plane()[0]),
                           runtime_s=time.perf_counter() - t0,
                           method="Chebyshev continuation of the 3D statics along the load, "
                                  "with the Chebyshev 3D pencil", note="; ".join(notes),
                           stable_at_zero=bool(levels[0]["stable_at_zero"]),
                           rtol=LOADED_RTOL)


def _crossing_refined(scene: Scene, arc, coarse: dict):
    """A coarser degree's Hopf pair or divergence located again at this degree by the secant
    at fixed loads (`ChebyshevLoadArc.crossing_near`), in the shape of
    `rodstab.sim.loaded3d.loaded_branch_critical`'s result; None for a fold, a loss at zero
    load, or a secant that does not settle (the caller walks the arc instead)."""
    from .loaded3d import _kind
    if coarse["kind"] == "fold" or not coarse["stable_at_zero"] or coarse["value"] <= 0.0:
        return None
    near = coarse["arc"].state(coarse["points"][-1])
    try:
        F, lam, z = arc.crossing_near(near, coarse["value"])
    except ConvergenceError:
        return None
    return {"value": float(F), "kind": _kind(scene, lam), "frequency": abs(lam.imag),
            "eigenvalue": lam, "loads": [float(F)], "growth": [lam.real], "nodes": arc.nodes,
            "stable_at_zero": True, "rest": arc.rest, "points": [z], "arc": arc}


def _agree(coarse: dict, fine: dict) -> bool:
    return (coarse["kind"] == fine["kind"]
            and abs(fine["value"] - coarse["value"]) <= LOADED_RTOL * abs(fine["value"]))


def _short_of(found: dict):
    """(first, quiet_below) for the next degree: the walked point nearest below
    `SHORT_OF` of the critical load (None from a loss at zero load), and that fraction of it
    (no eigenvalues below: the next degree's shift of the load is far smaller)."""
    arc, value = found["arc"], found["value"]
    if not found["stable_at_zero"] or value <= 0.0:
        return None, 0.0
    below = [z for z in found["points"] if arc.load(z) <= SHORT_OF * value]
    if not below:
        return None, SHORT_OF * value
    z = max(below, key=arc.load)
    if arc.load(z) <= 0.0:
        return None, SHORT_OF * value
    return (arc.state(z), arc.load(z)), SHORT_OF * value


def grid_loaded_critical_load(scene: Scene, param: str = "follower_density") -> SpatialCritical:
    """First loss of stability of a non-planar rest state kept under load
    (`rodstab.sim.loaded3d.loaded_branch_critical`) on the two grids `LOADED_NODES`, the finer
    started from the coarser one's unloaded state, Richardson-extrapolated (box scheme,
    O(h^2)).  The error estimate is the extrapolation's correction, held to `GRID_LOADED_RTOL`."""
    t0 = time.perf_counter()
    if not load(param).distributed:
        raise SceneError("param", f"a rod held at both ends carries follower_density only, "
                                  f"got {param!r}")
    from .loaded3d import loaded_branch_critical
    coarse_nodes, fine_nodes = LOADED_NODES
    coarse = loaded_branch_critical(scene, coarse_nodes)
    # the finer grid's eigenvalues from 0.9 of the coarser grid's load on (its shift is
    # O(h^2): 0.3 % for the folds and Hopf pairs measured, 4 % for a hinge at 33/65 points);
    # folds are found at any load
    quiet = 0.9 * coarse["value"] if coarse["stable_at_zero"] else 0.0
    fine = loaded_branch_critical(scene, fine_nodes, quiet_below=quiet, coarser=coarse["rest"])
    found = [coarse, fine]
    value, frequency = ((4.0 * fine[k] - coarse[k]) / 3.0 for k in ("value", "frequency"))
    # the extrapolation's correction
    error = float(abs(value - fine["value"]))
    kinds = {f["kind"] for f in found}
    notes = [] if len(kinds) == 1 else [
        f"the grids disagree on the kind ({', '.join(f['kind'] for f in found)} on "
        f"{', '.join(str(f['nodes']) for f in found)} points)"]
    if error > GRID_LOADED_RTOL * abs(value):
        notes.append(f"not converged to rtol {GRID_LOADED_RTOL:g}: the estimate is "
                     f"{error / abs(value):.1e} of the value on {coarse_nodes}/"
                     f"{fine_nodes} points (finer grids are not used: see "
                     f"rodstab.sim.critical3d.LOADED_NODES)")
    note = "; ".join(notes)
    rest = fine["rest"]
    return SpatialCritical(param=param, value=float(value), units=UNITS[param],
                           kind=fine["kind"], frequency=float(max(frequency, 0.0)),
                           error_estimate=error,
                           drift_rate=None, drift_rate_error=None, rate_nodes=(),
                           solvability=(), nodes=tuple(f["nodes"] for f in found),
                           non_planarity=rest.non_planarity,
                           runtime_s=time.perf_counter() - t0,
                           method="continuation of the simulator's 3D statics along the load, "
                                  "with the full 3D pencil", note=note,
                           stable_at_zero=bool(fine["stable_at_zero"]), rtol=GRID_LOADED_RTOL)
