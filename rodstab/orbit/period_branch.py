"""Non-planar cycles followed in their period, through a fold of cycles in the load.

Near the swing's low end the period grows fast as the load falls (3.85 s at 11 N/m, 4.35 s at
10.82 N/m on 32 nodes), and continuation in the load stops where shooting no longer converges
(`follow_spatial_cycle`).  Held at its period, the same cycle is a regular solution with the load
as the unknown (`shooting.shoot` with ``free_load``), so a branch stepped in the period goes on
where the load turns: a fold of cycles is a zero of dp/dT.  Its tangent (dx/dT, dp/dT, d drift/dT:
`shooting.period_tangent`, one bordered Krylov solve) predicts the next cycle, and the fold is
located by secant iterations on dp/dT, each evaluation a cycle converged at its period: Newton on
the defining condition, not bisection on time runs.  At the fold one non-trivial multiplier is
+1, which the Arnoldi multipliers check independently of the slope.

The steps per period are held along the branch (dt = T / N follows the period), so the branch
and its fold belong to one discretisation, as on the planar branches (`continuation`).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import ConvergenceError, SceneError
from ..model import load
from ..scene import Scene
from .continuation import LOCATE_ITERATIONS
from .secant import secant_zero
from .spatial import SpatialBranch, SpatialCycle, converge_spatial_cycle

#: Newton corrections per cycle on the branch before the period step is halved.  Near the
#: swing's low end a prediction 4 ms along the period tangent starts 7e-2 off and Newton
#: wanders for 5-7 corrections before it converges quadratically (the same iterates with
#: dense exact solves as with GMRES: the basin is narrow, the solves are not the limit)
BRANCH_NEWTON = 12
#: a fold is located when |dp/dT| T / |p| is below this
LOCATE_TOL = 1e-8


@dataclass(frozen=True)
class PeriodFold:
    """A fold of non-planar cycles in the load, located on a branch of held period.

    Attributes
    ----------
    param : str
    value : float
        The load at the fold (N/m or N).
    period : float
        s.
    cycle : SpatialCycle
        The cycle there, with its multipliers and ``load_slope`` (the defining function).
    located : bool
        The secant iterations met `LOCATE_TOL`.
    bracket : (float, float)
        The periods of the two branch cycles it was found between.
    iterations : int
    """

    param: str
    value: float
    period: float
    cycle: SpatialCycle = field(repr=False)
    located: bool
    bracket: tuple
    iterations: int

    @property
    def residual(self) -> float:
        """|dp/dT| T / |p| at the located point."""
        return abs(_scaled_slope(self.cycle))

    @property
    def critical_multiplier(self) -> complex:
        """The non-trivial multiplier nearest +1 (it is +1 at an exact fold)."""
        return min(self.cycle.multipliers.nontrivial(), key=lambda v: abs(v - 1.0))

    def to_dict(self) -> dict:
        mu = self.critical_multiplier
        return {"kind": "fold", "param": self.param, "value": self.value,
                "period": self.period, "frequency_hz": 1.0 / self.period,
                "drift": self.cycle.drift, "located": self.located, "residual": self.residual,
                "critical_multiplier": [float(mu.real), float(mu.imag)],
                "bracket_periods": list(self.bracket), "iterations": self.iterations}


def at_period(scene: Scene, cycle: SpatialCycle, param: str, period: float, *,
              mirror: float | None = None, multipliers: bool = True,
              max_newton: int | None = None, progress=None) -> SpatialCycle:
    """The cycle of a given period near ``cycle`` (its load the unknown), predicted along
    ``cycle``'s period tangent when it has one (the scene's load is ``cycle``'s); with
    ``mirror`` a symmetric swing about that plane (`SpatialCycle.mirror_plane`), on an even
    number of steps."""
    p0 = float(getattr(scene.loads, param)) if cycle.shooting.load is None \
        else cycle.shooting.load
    x, p, a = cycle.shooting.state, p0, cycle.drift
    if cycle.period_tangent is not None:
        dx, dp, da = cycle.period_tangent
        step = period - cycle.period
        x, p, a = x + step * dx, p + step * dp, a + step * da
    steps = cycle.steps + (cycle.steps % 2 if mirror is not None else 0)
    at = scene.with_values(**{f"loads.{param}": p})
    return converge_spatial_cycle(at, cycle.nodes, steps, x, period, a, relax=0,
                                  free_load=param, mirror=mirror, multipliers=multipliers,
                                  max_newton=max_newton or BRANCH_NEWTON, progress=progress)


def nearest_at_period(scene: Scene, evaluated: list, param: str, period: float, *,
                      mirror: float | None, multipliers: bool = True,
                      progress=None) -> SpatialCycle:
    """The cycle at ``period`` (`at_period`), started from the cycle of ``evaluated`` nearest it
    in period, and added to ``evaluated``: one evaluation of a search in the period (a fold's
    dp/dT, a crossing's |mu| - 1), each trial started from the closest cycle found so far."""
    near = min(evaluated, key=lambda c: abs(c.period - period))
    c = at_period(scene, near, param, period, mirror=mirror, multipliers=multipliers,
                  progress=progress)
    evaluated.append(c)
    return c


def follow_period(scene: Scene, start: SpatialCycle, param: str, to_period: float, *,
                  first_step: float | None = None, min_step: float | None = None,
                  max_points: int = 60, until_fold: int = 1,
                  until_load: float | None = None, until_return: bool = False,
                  progress=None) -> SpatialBranch:
    """Follow a non-planar cycle in its period, the load solved for at each period.

    Parameters
    ----------
    scene : Scene
        The rod at ``start``'s load.
    start : SpatialCycle
        A converged cycle (`spatial_orbit`, `follow_spatial_cycle`); its steps per period are
        held along the branch.  When it is a symmetric swing (``start.mirror_plane``), every
        cycle is shot on half its period with its reflection.
    param : {"follower_density", "tip_follower"}
    to_period : float
        The branch stops (``"period"``) once the period passes it (s).
    first_step : float, optional
        First period step (default 0.5 % of the period); steps grow by 1.5 after a cycle that
        took at most 3 Newton corrections and halve where shooting fails.
    min_step : float, optional
        Smallest period step tried before the branch is given up (default first_step / 32).
    max_points : int
    until_fold : int
        Stop (``"fold"``) one cycle past this many folds (dp/dT changes sign), so that the last
        can be located; 0 (or False) passes every fold.
    until_load : float, optional
        Stop (``"reached"``) once the load passes this value, moving away from the start's.
    until_return : bool
        Stop (``"returned"``) once the load, turned back by a fold, passes the start's: the
        branch has left the range between the start and ``until_load``.

    Returns
    -------
    SpatialBranch
        ``values`` the loads, each cycle with ``load_slope`` = dp/dT; ``stopped`` says why the
        branch ended (``"reached"``, ``"period"``, ``"fold"``, ``"returned"``,
        ``"max_points"`` or where shooting failed).
    """
    t_wall = time.perf_counter()
    load(param)
    if to_period == start.period:
        raise SceneError("to_period", f"= {to_period:g} is the start's own period; give "
                                      "another")
    direction = np.sign(to_period - start.period)
    step = first_step or 5e-3 * start.period
    min_step = min_step or step / 32
    max_step = 8 * step
    mirror = start.mirror_plane
    first = at_period(scene, start, param, start.period, mirror=mirror, progress=progress)
    cycles, stopped, turns = [first], "max_points", 0
    while len(cycles) < max_points:
        last = cycles[-1]
        target = last.period + direction * step
        try:
            c = at_period(scene, last, param, target, mirror=mirror, progress=progress)
        except ConvergenceError as exc:
            step /= 2
            if step < min_step:
                stopped = (f"no cycle found at period {target:.6g} s from {last.period:.6g} s "
                           f"({exc})")
                break
            continue
        cycles.append(c)
        if progress:
            progress(f"orbit: period {c.period:.6g} s, {param} = {c.shooting.load:.8g}, "
                     f"dp/dT {c.load_slope:.4g}")
        if _passed(until_load, first, c):
            stopped = "reached"
            break
        if (c.period - to_period) * direction >= 0:
            stopped = "period"
            break
        turns += last.load_slope * c.load_slope < 0
        if until_fold and turns >= until_fold:
            stopped = "fold"
            break
        # returned: past the start's load, on the far side from the first step's
        if until_return and turns and _passed(first.shooting.load, cycles[1], c):
            stopped = "returned"
            break
        its = c.shooting.newton_iterations
        step = min(step * 1.5, max_step) if its <= 3 else (step * 0.7 if its >= 5 else step)
    return SpatialBranch(param, [c.shooting.load for c in cycles], cycles, stopped,
                         time.perf_counter() - t_wall)


def _passed(load: float | None, first: SpatialCycle, c: SpatialCycle) -> bool:
    """Whether c's load is past ``load`` on the far side from ``first``'s."""
    if load is None:
        return False
    return (c.shooting.load - load) * (first.shooting.load - load) <= 0


def folds(branch: SpatialBranch) -> list[int]:
    """Indices k where dp/dT changes sign between cycles k and k + 1 of a period branch."""
    s = [c.load_slope for c in branch.cycles]
    return [k for k in range(len(s) - 1) if s[k] * s[k + 1] < 0]


def locate_period_fold(scene: Scene, branch: SpatialBranch, k: int, *,
                       progress=None) -> PeriodFold:
    """Locate the fold between cycles k and k + 1 of a period branch by secant iterations on
    dp/dT in the period; the cycle there carries its multipliers.

    Raises
    ------
    SceneError
        When dp/dT does not change sign between the two cycles.
    """
    param = branch.param
    a, b = branch.cycles[k], branch.cycles[k + 1]
    mirror = a.mirror_plane
    if a.load_slope * b.load_slope >= 0:
        raise SceneError("k", f"= {k}: dp/dT does not change sign between cycles {k} and "
                              f"{k + 1} of the branch; allowed: {folds(branch)}")
    found = [a, b]

    def slope_at(T):
        c = nearest_at_period(scene, found, param, T, mirror=mirror, multipliers=False,
                              progress=progress)
        if progress:
            progress(f"orbit: fold search, period {T:.8g} s, {param} = {c.shooting.load:.10g}, "
                     f"dp/dT {c.load_slope:.3g}")
        return _scaled_slope(c), c

    search = secant_zero(slope_at, (a.period, _scaled_slope(a), a),
                         (b.period, _scaled_slope(b), b), tol=LOCATE_TOL,
                         iterations=LOCATE_ITERATIONS)
    best = search.point
    final = at_period(scene, best, param, best.period, mirror=mirror, progress=progress)
    return PeriodFold(param, final.shooting.load, final.period, final,
                      abs(_scaled_slope(final)) < LOCATE_TOL, (a.period, b.period),
                      search.iterations)


def _scaled_slope(c: SpatialCycle) -> float:
    """dp/dT T / |p|: the fold's defining function, free of the load's and the period's units."""
    return c.load_slope * c.period / abs(c.shooting.load)
