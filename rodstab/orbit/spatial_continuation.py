"""Non-planar cycles continued in a load, with their stability and bifurcations
(``rodstab orbits --spatial``).

The cycle is followed in its period with the load the unknown (`period_branch.follow_period`).
That form passes a fold in the load as a regular point, where natural continuation in the load
stalls for minutes before it (the swing of the paper's rod: 27 minutes to get within 0.01 N/m of
its fold, against 2 minutes in the period).  The period must be monotone along the branch for
this to work; where it turns, the branch stops and says so.

Between consecutive cycles, every non-trivial multiplier that crosses the unit circle is matched
to its nearest at the previous cycle and classified by where it crosses: near +1 at a turn of the
load, a fold (`period_branch.locate_period_fold`, on dp/dT); -1, period doubling; a complex pair,
a torus (Neimark-Sacker); +1 without a turn, a branch point (for a symmetric swing, where it
loses its reflection symmetry).  Each crossing is located by secant iterations in the period on
|mu| - 1, the multiplier followed by continuity, each evaluation a cycle converged at its period
with its Arnoldi multipliers: Newton on the defining condition, as on the planar branch
(`continuation`).

With ``check``, the branch is followed again at 3/4 of the nodes, and apart from that at 3/4
of the steps (4/3 of dt), from its first cycle, and its bifurcations are located there; each
one's error estimate is the two changes over (4/3)^2 - 1, added (the located fold is second
order in the grid, docs/orbits.md; refined together, the two parts can cancel).  The coarse
branches start from the fine one's first cycle, resampled and held at its period with the load
the unknown (`spatial._refined` with ``free_load``): another grid moves the branch along the
load by as much as its width, so that at the same load a resampled cycle may be far from the
coarse one, or have none near it (past the coarse grid's fold), while at the same period it
sits at the same place on the branch.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np

from ..errors import ConvergenceError, SceneError
from ..model import load
from ..scene import Scene
from .continuation import FOLD_ARGUMENT, LOCATE_ITERATIONS, LOCATE_TOL, crossing_kind
from .period_branch import (at_period, folds, follow_period, locate_period_fold,
                            nearest_at_period)
from .secant import secant_zero
from .spatial import SpatialBranch, SpatialCycle, _refined, reflection_parity, symmetric_form

#: the period branch runs over at most this factor of the start's period, either way
PERIOD_REACH = 4.0
#: how far past the fine branch's last period a check branch runs when the fine one ended
#: at its period reach or its last point (the grids' periods at the same bifurcation differ by
#: 1.3-1.5 % on the swing, 24 and 32 nodes)
CHECK_PERIOD_MARGIN = 0.1
#: bounds of the first period step, as fractions of the period (its default is the period
#: change that moves the load by 2 % of the distance to the target, along dp/dT)
FIRST_STEP_BOUNDS = (1e-3, 2e-2)


@dataclass(frozen=True)
class SpatialBifurcation:
    """A located bifurcation of a non-planar cycle branch.

    Attributes
    ----------
    kind : str
        ``fold``, ``period-doubling``, ``torus`` or ``branch-point`` (a multiplier through +1
        where the load does not turn).
    param : str
    value : float
        The load there (N/m or N).
    period : float
        s.
    multiplier : complex
        The critical multiplier (for a fold, the non-trivial one nearest +1).
    located : bool
        The secant iterations met `LOCATE_TOL` on the defining function.
    residual : float
        Its |value| at the located point (|mu| - 1, or dp/dT T / p for a fold).
    bracket : (float, float)
        The loads of the two branch cycles it was found between.
    cycle : SpatialCycle
        The cycle at the located point.
    symmetric : bool
        The cycle is a swing with a mirror plane (a branch point then breaks its reflection).
    error_estimate : float or None
        (|value - coarse_value| + |value - coarse_step_value|) / ((4/3)^2 - 1); None when not
        checked or not found again.
    coarse_value, coarse_step_value : float or None
        The same bifurcation located at 3/4 of the nodes, and at 3/4 of the steps (4/3 of dt).
    finer_value : float or None
        Located at 4/3 of the nodes instead, where the branch at 3/4 of them could not be
        started; its part of the estimate is |value - finer_value| / (1 - (3/4)^2).
    check : str or None
        What failed among the other discretisations: why there is no estimate, or why its
        space part comes from ``finer_value``.
    fold_order : int or None
        For a fold, how many folds come before it along the branch (0 for the first).
    load_turn : str or None
        For a fold, ``"minimum"`` or ``"maximum"``: the load there is least or greatest along
        the branch nearby.  A fold on another discretisation is its partner when it has the
        same order and turn: on a branch that snakes (its period growing towards a
        homoclinic orbit) the folds lie close together in the load, and the nearest in load
        can be another turn of the snake.
    parity : float or None
        For a real critical multiplier of a symmetric swing, nu of `spatial.reflection_parity`
        (mu = nu^2): near +1 the mode keeps the swing's reflection half a period on (a fold
        must), near -1 it breaks it (a symmetry-breaking branch point).  None otherwise.
    """

    kind: str
    param: str
    value: float
    period: float
    multiplier: complex
    located: bool
    residual: float
    bracket: tuple
    cycle: SpatialCycle = field(repr=False)
    symmetric: bool = False
    error_estimate: float | None = None
    coarse_value: float | None = None
    coarse_step_value: float | None = None
    finer_value: float | None = None
    check: str | None = None
    fold_order: int | None = None
    load_turn: str | None = None
    parity: float | None = None

    def to_dict(self) -> dict:
        m = self.multiplier
        return {"kind": self.kind, "param": self.param, "value": self.value,
                "period": self.period, "frequency_hz": 1.0 / self.period,
                "drift": self.cycle.drift, "multiplier": [float(m.real), float(m.imag)],
                "located": bool(self.located), "residual": float(self.residual),
                "between": list(self.bracket), "symmetric": self.symmetric,
                "error_estimate": self.error_estimate, "coarse_value": self.coarse_value,
                "coarse_step_value": self.coarse_step_value, "finer_value": self.finer_value,
                "check": self.check, "fold_order": self.fold_order, "load_turn": self.load_turn,
                "parity": self.parity}

    @property
    def label(self) -> str:
        """The kind, and for a fold its order and turn (``fold 2, a minimum of the load``)."""
        if self.fold_order is None:
            return self.kind
        return f"{self.kind} {self.fold_order + 1}, a {self.load_turn} of the load"


@dataclass(frozen=True)
class SpatialContinuation:
    """A non-planar cycle branch followed in its period (`continue_spatial_cycle`).

    Attributes
    ----------
    param : str
    branch : SpatialBranch
        The cycles, each with its load (``values``), ``load_slope`` dp/dT and multipliers;
        ``branch.stopped`` says why it ended.
    bifurcations : list of SpatialBifurcation
        In the order met along the branch.
    runtime_s : float
    """

    param: str
    branch: SpatialBranch
    bifurcations: list
    runtime_s: float

    @property
    def stopped(self) -> str:
        return self.branch.stopped

    def to_dict(self) -> dict:
        b = self.branch
        first = b.cycles[0]
        points = []
        for k, (v, c) in enumerate(zip(b.values, b.cycles)):
            lead = b.leading(k)
            points.append({"value": v, "period": c.period, "frequency_hz": 1.0 / c.period,
                           "drift": c.drift, "swing": c.swing, "stable": bool(abs(lead) < 1.0),
                           "leading": [float(lead.real), float(lead.imag)],
                           "load_slope": c.load_slope, "pause": c.pause})
        return {"param": self.param, "points": points,
                "bifurcations": [f.to_dict() for f in self.bifurcations],
                "numerics": {"nodes": first.nodes, "steps_per_period": first.steps,
                             "form": "half period, reflection" if first.mirror_plane is not None
                             else "whole period"},
                "stopped": self.stopped, "runtime_s": self.runtime_s}

    def table(self) -> tuple[list[str], list[list]]:
        """Columns and rows of the branch's CSV: `SpatialBranch.table`, dp/dT and the
        `SpatialCycle.pause`."""
        cols, rows = self.branch.table()
        return cols + ["load_slope", "pause"], [r + [c.load_slope, c.pause]
                                                for r, c in zip(rows, self.branch.cycles)]


def continue_spatial_cycle(scene: Scene, start: SpatialCycle, param: str, to: float, *,
                           first_step: float | None = None, max_points: int = 60,
                           until_fold: int = 0, check: bool = True,
                           progress=None) -> SpatialContinuation:
    """Continue a non-planar cycle in a load towards ``to``, with its multipliers, locating its
    folds, period doublings, tori and branch points.

    Parameters
    ----------
    scene : Scene
        The rod at ``start``'s load.
    start : SpatialCycle
        A converged cycle with its multipliers (`spatial_orbit`); its steps per period are held
        along the branch (dt = T / N follows the period).  A swing is shot on half its period
        with its reflection (on one step more when its steps are odd).
    param : {"follower_density", "tip_follower"}
    to : float
        The branch goes through folds of cycles until its load passes this value, or passes
        back over the start's (turned by a fold: it has left the range between the two),
        until its period has changed `PERIOD_REACH`-fold, or after ``max_points`` cycles.
    first_step : float, optional
        First load step (default 2 % of the distance to ``to``), turned into a period step by
        the start's dp/dT.
    until_fold : int
        Stop (``"fold"``) one cycle past this many folds instead (0: through all of them).
    check : bool
        Follow the branch again at 3/4 of the nodes, and at 3/4 of the steps, and locate its
        bifurcations on both, for each one's ``error_estimate``.
    progress : callable, optional
        Receives one line per cycle.

    Raises
    ------
    SceneError
        When ``to`` is the start's load.
    ConvergenceError
        When the start cannot be held at its own period (with Newton's residuals).
    """
    t_wall = time.perf_counter()
    load(param)
    p0 = float(getattr(scene.loads, param))
    if to == p0:
        raise SceneError("to", f"= {to:g} is the scene's own {param}; give another value")
    start = symmetric_form(scene, start)
    held = at_period(scene, start, param, start.period, mirror=start.mirror_plane,
                     progress=progress)
    slope = held.load_slope
    if not np.isfinite(slope) or slope == 0.0:
        raise ConvergenceError(f"the cycle at {param} = {p0:g} has dp/dT = {slope:g}: its period "
                               "does not tell the loads apart there (a fold in the load); "
                               "start from another load")
    towards = np.sign((to - p0) * slope)
    step = abs((first_step or 0.02 * abs(to - p0)) / slope)
    lo, hi = FIRST_STEP_BOUNDS
    step = float(np.clip(step, lo * held.period, hi * held.period))
    to_period = held.period * PERIOD_REACH ** towards
    branch = follow_period(scene, held, param, to_period, first_step=step,
                           max_points=max_points, until_fold=until_fold, until_load=to,
                           until_return=True, progress=progress)
    result = SpatialContinuation(param, branch, _located(scene, branch, progress), 0.0)
    if check and result.bifurcations:
        result = replace(result, bifurcations=_checked(scene, result, step, progress))
    return replace(result, runtime_s=time.perf_counter() - t_wall)


def crossings(branch: SpatialBranch) -> list[tuple[int, str, complex, complex]]:
    """(k, kind, mu_k, mu_k+1) for each non-trivial multiplier (one of each conjugate pair)
    that crosses the unit circle between cycles k and k + 1, matched to its nearest at k.  The
    fold's own multiplier through +1, at a turn of the load, is left to `folds`."""
    turns = {j for k in folds(branch) for j in (k, k + 1)}
    out = []
    for k in range(len(branch.cycles) - 1):
        ma_all = _upper(branch.cycles[k])
        for mb in _upper(branch.cycles[k + 1]):
            if not ma_all:
                break
            ma = min(ma_all, key=lambda v: abs(v - mb))
            if (abs(ma) - 1.0) * (abs(mb) - 1.0) >= 0:
                continue
            mu = 0.5 * (ma + mb)
            if abs(np.angle(mu)) < FOLD_ARGUMENT and {k, k + 1} & turns:
                continue
            out.append((k, crossing_kind(mu), ma, mb))
    return out


def _upper(c: SpatialCycle) -> list:
    return [complex(v) for v in c.multipliers.nontrivial() if np.imag(v) >= -1e-12]


def _located(scene: Scene, branch: SpatialBranch, progress) -> list:
    """Every fold and multiplier crossing of the branch, located, in the branch's order."""
    found = []
    for order, k in enumerate(folds(branch)):
        fold = locate_period_fold(scene, branch, k, progress=progress)
        c = fold.cycle
        found.append((k, SpatialBifurcation(
            "fold", branch.param, fold.value, fold.period, fold.critical_multiplier,
            fold.located, fold.residual, (branch.values[k], branch.values[k + 1]), c,
            c.mirror_plane is not None, fold_order=order, load_turn=_load_turn(branch, k))))
    for k, kind, ma, mb in crossings(branch):
        found.append((k, _locate_crossing(scene, branch, k, kind, ma, mb, progress)))
    found = [(k, _with_parity(scene, b)) for k, b in found]
    for _, b in found:
        if progress:
            progress(f"orbits: {b.kind} at {branch.param} = {b.value:.8g}, period "
                     f"{b.period:.6g} s")
    return [b for _, b in sorted(found, key=lambda e: e[0])]


def _with_parity(scene: Scene, b: SpatialBifurcation) -> SpatialBifurcation:
    """``b`` with the `parity` of its critical multiplier's Floquet vector, where that is
    real and the cycle a symmetric swing."""
    m = b.cycle.multipliers
    if not b.symmetric or m is None or abs(np.imag(b.multiplier)) > 1e-9:
        return b
    j = int(np.argmin(np.abs(m.values - b.multiplier)))
    at = scene.with_values(**{f"loads.{b.param}": b.value})
    return replace(b, parity=float(np.real(reflection_parity(at, b.cycle, m.vectors[:, j]))))


def _load_turn(branch: SpatialBranch, k: int) -> str:
    """Whether the load is least or greatest at the fold between cycles k and k + 1: the
    sign of d2p/dT2 there, from dp/dT on either side."""
    a, b = branch.cycles[k], branch.cycles[k + 1]
    curvature = (b.load_slope - a.load_slope) * (b.period - a.period)
    return "minimum" if curvature > 0 else "maximum"


def _locate_crossing(scene: Scene, branch: SpatialBranch, k: int, kind: str, ma: complex,
                     mb: complex, progress) -> SpatialBifurcation:
    """Secant iterations in the period on |mu| - 1 between cycles k and k + 1, the multiplier
    at a trial period the one nearest the interpolation of ma and mb there."""
    a, b = branch.cycles[k], branch.cycles[k + 1]
    param, mirror = branch.param, a.mirror_plane
    evaluated = [a, b]

    def guess(T):
        return ma + (mb - ma) * (T - a.period) / (b.period - a.period)

    def modulus_at(T):
        c = nearest_at_period(scene, evaluated, param, T, mirror=mirror, progress=progress)
        return abs(_nearest(c, guess(T))) - 1.0, c

    found = secant_zero(modulus_at, (a.period, abs(ma) - 1.0, a), (b.period, abs(mb) - 1.0, b),
                        tol=LOCATE_TOL, iterations=LOCATE_ITERATIONS)
    c = found.point
    return SpatialBifurcation(kind, param, c.shooting.load, c.period, _nearest(c, guess(found.s)),
                              found.located, abs(found.g), (branch.values[k],
                                                            branch.values[k + 1]),
                              c, mirror is not None)


def _nearest(c: SpatialCycle, mu: complex) -> complex:
    return min(_upper(c), key=lambda v: abs(v - mu))


def _checked(scene: Scene, fine: SpatialContinuation, first_step: float,
             progress) -> list:
    """The bifurcations of ``fine`` with their error estimates: the branch followed again at
    3/4 of the nodes, and apart from that at 3/4 of the steps, from its first cycle (the same
    period steps, ended by the fine branch's rule: `_coarse_branch`), its bifurcations located,
    each fine one matched to its partner there (`_with_parts`), and the two changes
    over (4/3)^2 - 1 added (refined together, a space and a time error of opposite signs
    cancel: docs/orbits.md, "Limits").  Where the branch cannot be started at 3/4 of the
    nodes, the space part comes from 4/3 of the nodes instead."""
    from ..accuracy import REFINE

    def part(node_factor, step_factor):
        """(branch, its located bifurcations), or (None, why it failed)."""
        if progress:
            progress(f"orbits: the branch again at {node_factor:.3g} of the nodes and "
                     f"{step_factor:.3g} of the steps, for the error estimates")
        try:
            coarse = _coarse_branch(scene, fine, first_step, node_factor, step_factor,
                                    progress)
            return coarse, _located(scene, coarse, progress)
        except ConvergenceError as exc:
            return None, (f"the branch at {node_factor:.3g} of the nodes and "
                          f"{step_factor:.3g} of the steps failed ({exc})")

    parts = {"coarse_value": part(1.0 / REFINE, 1.0),
             "coarse_step_value": part(1.0, 1.0 / REFINE)}
    if parts["coarse_value"][0] is None:
        parts["finer_value"] = part(REFINE, 1.0)
    return [_with_parts(b, parts) for b in fine.bifurcations]


def _with_parts(b: SpatialBifurcation, parts: dict) -> SpatialBifurcation:
    """``b`` with the other discretisations' values and its error estimate (the space part
    from 3/4 of the nodes, or else from 4/3 of them, plus the time part), or why not.  Its
    partner on each is the bifurcation of the same `label` (a fold's order and turn) nearest
    in load."""
    from ..accuracy import refinement_part_from_finer, refinement_parts
    values, why = {}, []
    for key, (coarse, found) in parts.items():
        if coarse is None:
            why.append(found)
            continue
        same = [c for c in found if c.located and c.label == b.label]
        if not same:
            why.append(f"no {b.label} located on the branch for {key} ({coarse.stopped})")
            continue
        values[key] = min(same, key=lambda c: abs(c.value - b.value)).value
    space, step = refinement_parts(b.value, (values.get("coarse_value"),
                                             values.get("coarse_step_value")))
    if space is None:
        space = refinement_part_from_finer(b.value, values.get("finer_value"))
    if space is None or step is None:
        return replace(b, check="; ".join(why), error_estimate=None, **values)
    return replace(b, error_estimate=space + step, check="; ".join(why) or None, **values)


def _coarse_branch(scene: Scene, fine: SpatialContinuation, first_step: float,
                   node_factor: float, step_factor: float, progress) -> SpatialBranch:
    """``fine``'s branch on nodes and steps scaled by these factors, from its first cycle
    carried over to them and held at its period (`spatial._refined` with ``free_load``), and
    ended by the fine one's rule.  Past its last load when it reached it, back over the start
    when it returned there, one cycle past as many folds when it stopped at a fold, else
    (its period reach, its last point, a failure) `CHECK_PERIOD_MARGIN` past its last period:
    the period is the coordinate the two branches share (another grid moves the swing's folds
    by 2 % of the load, their periods by 1.3-1.5 %)."""
    c = fine.branch.cycles[0]
    here = scene.with_values(**{f"loads.{fine.param}": c.shooting.load})
    start = _refined(here, c, node_factor, False, progress, step_factor=step_factor,
                     free_load=fine.param)
    last = fine.branch.cycles[-1]
    towards = np.sign(last.period - c.period)
    to_period = c.period * PERIOD_REACH ** towards
    if fine.stopped not in ("reached", "returned", "fold"):
        to_period = last.period * (1.0 + CHECK_PERIOD_MARGIN) ** towards
    return follow_period(here, start, fine.param, to_period, first_step=first_step,
                         max_points=2 * len(fine.branch.cycles),
                         until_fold=len(folds(fine.branch)) if fine.stopped == "fold" else 0,
                         until_load=fine.branch.values[-1] if fine.stopped == "reached"
                         else None,
                         until_return=True, progress=progress)
