"""Cycles of the rod out of its plane: swings about the chord and cycles that come back turned.

A rod held at both ends on the e3 axis with an isotropic section is unchanged by a turn about
its chord.  Past the planar state's out-of-plane drift it swirls about the chord (a steady
state of the turning frame, `rodstab.stability.whirl`); where that swirl is unstable it can
swing back and forth about the chord, a cycle of the full 3D rod, or swirl with a periodic
modulation, a cycle that comes back turned by a drift angle (a relative periodic orbit).  Both
are fixed points of the 3D period map up to a turn, R(-a) P(x, T) = x, and `shooting.shoot`
converges them with the drift a as an unknown (a = 0 for a swing).

Their stability is the spectrum of R(-a) M (M the 3D monodromy) on every component: two
multipliers are 1 by symmetry (the phase and the turn), and how close they come out measures the
accuracy of the tangent.  The error of every number is estimated from the same cycle at 3/4 of
the nodes and 4/3 of the step, as for planar cycles (`rodstab.orbit.cycle`).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

import numpy as np

from ..errors import ConvergenceError, SceneError
from ..model import end, load
from ..scene import Scene
from . import floquet
from ..sim.discrete import K
from .cycle import (ASYMPTOTIC_KEY, CHECK_FAILURE, NoCycle, OrbitReport,
                    refinement_ladder, resample)
from .period_map import ChordMirror, ChordTurn, PeriodMap, require_orbit_scene, turned
from .shooting import MAX_NEWTON, ShootingResult, period_tangent, return_time, shoot

#: a drift guess below this (rad per period) starts the shooting as a plain cycle (with the
#: first return refining the period): a swing's drift is zero
SWING_DRIFT = 0.05
#: periods of a finer grid's map that pull a resampled stable cycle onto that grid's, when
#: neither the load nor the period held gives shooting a start (`_refined_at_load`)
RELAX_PERIODS = 60
#: a cycle whose reflection half a period later matches it to this (rad, and relative in its
#: distance from the chord) is a symmetric swing (`SpatialCycle.mirror_plane`)
MIRROR_TOL = 1e-6


@dataclass(frozen=True)
class SpatialCycle:
    """One converged non-planar cycle at one discretisation.

    Attributes
    ----------
    nodes, steps : int
        Grid points and steps per period.
    shooting : ShootingResult
        With ``drift`` the turn about the chord over one period (rad).
    shapes : ndarray, shape (steps + 1, N + 1, 3)
        Centrelines over the period (m).
    multipliers : floquet.Multipliers or None
        Of R(-drift) M on every component (family ``"spatial"``).
    multiplier_nodes : int, optional
        The grid the multipliers were computed on, when not this cycle's own.
    load_slope : float, optional
        dp/dT along the branch of held period (shot with ``free_load``; its load is
        ``shooting.load``); zero at a fold of cycles in the load.
    period_tangent : (ndarray, float, float), optional
        (dx/dT, dp/dT, d drift/dT) there (`shooting.period_tangent`).
    """

    nodes: int
    steps: int
    shooting: ShootingResult
    shapes: np.ndarray = field(repr=False)
    multipliers: floquet.Multipliers | None = field(repr=False, default=None)
    multiplier_nodes: int | None = None
    load_slope: float | None = None
    period_tangent: tuple | None = field(repr=False, default=None)

    @property
    def period(self) -> float:
        return self.shooting.period

    @property
    def drift(self) -> float:
        return self.shooting.drift

    def mid_span(self) -> np.ndarray:
        """The mid-span node's position over the period, (steps + 1, 3)."""
        return self.shapes[:, self.shapes.shape[1] // 2]

    def azimuth(self) -> np.ndarray:
        """The mid-span's angle about the chord over the period (rad, continuous)."""
        p = self.mid_span()
        return np.unwrap(np.arctan2(p[:, 1], p[:, 0]))

    @property
    def swing(self) -> float:
        """Peak-to-peak of the mid-span's azimuth about its drift over one period (rad)."""
        az = self.azimuth()
        trend = self.drift * np.linspace(0.0, 1.0, az.size)
        return float(np.ptp(az - trend))

    @property
    def mirror_plane(self) -> float | None:
        """The azimuth of the plane through the chord in which the cycle, half a period later,
        is its own reflection (the mid-span's azimuth about it changes sign, its distance from
        the chord repeats, to `MIRROR_TOL`), or None: a swing has one, a modulated swirl not."""
        if self.steps % 2 or abs(self.drift) > MIRROR_TOL:
            return None
        az, half = self.azimuth(), self.steps // 2
        plane = 0.5 * (az.max() + az.min())
        r = np.hypot(*self.mid_span()[:, :2].T)
        r_scale = max(float(np.max(r)), 1e-300)
        if (np.max(np.abs(az[half:] + az[:half + 1] - 2 * plane)) > MIRROR_TOL
                or np.max(np.abs(r[half:] - r[:half + 1])) > MIRROR_TOL * r_scale):
            return None
        return float(plane)

    @property
    def radius(self) -> tuple[float, float]:
        """Least and greatest distance of the mid-span from the chord over the period (m)."""
        r = np.hypot(*self.mid_span()[:, :2].T)
        return float(r.min()), float(r.max())

    def node_speed(self) -> np.ndarray:
        """Root-mean-square speed of the nodes over each step of the period (m/s), from the
        centrelines at the step's two ends; shape (steps,)."""
        step = np.diff(self.shapes, axis=0)
        return np.sqrt(np.mean(np.sum(step ** 2, axis=2), axis=1)) * self.steps / self.period

    @property
    def pause(self) -> float:
        """The slowest `node_speed` over the period as a fraction of the fastest.  It tends to
        0 on a branch whose period grows because its cycles linger near a rest state, on their
        way to an orbit through it (homoclinic or heteroclinic); a swirl turning steadily
        never pauses."""
        v = self.node_speed()
        return float(v.min() / max(float(v.max()), 1e-300))


@dataclass(frozen=True)
class SpatialOrbit(OrbitReport):
    """A non-planar cycle with its stability and error estimates (`spatial_orbit`).

    Attributes
    ----------
    scene : Scene
    fine, coarse : SpatialCycle
        The reported cycle and the one of the error estimate (None when not checked).
    errors : dict
        Absolute estimates of ``period``, ``frequency_hz``, ``drift``, ``swing`` and of each
        multiplier (``multipliers``, the same order).
    settle : dict
        The run the cycle was found from.
    runtime_s : float
    levels : list of (nodes, steps, frequency_hz, drift)
        The refinement ladder, coarsest first.
    rtol : float
        Relative tolerance of the frequency.
    """

    scene: Scene
    fine: SpatialCycle
    coarse: SpatialCycle | None
    errors: dict
    settle: dict
    runtime_s: float
    levels: list = field(default_factory=list)
    rtol: float = 1e-2

    @property
    def drift(self) -> float:
        return self.fine.drift

    @property
    def kind(self) -> str:
        """``"swing"`` (no net turn per period, within its error) or ``"modulated swirl"``."""
        err = self.errors.get("drift", 0.0) or 0.0
        return "swing" if abs(self.drift) <= max(3.0 * err, 1e-6) else "modulated swirl"

    @property
    def multipliers(self) -> list:
        """(value, ``"spatial"``) pairs, largest modulus first."""
        return [(v, "spatial") for v in self.fine.multipliers.values]

    @property
    def trivial(self) -> tuple:
        return self.fine.multipliers.trivial

    def to_dict(self) -> dict:
        """The `orbit` command's JSON with ``--spatial`` (docs/commands.md)."""
        rmin, rmax = self.fine.radius
        return {**self._report(), "kind": self.kind, "drift": self.drift,
                "swing": self.fine.swing, "radius_min": rmin, "radius_max": rmax,
                "settled_from": self.settle.get("settle_from"),
                "numerics": {"nodes": self.fine.nodes, "steps_per_period": self.fine.steps,
                             "dt": self.period / self.fine.steps,
                             "coarse": None if self.coarse is None else
                             {"nodes": self.coarse.nodes, "steps_per_period": self.coarse.steps},
                             "multipliers_nodes": self.fine.multiplier_nodes,
                             "levels": [{"nodes": n, "steps_per_period": k, "frequency_hz": f,
                                         "drift": a} for n, k, f, a in self.levels]}}


def require_turning_scene(scene: Scene) -> None:
    """Reject scenes without the turn about the chord, naming the key."""
    require_orbit_scene(scene)
    right = end(scene.ends.right)
    if not right.held or right.orientation == "axis":
        raise SceneError("ends.right", f"= {scene.ends.right!r}: a cycle about the chord needs "
                                       "both ends on it, free to turn about it together "
                                       "(a hinge holds the turn); allowed: clamped, pinned")
    if scene.rod.EI1 != scene.rod.EI2:
        raise SceneError("rod.I2", f"= {scene.rod.I2:g}: a turn about the chord needs an "
                                   f"isotropic section; allowed: I2 = I1 = {scene.rod.I1:g}")


def converge_spatial_cycle(scene: Scene, nodes: int, steps: int, x0: np.ndarray,
                           period0: float, drift0: float = 0.0, *, multipliers: bool = True,
                           relax: int = 2, free_load: str | None = None,
                           mirror: float | None = None, max_newton: int = MAX_NEWTON,
                           from_run: bool = False, progress=None) -> SpatialCycle:
    """Shoot a non-planar cycle from a guess (scaled state of a 3D `PeriodMap` with these
    nodes and steps) and, with ``multipliers``, its leading Floquet multipliers; ``relax``
    periods first pull the guess onto the cycle (the rates a self-starting step gives a run's
    last state are off by O(1) of theirs).  With ``free_load`` (a load's name) the period is
    held at period0 and that load is solved for, from the scene's value.  With ``mirror`` (an
    azimuth, rad; even ``steps``) the cycle is a swing symmetric in the plane through the chord
    there (`SpatialCycle.mirror_plane`), shot on half its period (`ChordMirror`); its
    multipliers are still those of the whole period on every component.  ``from_run`` says
    x0 is a time run's state (a failure then says what the run may have reached)."""
    pmap = PeriodMap(scene, nodes, steps, planar=False)
    turn = ChordTurn(pmap)
    x = np.asarray(x0, float)
    for _ in range(relax):
        x = pmap.advance(x, period0)
    if abs(drift0) < SWING_DRIFT and free_load is None:
        period0 = return_time(pmap, x, period0) or period0
    if mirror is None:
        if free_load is not None:
            pmap.set_param(free_load, float(getattr(scene.loads, free_load)))
        result = shoot(pmap, x, period0, turn=turn, drift0=drift0,
                       free_load=free_load is not None, max_newton=max_newton,
                       from_run=from_run, progress=progress)
        tangent = None if free_load is None else period_tangent(pmap, result, turn)
    else:
        result, tangent = _shoot_symmetric(scene, nodes, steps, x, period0, mirror, free_load,
                                           max_newton, from_run, progress)
        if free_load is not None:
            pmap.set_param(free_load, result.load)
    pmap.advance(result.state, result.period, linearise=True, keep_path=True)
    shapes = _centrelines(pmap, pmap.path)
    mults = _multipliers(pmap, turn, result) if multipliers else None
    return SpatialCycle(nodes, steps, result, shapes, mults,
                        load_slope=None if tangent is None else tangent[1],
                        period_tangent=tangent)


def symmetric_form(scene: Scene, cycle: SpatialCycle, multipliers: bool = True) -> SpatialCycle:
    """A swing on an odd number of steps shot again on one more: its reflection half a period
    later is then on the grid (`SpatialCycle.mirror_plane`), and the cycles started from it
    are shot on half the period with it.  Any other cycle as it is."""
    if cycle.mirror_plane is not None or abs(cycle.drift) > SWING_DRIFT or cycle.steps % 2 == 0:
        return cycle
    even = converge_spatial_cycle(scene, cycle.nodes, cycle.steps + 1, cycle.shooting.state,
                                  cycle.period, relax=0, multipliers=multipliers)
    return even if even.mirror_plane is not None else cycle


def reflection_parity(scene: Scene, cycle: SpatialCycle, vector: np.ndarray) -> complex:
    """How a Floquet vector of a symmetric swing behaves under its half-period symmetry.

    The swing is its own reflection half a period later, S P(x, T/2) = x (`mirror_plane`), so
    its monodromy is (S dP(T/2))^2 and each multiplier mu = nu^2 for an eigenvalue nu of
    S dP(T/2) with the same vector.  Returned is nu, the Rayleigh quotient
    v^H S dP(T/2) v / v^H v (``vector`` in the scaled state of ``cycle``'s period map, the
    scene at the cycle's load).  For a real mu near +1: nu near +1 says the mode keeps the
    symmetry (a fold of symmetric swings); nu near -1 that it breaks it (a symmetry-breaking
    pitchfork of cycles: the cycles born there no longer come back reflected half a period
    on, and drift about the chord).  The phase's trivial vector has nu = +1 and the turn's
    nu = -1 (a turn reflected is the opposite turn).

    Raises
    ------
    ValueError
        When the cycle has no mirror plane.
    """
    plane = cycle.mirror_plane
    if plane is None:
        raise ValueError("the cycle has no mirror plane: it is not a symmetric swing")
    half = PeriodMap(scene, cycle.nodes, cycle.steps // 2, planar=False)
    half.advance(cycle.shooting.state, 0.5 * cycle.period, linearise=True)
    mirror = ChordMirror(half, plane)
    v = np.asarray(vector)
    image = mirror.apply(half.tangent(v.real)) + 1j * mirror.apply(half.tangent(v.imag))
    return complex(np.vdot(v, image) / np.vdot(v, v))


def _shoot_symmetric(scene: Scene, nodes: int, steps: int, x: np.ndarray, period: float,
                     azimuth: float, free_load: str | None, max_newton: int, from_run: bool,
                     progress):
    """Shoot S P(x, T/2) = x (S the reflection) on the half-period map; the result and the
    period tangent are stated for the whole period (T twice the half map's, dp/dT half its)."""
    if steps % 2:
        raise ValueError(f"a symmetric swing needs an even number of steps, not {steps}")
    half = PeriodMap(scene, nodes, steps // 2, planar=False)
    mirror = ChordMirror(half, azimuth)
    if free_load is not None:
        half.set_param(free_load, float(getattr(scene.loads, free_load)))
    result = shoot(half, x, 0.5 * period, free_load=free_load is not None,
                   symmetry=mirror.apply, max_newton=max_newton, from_run=from_run,
                   progress=progress)
    tangent = None
    if free_load is not None:
        dx, dp, _ = period_tangent(half, result, symmetry=mirror.apply)
        tangent = (0.5 * dx, 0.5 * dp, 0.0)
    return replace(result, period=2.0 * result.period), tangent


def _multipliers(pmap: PeriodMap, turn: ChordTurn, result: ShootingResult):
    """Leading multipliers of R(-drift) M along the last linearised period; the phase's
    direction is the central difference about the start (the step before it is the period's
    last but one, turned back by the drift) and the turn's its generator, both on the nodal
    unknowns (the rates' part of the phase is not known)."""
    a = result.drift
    path = pmap.path
    phase = ((path[1] - turned(path[-2], -a))[:, pmap.comps] / pmap.y_scale).ravel()
    apply = lambda v: turn.apply(pmap.tangent(v), -a)
    return floquet.leading_multipliers(apply, pmap.size, "spatial", floquet.LEADING + 2,
                                       [phase, turn.generator(result.state)[:phase.size]])


def _centrelines(pmap: PeriodMap, path) -> np.ndarray:
    from ..sim.kinematics import reconstruct
    st = pmap.stepper
    return np.asarray([reconstruct(st.op.averages(y)[0][:, K], st.op.h, st.frame0, st.r0)[1]
                       for y in path])


def spatial_orbit(scene: Scene, *, nodes: int = 32, dt: float = 0.01,
                  settle_time: float | None = None, rtol: float | None = None,
                  settle_from: dict | None = None, check: bool = True,
                  progress=None) -> SpatialOrbit:
    """Converge the non-planar cycle a scene's 3D run settles on, with its multipliers and
    error estimates.

    The run settles at (nodes, dt); the cycle it reaches is then refined by 4/3 in nodes and
    steps until its frequency converges to rtol in the asymptotic range
    (`rodstab.orbit.cycle.refinement_ladder`), and the finest level is reported.  The
    multipliers come from the first two levels, their change scaled by the same tail (the 3D
    tangent's Arnoldi costs more than the ladder at the finest levels).

    Parameters
    ----------
    scene : Scene
        Both ends on the chord, an isotropic section; its perturbation should reach out of the
        plane (``perturbation.plane = "both"``).
    nodes, dt : int, float
        The resolution of the settling run and of the ladder's second level (its first is 3/4
        of the nodes and 4/3 of dt).
    settle_time : float, optional
        Length of the settling run (s); default the scene's ``numerics.t_end``.
    rtol : float, optional
        Relative tolerance of the frequency (default 1e-2, as `simulate`).
    settle_from : dict, optional
        Scene values by dotted key, such as ``{"loads.follower_density": 9.0}``: the settling
        run first runs ``settle_time`` with these values, then ``settle_time`` more from its
        last state with the scene's own.  Where cycles coexist, this picks the one reached
        from that side (on 32 nodes at 11.5 N/m: the modulated swirl from the swirl at 9 N/m,
        where the scene's disturbance ends on the swing).
    check : bool
        Refine and estimate the errors; False: the cycle at (nodes, dt) alone, no estimate.
    progress : callable, optional
        Receives one line per stage.

    Raises
    ------
    NoCycle
        When the settling run ends at rest or in a steady swirl (no cycle in the turning
        frame), or stays in its plane.
    ConvergenceError
        When shooting fails (with the Newton residual history in the message).
    """
    from ..accuracy import SIM_RTOL
    t_wall = time.perf_counter()
    require_turning_scene(scene)
    rtol = rtol or scene.numerics.rtol or SIM_RTOL
    pmap, x0, period0, drift0, settle = _settle(scene, nodes, dt,
                                                settle_time or scene.numerics.t_end, progress,
                                                settle_from)
    first = symmetric_form(scene, converge_spatial_cycle(scene, nodes, pmap.steps, x0, period0,
                                                         drift0, multipliers=not check,
                                                         from_run=True, progress=progress),
                           multipliers=not check)
    if not check:
        return SpatialOrbit(scene, first, None, {}, settle, time.perf_counter() - t_wall,
                            rtol=rtol)
    refine = lambda c, factor, mult=False: _refined_at_load(scene, c, factor, mult, progress)
    levels, tail, asymptotic, failure = refinement_ladder(first, refine,
                                                          lambda c: 1.0 / c.period, rtol)
    if len(levels) == 1:
        fine = refine(first, 1.0, True)
        return SpatialOrbit(scene, fine, None, {CHECK_FAILURE: failure}, settle,
                            time.perf_counter() - t_wall, rtol=rtol)
    with_mult = [refine(c, 1.0, True) for c in levels[:2]]
    errors = _errors(levels[-1], levels[-2], tail, with_mult[1], with_mult[0])
    errors[ASYMPTOTIC_KEY] = asymptotic
    if failure:
        errors[CHECK_FAILURE] = failure
    fine = replace(levels[-1], multipliers=with_mult[1].multipliers,
                   multiplier_nodes=with_mult[1].nodes)
    return SpatialOrbit(scene, fine, levels[-2], errors, settle, time.perf_counter() - t_wall,
                        [(c.nodes, c.steps, 1.0 / c.period, c.drift) for c in levels], rtol)


def _refined(scene: Scene, cycle: SpatialCycle, factor: float, multipliers: bool,
             progress, step_factor: float | None = None,
             free_load: str | None = None) -> SpatialCycle:
    """The same cycle with nodes scaled by ``factor`` and steps by ``step_factor`` (default
    the same), started from it (the scene at its load); a symmetric swing on an even number of
    steps, shot on half its period.

    With ``free_load`` (a load's name) the cycle is held at its period, that load the unknown.
    Held at its load, a resampled cycle is often no start: another grid moves a branch along
    the load by as much as its width.  The modulated swirl at 11.7 N/m on 32 nodes, resampled
    to 24 nodes, is still 0.59 of the state from closing after 30 periods at that load; held
    at its period it converges in 6 corrections, at 11.937 N/m.  From 32 to 57 nodes at
    11.35 N/m: no convergence at the load, 5 corrections at the period."""
    mirror = cycle.mirror_plane
    step_factor = factor if step_factor is None else step_factor
    n, k = int(round(cycle.nodes * factor)), int(round(cycle.steps * step_factor))
    k += k % 2 if mirror is not None else 0
    x, relax = cycle.shooting.state, 0
    if n != cycle.nodes:
        if progress:
            progress(f"orbit: {n} nodes, {k} steps per period")
        x = resample(PeriodMap(scene, cycle.nodes, cycle.steps, planar=False), x,
                     PeriodMap(scene, n, k, planar=False))
        # relaxing periods at a held load pull the guess onto the cycle; at a held period
        # they would run at the wrong load for this grid
        relax = 2 if free_load is None else 0
    return converge_spatial_cycle(scene, n, k, x, cycle.period, cycle.drift, relax=relax,
                                  multipliers=multipliers, mirror=mirror, free_load=free_load,
                                  progress=progress)


def _refined_at_load(scene: Scene, cycle: SpatialCycle, factor: float, multipliers: bool,
                     progress) -> SpatialCycle:
    """`_refined` at the scene's load; where that fails, two other starts on the new grid.

    Another grid can move a branch along the load by a good part of its width: on 32 nodes
    the modulated swirl at 11.4 N/m, resampled to 43 nodes, is 0.31 of the state from closing
    after 12 corrections at that load.  Then:

    * the resampled cycle held at its period, where it converges at another load (the new
      grid's), and followed back along the load to the scene's;
    * else `RELAX_PERIODS` periods of the new grid's map from the resampled cycle at the
      scene's load, which a stable cycle's neighbourhood contracts onto it (the 43-node
      modulated swirl at 11.4 N/m: the held period, 1.558 s, lies near its birth, where the
      period hardly moves with the load and the held-period Newton wanders off to 3 N/m).
    """
    try:
        return _refined(scene, cycle, factor, multipliers, progress)
    except ConvergenceError as at_load:
        if factor == 1.0:
            raise
        failures = [f"at the load: {at_load}"]
    param = scene_load_param(scene)
    target = float(getattr(scene.loads, param))
    try:
        held = _refined(scene, cycle, factor, False, progress, free_load=param)
        if progress:
            progress(f"orbit: held at its period the cycle is at {param} = "
                     f"{held.shooting.load:.6g}; followed back to {target:.6g}")
        there = scene.with_values(**{f"loads.{param}": held.shooting.load})
        branch = follow_spatial_cycle(there, held, param, [target], multipliers=multipliers,
                                      progress=progress)
        if branch.cycles and _same_motion(branch.cycles[0], cycle):
            return branch.cycles[0]
        why = "another motion" if branch.cycles else branch.stopped
        failures.append(f"held at its period, at {param} = {held.shooting.load:.6g}, and "
                        f"followed back: {why}")
    except ConvergenceError as exc:
        failures.append(f"held at its period: {exc}")
    if progress:
        progress(f"orbit: {RELAX_PERIODS} periods of the finer map from the resampled cycle")
    try:
        relaxed = _relaxed(scene, cycle, factor, multipliers, progress)
        if _same_motion(relaxed, cycle):
            return relaxed
        failures.append(f"after {RELAX_PERIODS} periods the map had reached another motion "
                        f"(period {relaxed.period:.5g} s, swing {relaxed.swing:.3g} rad, "
                        f"against {cycle.period:.5g} s, {cycle.swing:.3g} rad)")
    except ConvergenceError as exc:
        failures.append(f"after {RELAX_PERIODS} periods: {exc}")
    raise ConvergenceError("; ".join(failures))


def _relaxed(scene: Scene, cycle: SpatialCycle, factor: float, multipliers: bool,
             progress) -> SpatialCycle:
    """The cycle resampled to ``factor`` times the nodes and steps, run for `RELAX_PERIODS`
    periods of the finer map at the scene's load, and shot from there with the period and
    drift of its last 10 periods (the mid-span's azimuth about its trend, as `_settle` reads
    a run): the finer grid's period can differ by 4 % (the modulated swirl at 11.4 N/m:
    1.558 s on 32 nodes, 1.620 s on 43), more than shooting corrects from the coarser one."""
    n, k = int(round(cycle.nodes * factor)), int(round(cycle.steps * factor))
    pmap = PeriodMap(scene, n, k, planar=False)
    x = resample(PeriodMap(scene, cycle.nodes, cycle.steps, planar=False), cycle.shooting.state,
                 pmap)
    tail, mids = 10, []
    for i in range(RELAX_PERIODS):
        x = pmap.advance(x, cycle.period, keep_path=i >= RELAX_PERIODS - tail)
        if i >= RELAX_PERIODS - tail:
            mids.append(_centrelines(pmap, pmap.path)[:-1, n // 2])
    p = np.concatenate(mids)
    rate, freq, _ = _azimuth_cycle(np.arange(p.shape[0]) * cycle.period / k, p)
    if freq is None:
        raise ConvergenceError(f"after {RELAX_PERIODS} periods of the finer map the motion has "
                               "no cycle in the turning frame")
    period = 1.0 / freq
    steps = max(2, int(round(period / (cycle.period / k))))
    # the scaled state does not depend on the steps per period: it starts the new map as is
    return converge_spatial_cycle(scene, n, steps, x, period, rate * period, relax=0,
                                  multipliers=multipliers, progress=progress)


def _same_motion(a: SpatialCycle, b: SpatialCycle) -> bool:
    """Whether two grids' cycles are one motion: periods within 25 %, the azimuth's swing
    within a factor of 2 (a steady swirl, which any period closes, has none)."""
    return abs(a.period / b.period - 1.0) < 0.25 and 0.5 * b.swing < a.swing < 2.0 * b.swing


def scene_load_param(scene: Scene) -> str:
    """The load a cycle is followed in: the tip follower load when it is the only one, else
    the follower density."""
    return ("tip_follower" if scene.loads.tip_follower and not scene.loads.follower_density
            else "follower_density")


def _errors(fine: SpatialCycle, coarse: SpatialCycle, tail: float, mult_fine: SpatialCycle,
            mult_coarse: SpatialCycle) -> dict:
    """|fine - coarse| tail for each number; each multiplier against the nearest one of the
    coarser level that has them."""
    cm = mult_coarse.multipliers.values
    return {"period": abs(fine.period - coarse.period) * tail,
            "frequency_hz": abs(1 / fine.period - 1 / coarse.period) * tail,
            "drift": abs(fine.drift - coarse.drift) * tail,
            "swing": abs(fine.swing - coarse.swing) * tail,
            "multipliers": [float(np.min(np.abs(cm - v)) * tail)
                            for v in mult_fine.multipliers.values]}


def _settle(scene: Scene, nodes: int, dt: float, t_end: float, progress,
            settle_from: dict | None = None):
    """A 3D run at the cycle's numerics (after one with the values ``settle_from``, when
    given); its final state, the period of the mid-span's azimuth about its trend over the
    last half, and the drift per period that trend gives."""
    from ..sim import RecordSpec
    L = scene.rod.length
    initial, before_s = None, 0.0
    if settle_from:
        before = scene.with_values(**settle_from)
        values = ", ".join(f"{k} = {v:g}" for k, v in settle_from.items())
        if progress:
            progress(f"orbit: settling 3D run of {t_end:g} s at {values}")
        first = _settling_run(before, nodes, dt, t_end, f"at {values}", RecordSpec())
        initial, before_s = first.state, first.runtime_s
    if progress:
        progress(f"orbit: settling 3D run of {t_end:g} s at {nodes} nodes, dt {dt:g} s")
    traj = _settling_run(scene, nodes, dt, t_end, "", RecordSpec(positions_at=(0.5 * L,)),
                         initial)
    half = traj.t.size // 2
    t = traj.t[half:]
    p = traj.records["positions"][half:, 0, :]
    if np.max(np.abs(p[:, 1])) < 1e-9 * L:
        raise NoCycle(f"the 3D run of {t_end:g} s stays in its plane: `orbit` without --spatial "
                      "converges a planar cycle; to look for one out of the plane, disturb the "
                      "rod out of it (perturbation.plane = \"both\")")
    rate, freq, swing = _azimuth_cycle(t, p)
    if freq is None or swing < 1e-3:
        raise NoCycle(f"the 3D run of {t_end:g} s ends at rest or in a steady swirl "
                      f"({rate:.4g} rad/s about the chord); there is no cycle to converge")
    period = 1.0 / freq
    pmap = PeriodMap(scene, nodes, int(round(period / dt)), planar=False)
    info = {"t_end": t_end, "nodes": nodes, "dt": dt, "frequency_hz": freq,
            "drift_rate": float(rate), "runtime_s": traj.runtime_s + before_s,
            "settle_from": dict(settle_from) if settle_from else None}
    return pmap, pmap.start(traj.state, period), period, rate * period, info


def _azimuth_cycle(t: np.ndarray, p: np.ndarray):
    """From mid-span positions p (n_t, 3) at times t: the mean turning rate about the chord
    (rad/s), the dominant frequency of the azimuth about that trend (Hz, None when there is
    none) and the trend-free azimuth's peak-to-peak (rad)."""
    from ..analysis import dominant_frequency
    az = np.unwrap(np.arctan2(p[:, 1], p[:, 0]))
    rate, offset = np.polyfit(t, az, 1)
    wobble = az - (rate * t + offset)
    return float(rate), dominant_frequency(t, wobble), float(np.ptp(wobble))


def _settling_run(scene: Scene, nodes: int, dt: float, t_end: float, where: str, record,
                  initial: np.ndarray | None = None):
    """One 3D run of the settling; a failure names which run (``where``) it was."""
    from ..sim.integrator import simulate
    try:
        return simulate(scene, nodes=nodes, dt=dt, t_end=t_end, planar=False, record=record,
                        initial=initial)
    except ConvergenceError as exc:
        label = f"the settling run {where}".rstrip()
        raise ConvergenceError(f"{label} failed ({exc})", time=exc.time,
                               iteration=exc.iteration, residual=exc.residual) from None


@dataclass(frozen=True)
class SpatialBranch:
    """Non-planar cycles along a load (`follow_spatial_cycle`).

    Attributes
    ----------
    param : str
    values : list of float
        The loads reached, in order.
    cycles : list of SpatialCycle
        One per value, with its multipliers.
    stopped : str
        ``"reached"``, or where and why the branch could not be followed further.
    runtime_s : float
    """

    param: str
    values: list
    cycles: list = field(repr=False)
    stopped: str
    runtime_s: float

    def leading(self, k: int) -> complex:
        """The largest non-trivial multiplier of cycle k."""
        return max(self.cycles[k].multipliers.nontrivial(), key=abs)

    def crossings(self) -> list[tuple[float, float, complex, complex]]:
        """(load before, load after, multiplier before, after) wherever the largest
        non-trivial multiplier crosses the unit circle between successive cycles."""
        out = []
        for k in range(len(self.cycles) - 1):
            a, b = self.leading(k), self.leading(k + 1)
            if (abs(a) - 1.0) * (abs(b) - 1.0) < 0:
                out.append((self.values[k], self.values[k + 1], a, b))
        return out

    def table(self) -> tuple[list[str], list[list]]:
        """Columns and rows of the branch's CSV."""
        cols = ["value", "period", "frequency_hz", "drift", "swing", "radius_min", "radius_max",
                "leading_modulus", "leading_re", "leading_im", "trivial_deviation"]
        rows = []
        for k, (v, c) in enumerate(zip(self.values, self.cycles)):
            lead, m = self.leading(k), c.multipliers
            dev = max(abs(m.values[i] - 1.0) for i in m.trivial)
            rows.append([v, c.period, 1.0 / c.period, c.drift, c.swing, *c.radius, abs(lead),
                         lead.real, lead.imag, dev])
        return cols, rows


def follow_spatial_cycle(scene: Scene, start: SpatialCycle, param: str, values, *,
                         dt: float | None = None, min_step: float | None = None,
                         multipliers: bool = True, progress=None) -> SpatialBranch:
    """Follow a non-planar cycle along a load, each cycle shot from the previous two.

    Natural continuation with a secant predictor: the guess at the next load is the line
    through the last two cycles (state, period, drift); a load where shooting fails is
    approached again in halved steps down to ``min_step``.  The step dt is kept (the steps per
    period follow the period), so the branch is one discretisation.  A symmetric swing
    (``start.mirror_plane``) is shot on half its period with its reflection, on an even number
    of steps.

    Parameters
    ----------
    scene : Scene
        The rod at ``start``'s load.
    start : SpatialCycle
    param : {"follower_density", "tip_follower"}
    values : sequence of float
        Loads to reach, in order, moving away from ``start``'s.
    dt : float, optional
        Default: ``start``'s.
    min_step : float, optional
        Smallest load step tried before the branch is given up (default 1e-3 of the first).
    multipliers : bool
        Each cycle with its leading Floquet multipliers.

    Returns
    -------
    SpatialBranch
        ``stopped`` says at which load and why the last step failed, when it did.
    """
    t_wall = time.perf_counter()
    load(param)
    dt = dt or start.period / start.steps
    mirror = start.mirror_plane
    values = [float(v) for v in values]
    p_prev = float(getattr(scene.loads, param))
    min_step = min_step or 1e-3 * abs(values[0] - p_prev)
    history = [(p_prev, start)]
    reached, cycles, stopped = [], [], "reached"
    targets = list(values)
    while targets:
        target = targets[0]
        p_last, last = history[-1]
        guess = _secant_guess(history, target)
        at = scene.with_values(**{f"loads.{param}": target})
        steps = max(1, int(round(guess[1] / dt)))
        if mirror is not None:
            steps = 2 * max(1, int(round(guess[1] / (2 * dt))))
        try:
            c = converge_spatial_cycle(at, last.nodes, steps, *guess, relax=0, mirror=mirror,
                                       multipliers=multipliers)
        except ConvergenceError as exc:
            step = target - p_last
            if abs(step) / 2 < min_step:
                stopped = f"no cycle found at {param} = {target:.6g} from {p_last:.6g} ({exc})"
                break
            targets.insert(0, p_last + step / 2)
            continue
        if progress:
            progress(f"orbit: {param} = {target:.6g}, period {c.period:.6g} s, "
                     f"drift {c.drift:.3g} rad")
        history.append((target, c))
        targets.pop(0)
        if target in values:
            reached.append(target)
            cycles.append(c)
    return SpatialBranch(param, reached, cycles, stopped, time.perf_counter() - t_wall)


def _secant_guess(history: list, target: float):
    """(state, period, drift) at ``target`` on the line through the last two cycles, or the
    last cycle itself when there is one only."""
    p1, c1 = history[-1]
    if len(history) < 2:
        return c1.shooting.state, c1.period, c1.drift
    p0, c0 = history[-2]
    w = (target - p1) / (p1 - p0)
    mix = lambda a, b: b + w * (b - a)
    if c0.shooting.state.size != c1.shooting.state.size:
        return c1.shooting.state, c1.period, c1.drift
    return (mix(c0.shooting.state, c1.shooting.state), mix(c0.period, c1.period),
            mix(c0.drift, c1.drift))
