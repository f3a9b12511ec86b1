"""Where the beating ends when the load is lowered: the lower end of the bistable window.

Past the rest state's first loss of stability the rod beats, and the beating persists when the
load is lowered again below that point.  A time sweep (stages of a few periods, each at a lower
load, each started from the last) sees where the motion stops, but not why, and it is biased:
just below a fold of cycles the motion lingers near the ghost of the vanished cycle for a time
that grows as (p_fold - p)^(-1/2) periods, longer than any fixed stage.

Here the sweep only finds the way down.  The last stage that still beats is converged to its
cycle (shooting on the period map), and the cycle is continued down in the load until its
branch turns: a fold of cycles, located by Newton on dp/ds = 0 (`continuation`), with the
two-resolution error estimate.  Time runs from the cycle on either side of the fold say what the
rod does there: above it the cycle persists at the branch's frequency; below it the rod either
comes to rest (the fold ends the window) or moves on another motion, periodic or not, which
then carries the window further down.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field


from ..analysis import dominant_frequency
from ..errors import ConvergenceError, RodstabError, SceneError
from ..model import load
from ..onset.detect import MOVING_SPAN, mid_span_excursion
from ..scene import Scene
from .continuation import CycleBranch, continue_cycle, relocate, with_error_estimate
from .cycle import periodic_orbit
from .period_map import PeriodMap

#: the check runs sit this fraction of the load either side of the fold
CHECK_MARGIN = 0.005
#: and last this many periods of the cycle at the fold
CHECK_PERIODS = 60
MAX_STAGES = 40
#: resolution when neither the call nor the scene's [numerics] gives one: the boundary study's
#: time-domain numerics, at which a case takes 5 to 16 minutes (the error estimate says how far
#: it is from converged: 0.4-0.7 % at the paper's rod)
WINDOW_NODES, WINDOW_DT = 64, 0.01
#: the fold is located again when the branch's step there (period / steps) is further than
#: this fraction from the requested dt (the branch keeps its first cycle's steps per period)
DT_MATCH = 0.02
#: the fold's relocations start from the branch point this fraction of the load above it
RELOCATE_BACK = 0.01
#: a stage settled on a cycle when the cycle's frequency is the stage's to this fraction
SAME_CYCLE = 0.01


@dataclass(frozen=True)
class SweepStage:
    """One stage of the time sweep: the load, the mid-span x span over its last third (in L),
    whether it beats, and the dominant frequency of the mid-span shear (Hz; None at rest)."""

    value: float
    span: float
    moving: bool
    frequency_hz: float | None

    def to_dict(self) -> dict:
        return {"value": self.value, "span": self.span, "moving": self.moving,
                "frequency_hz": self.frequency_hz}


@dataclass(frozen=True)
class WindowEnd:
    """The fold of cycles where the beating branch reached by lowering the load ends.

    Attributes
    ----------
    param : str
        The load lowered.
    value, error_estimate : float, float or None
        The located fold of cycles, at the requested dt (period / steps within `DT_MATCH` of
        it), and its error estimate: ``error_space + error_time`` (None when the check was not
        run or a coarser fold was not found).
    error_space, error_time : float or None
        |fold - fold again at 3/4 of the nodes|, and at 4/3 of the step, each over
        (4/3)^2 - 1.  They are kept apart because their signs differ: one refinement of both
        at once can cancel them.
    frequency_hz : float
        The cycle's frequency at the fold.
    located : bool
        Whether |dp/ds| at the fold is below the location tolerance.
    start : float
        The load of the first converged cycle (the lowest sweep stage that closed).
    sweep : list of SweepStage
        The time sweep down to the first stage at rest.
    branch : CycleBranch
        The continued branch from ``start`` to one point past the fold.
    above, below : SweepStage or None
        Time runs at the requested dt from the cycle at the fold, `CHECK_MARGIN` above and
        below it.
    nodes, steps : int
        The fold's nodes and steps per period (dt = period / steps).
    fold : rodstab.orbit.continuation.Bifurcation
        The located fold, with the two branch points bracketing it (at ``steps``).
    """

    param: str
    value: float
    error_estimate: float | None
    error_space: float | None
    error_time: float | None
    frequency_hz: float
    located: bool
    start: float
    sweep: list
    branch: CycleBranch
    above: SweepStage | None
    below: SweepStage | None
    nodes: int
    steps: int
    runtime_s: float
    fold: object = field(default=None, repr=False, compare=False)

    @property
    def ends_at_rest(self) -> bool | None:
        """Whether the rod comes to rest just below the fold (None: not checked)."""
        return None if self.below is None else not self.below.moving

    def to_dict(self) -> dict:
        return {"param": self.param, "value": self.value, "error_estimate": self.error_estimate,
                "error_space": self.error_space, "error_time": self.error_time,
                "frequency_hz": self.frequency_hz, "located": self.located,
                "start": self.start, "ends_at_rest": self.ends_at_rest,
                "sweep": [s.to_dict() for s in self.sweep],
                "above": None if self.above is None else self.above.to_dict(),
                "below": None if self.below is None else self.below.to_dict(),
                "branch": self.branch.to_dict(),
                "numerics": {"nodes": self.nodes, "steps_per_period": self.steps},
                "runtime_s": self.runtime_s}


class NoWindowEnd(RodstabError):
    """The sweep or the branch did not reach a fold of cycles (the message says which)."""


def window_end(scene: Scene, param: str = "follower_density", *, nodes: int | None = None,
               dt: float | None = None, stage: float = 0.05, stage_time: float = 20.0,
               check: bool = True, run_checks: bool = True, max_points: int = 30,
               progress=None) -> WindowEnd:
    """Locate the fold of cycles that ends the beating when the load is lowered.

    Parameters
    ----------
    scene : Scene
        A scene that beats at its own load from its initial perturbation.
    param : {"follower_density", "tip_follower"}
        The load lowered.
    nodes, dt : int, float, optional
        Default: the scene's numerics, else `WINDOW_NODES` and `WINDOW_DT`.  The resolution
        of the sweep, of the branch (whose steps per period are those of its
        first cycle, period / dt) and of the fold, located again at round(period / dt) steps
        when the branch's step has drifted from dt by more than `DT_MATCH`.
    stage : float
        Each sweep stage lowers the load by this fraction of the scene's load.
    stage_time : float
        Seconds per stage (the first stage runs twice as long, from the perturbation).
    check : bool
        Locate the fold again at 3/4 of the nodes, and apart from that at 4/3 of the step, for
        its error estimate (the sum of the two parts).
    run_checks : bool
        Run the time runs either side of the fold (`CHECK_PERIODS` periods each).
    max_points : int
        Branch points allowed before the fold.

    Raises
    ------
    NoWindowEnd
        When the scene does not beat, no stage closes to a cycle, or the branch does not fold
        within ``max_points``.
    """
    t_wall = time.perf_counter()
    nodes = nodes or scene.numerics.nodes or WINDOW_NODES
    dt = dt or scene.numerics.dt or WINDOW_DT
    load(param)  # a registered load, or a SceneError naming them
    key = f"loads.{param}"
    p0 = float(getattr(scene.loads, param))
    if not p0 > 0:
        raise SceneError(key, f"= {p0:g}; the window end is sought below a beating load > 0")
    if not 0 < stage < 1:
        raise SceneError("stage", f"= {stage:g}; give a fraction of the load in (0, 1)")
    sweep, states = _time_sweep(scene, key, p0, nodes, dt, stage, stage_time, progress)
    start_scene, guess = _first_cycle(scene, key, sweep, states, nodes, dt, progress)
    p_start = float(getattr(start_scene.loads, param))
    # the fold lies above the first stage at rest; the branch may go below it only past a fold
    floor = next((s.value for s in sweep if not s.moving), 0.0)
    # the branch keeps the first cycle's steps per period: its dt is that cycle's period / steps
    branch = continue_cycle(start_scene, param, 0.5 * floor, nodes=nodes,
                            dt=guess[2] / guess[0].steps, guess=guess,
                            first_step=0.25 * stage * p0, max_points=max_points,
                            families=("in-plane",), check=False, until_fold=True,
                            progress=progress)
    folds = [b for b in branch.bifurcations if b.kind == "fold"]
    if branch.stopped != "fold" or not folds:
        raise NoWindowEnd(f"the cycle branch from {param} = {p_start:g} did not fold within "
                          f"{len(branch.points)} points (it stopped: {branch.stopped})")
    back = _back_from(branch, folds[0])
    fold, steps = _at_requested_step(scene, param, folds[0], back, nodes, branch.steps, dt,
                                     progress)
    if check:
        fold = with_error_estimate(scene, param, fold, nodes=nodes, steps=steps, start=back,
                                   start_steps=branch.steps, progress=progress)
    above = below = None
    if run_checks:
        above, below = _either_side(scene, key, fold, nodes, steps, dt, progress)
    return WindowEnd(param, float(fold.value), fold.error_estimate, *fold.error_parts,
                     float(fold.frequency_hz), bool(fold.located), p_start, sweep, branch, above,
                     below, nodes, steps, time.perf_counter() - t_wall, fold)


def _back_from(branch: CycleBranch, fold):
    """The branch point at least `RELOCATE_BACK` of the load above the fold (before its turn),
    or the first point: the start of the fold's relocations, far enough back that another
    discretisation still has its cycle there."""
    k = next(i for i, pt in enumerate(branch.points) if pt is fold.bracket[0])
    before = branch.points[:k + 1]
    far = [pt for pt in before if abs(pt.value - fold.value) >= RELOCATE_BACK * abs(fold.value)]
    return far[-1] if far else before[0]


def _at_requested_step(scene, param, fold, back, nodes, steps, dt, progress):
    """The fold, located again at round(period / dt) steps when the branch's step at the fold
    is off dt by more than `DT_MATCH`; (fold, its steps per period)."""
    period = 1.0 / fold.frequency_hz
    if abs(period / steps - dt) <= DT_MATCH * dt:
        return fold, steps
    k = int(round(period / dt))
    again = relocate(scene, param, fold, from_nodes=nodes, from_steps=steps, nodes=nodes,
                     steps=k, start=back, progress=progress)
    if again is None:
        raise NoWindowEnd(f"the fold at {fold.value:.6g} (dt {period / steps:.4g} s) was not "
                          f"found again at dt {period / k:.4g} s")
    return again, k


def _judge(traj, value: float, length: float) -> SweepStage:
    """A run's end: the mid-span x span (in L) over its last third, and the dominant frequency
    of the mid-span shear over its last half (None at rest, or when under two periods fit)."""
    half = max(3, traj.t.size // 2)
    span = mid_span_excursion(traj, length)
    moving = span > MOVING_SPAN
    freq = (dominant_frequency(traj.t[-half:], traj.records["shear_midspan"][-half:])
            if moving else None)
    return SweepStage(float(value), span, bool(moving), freq)


def _run(scene: Scene, key: str, value: float, nodes: int, dt: float, t_end: float, initial):
    from ..sim import RecordSpec
    from ..sim.integrator import simulate
    spec = RecordSpec(every=max(1, int(round(0.02 / dt))), positions_at=(0.5 * scene.rod.length,),
                      closure=False)
    return simulate(scene.with_values(**{key: float(value)}), nodes=nodes, dt=dt, t_end=t_end,
                    record=spec, initial=initial, planar=True)


def _time_sweep(scene, key, p0, nodes, dt, stage, stage_time, progress):
    """Stages at p0 (from the perturbation), p0 (1 - stage), ... down to the first at rest;
    (stages, the final state of each moving stage)."""
    sweep, states, state = [], [], None
    for k in range(MAX_STAGES):
        value = p0 * (1.0 - k * stage)
        if value <= 0:
            break
        try:
            traj = _run(scene, key, value, nodes, dt, (2.0 if k == 0 else 1.0) * stage_time,
                        state)
        except ConvergenceError as exc:
            raise NoWindowEnd(f"the time sweep failed at {key} = {value:g} ({exc})") from None
        s = _judge(traj, value, scene.rod.length)
        sweep.append(s)
        if progress:
            progress(f"window: sweep at {value:.6g}, span {s.span:.3f} L, "
                     + (("beats" + (f" at {s.frequency_hz:.4g} Hz" if s.frequency_hz else ""))
                        if s.moving else "at rest"))
        if not s.moving:
            break
        states.append(traj.state)
        state = traj.state
    if not sweep[0].moving:
        raise NoWindowEnd(f"the scene does not beat at its own load ({key} = {p0:g}); start "
                          "from a load past its first loss of stability")
    if sweep[-1].moving:
        raise NoWindowEnd(f"the time sweep still beats at {key} = {sweep[-1].value:g} after "
                          f"{len(sweep)} stages")
    return sweep, states


def _first_cycle(scene, key, sweep, states, nodes, dt, progress):
    """The lowest moving stage that had settled on a cycle: its final state closes to a stable
    cycle at the stage's own frequency (to `SAME_CYCLE`).  A stage just below a fold of cycles
    moves on the ghost of the lost cycle, or irregularly, and does not qualify.
    Returns (its scene, the orbit guess)."""
    for s, state in reversed(list(zip(sweep, states))):
        if not s.frequency_hz:
            continue
        sc = scene.with_values(**{key: s.value})
        period = 1.0 / s.frequency_hz
        pmap = PeriodMap(sc, nodes, int(round(period / dt)))
        guess = (pmap, pmap.start(state, period), period)
        try:
            orbit = periodic_orbit(sc, nodes=nodes, dt=dt, check=False, families=("in-plane",),
                                   guess=guess)
        except ConvergenceError:
            orbit = None
        if (orbit is not None and orbit.stable
                and abs(orbit.frequency_hz - s.frequency_hz) < SAME_CYCLE * s.frequency_hz):
            fine = orbit.fine
            return sc, (PeriodMap(sc, fine.nodes, fine.steps), fine.shooting.state, fine.period)
        if progress:
            progress(f"window: the stage at {s.value:.6g} had not settled on a stable cycle")
    raise NoWindowEnd("no moving stage of the time sweep settled on a stable cycle (the motion "
                      "may be quasi-periodic or irregular)")


def _either_side(scene, key, fold, nodes, steps, dt, progress):
    """Time runs at the requested dt from the fold's nearer bracketing cycle, `CHECK_MARGIN`
    above and below the fold, for `CHECK_PERIODS` periods."""
    nearest = min(fold.bracket, key=lambda pt: abs(pt.value - fold.value))
    pmap = PeriodMap(scene.with_values(**{key: nearest.value}), nodes, steps)
    y = pmap.unpack(nearest.state[:pmap.size])[0]
    out = []
    for sign in (1.0, -1.0):
        value = fold.value * (1.0 + sign * CHECK_MARGIN)
        traj = _run(scene, key, value, nodes, dt, CHECK_PERIODS * nearest.period, y)
        out.append(_judge(traj, value, scene.rod.length))
        if progress:
            s = out[-1]
            progress(f"window: {CHECK_PERIODS} periods at {value:.6g}: "
                     + (f"beats at {s.frequency_hz or float('nan'):.4g} Hz" if s.moving
                        else "at rest"))
    return tuple(out)
