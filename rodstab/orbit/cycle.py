"""The beating cycle of a scene as a periodic orbit: shooting, multipliers, error estimate.

`periodic_orbit` settles a time run, converges the cycle it reaches by shooting (`shooting`),
computes the leading Floquet multipliers of both families (`floquet`), and repeats the orbit on
a coarser discretisation (3/4 of the nodes, 4/3 of the step) started from the fine one, so that
every number carries the estimate |fine - coarse| / ((4/3)^2 - 1) of `rodstab.accuracy` (both
discretisation errors are second order).
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import ConvergenceError, RodstabError
from ..scene import Scene
from . import floquet
from .period_map import PeriodMap, mid_span_amplitude, require_orbit_scene
from .shooting import ShootingResult, return_time, shoot

#: a multiplier is trusted when its two resolutions agree to this (absolute)
MULTIPLIER_TRUST = 1e-2

#: the error check's levels (see `_ladder`): at most this many refinements by 4/3 beyond the
#: first, and the ratio of successive changes below which they are taken as asymptotic
MAX_LEVELS = 5
ASYMPTOTIC_RATIO = 0.8
ASYMPTOTIC_KEY = "_asymptotic"     # carried with the errors, reported apart from them
CHECK_FAILURE = "_check_failure"


class NoCycle(RodstabError):
    """The time run that seeds the shooting does not reach an oscillation."""


@dataclass(frozen=True)
class Cycle:
    """One converged orbit at one discretisation.

    Attributes
    ----------
    nodes, steps : int
        Grid points and steps per period.
    shooting : ShootingResult
    path : list of ndarray
        Nodal states y (N + 1, 12) at the N + 1 steps of one period.
    shapes : ndarray, shape (steps + 1, N + 1, 3)
        Centrelines over the period (m).
    multipliers : list of `floquet.Multipliers`
        In-plane first, then out-of-plane (when computed).
    """

    nodes: int
    steps: int
    shooting: ShootingResult
    path: list = field(repr=False)
    shapes: np.ndarray = field(repr=False)
    multipliers: list = field(repr=False)

    @property
    def period(self) -> float:
        return self.shooting.period

    @property
    def amplitude(self) -> float:
        """Half the peak-to-peak e1 excursion of the node nearest mid-span (m)."""
        return mid_span_amplitude(self.shapes)

    def all_multipliers(self):
        """(value, family) pairs, largest modulus first."""
        return floquet.combine(self.multipliers)[0]

    def trivial(self) -> list[int]:
        """Indices in `all_multipliers` of the symmetry multipliers."""
        return floquet.combine(self.multipliers)[1]


class OrbitReport:
    """What a converged orbit reports about its stability and accuracy, shared by planar and
    non-planar cycles.  Needs ``fine`` (with ``period`` and ``shooting``), ``multipliers``
    ((value, family) pairs, largest modulus first), ``trivial`` (their symmetry indices),
    ``errors``, ``rtol``, ``settle`` and ``runtime_s``."""

    @property
    def period(self) -> float:
        return self.fine.period

    @property
    def frequency_hz(self) -> float:
        return 1.0 / self.fine.period

    @property
    def asymptotic(self) -> bool | None:
        """Whether the error check's levels were seen in their asymptotic range (None: not
        known, two levels only)."""
        return self.errors.get(ASYMPTOTIC_KEY)

    @property
    def converged(self) -> bool:
        err = self.errors.get("frequency_hz")
        return bool(err is not None and err <= self.rtol * self.frequency_hz
                    and self.asymptotic is not False)

    def trusted(self) -> list[bool]:
        errs = self.errors.get("multipliers")
        if errs is None:
            return [False] * len(self.multipliers)
        return [e <= MULTIPLIER_TRUST for e in errs]

    def leading(self, family: str | None = None) -> tuple[float, float]:
        """(modulus, its error) of the largest non-trivial multiplier, of one family or of
        all."""
        errs = self.errors.get("multipliers") or [float("nan")] * len(self.multipliers)
        rest = [(abs(v), e) for i, ((v, f), e) in enumerate(zip(self.multipliers, errs))
                if i not in self.trivial and family in (None, f)]
        return max(rest) if rest else (0.0, 0.0)

    @property
    def stable(self) -> bool:
        """Every non-trivial multiplier inside the unit circle."""
        return self.leading()[0] < 1.0

    @property
    def stability_settled(self) -> bool:
        """The largest non-trivial modulus is farther from 1 than its error estimate."""
        mod, err = self.leading()
        return bool(abs(mod - 1.0) > err)

    def _report(self) -> dict:
        """The JSON keys every orbit has (docs/commands.md)."""
        return {
            "period": self.period,
            "frequency_hz": self.frequency_hz,
            "multipliers": [[float(v.real), float(v.imag), fam] for v, fam in self.multipliers],
            "multiplier_modulus": [float(abs(v)) for v, _ in self.multipliers],
            "multiplier_trusted": self.trusted(),
            "trivial": list(self.trivial),
            "trivial_deviation": [float(abs(self.multipliers[i][0] - 1.0)) for i in self.trivial],
            "stable": bool(self.stable),
            "stability_settled": self.stability_settled,
            "leading_nontrivial_modulus": self.leading()[0],
            "error_estimate": self.errors.get("frequency_hz"),
            "errors": {k: v for k, v in self.errors.items()
                       if k not in (ASYMPTOTIC_KEY, CHECK_FAILURE)},
            "asymptotic": self.asymptotic,
            "check_failure": self.errors.get(CHECK_FAILURE),
            "converged": self.converged,
            "rtol": self.rtol,
            "shooting": {"residual": self.fine.shooting.residual,
                         "newton_iterations": self.fine.shooting.newton_iterations,
                         "krylov_iterations": self.fine.shooting.krylov_iterations},
            "settle": self.settle,
            "runtime_s": self.runtime_s,
        }


@dataclass(frozen=True)
class PeriodicOrbit(OrbitReport):
    """A beating cycle with its stability and error estimates (`periodic_orbit`).

    Attributes
    ----------
    scene : Scene
    fine, coarse : Cycle
        The reported orbit and the one of the error estimate (None when not checked).
    multipliers : list of (complex, str)
        Leading multipliers and their family, largest modulus first.
    trivial : list of int
        Indices into ``multipliers`` of the symmetry multipliers (the phase; the rotation
        about the chord in the out-of-plane family).
    errors : dict
        Absolute estimates of ``period``, ``frequency_hz``, ``amplitude`` and of each multiplier
        (``multipliers``, same order).
    rtol : float
        Relative tolerance the frequency is checked against.
    runtime_s : float
    """

    scene: Scene
    fine: Cycle
    coarse: Cycle | None
    multipliers: list
    trivial: list
    errors: dict
    rtol: float
    runtime_s: float
    settle: dict = field(default_factory=dict)
    levels: list = field(default_factory=list)
    multiplier_nodes: int | None = None

    @property
    def amplitude(self) -> float:
        return self.fine.amplitude

    def to_dict(self) -> dict:
        """The `orbit` command's JSON (keys of docs/commands.md)."""
        return {**self._report(), "amplitude": self.amplitude,
                "numerics": {"nodes": self.fine.nodes, "steps_per_period": self.fine.steps,
                             "dt": self.period / self.fine.steps,
                             "coarse": None if self.coarse is None else
                             {"nodes": self.coarse.nodes, "steps_per_period": self.coarse.steps},
                             "multipliers_nodes": self.multiplier_nodes,
                             "levels": [{"nodes": n, "steps_per_period": k, "frequency_hz": f,
                                         "amplitude": a} for n, k, f, a in self.levels]}}


def converge_cycle(scene: Scene, nodes: int, steps: int, x0: np.ndarray, period0: float, *,
                   families=("in-plane", "out-of-plane"), relax: int = 2,
                   progress=None) -> Cycle:
    """Shoot from a guess (scaled state of a `PeriodMap` with these nodes) and analyse."""
    pmap = PeriodMap(scene, nodes, steps, planar=True)
    x = np.asarray(x0, float)
    for _ in range(relax):       # a few periods pull the guess onto the attracting cycle
        x = pmap.advance(x, period0)
    period0 = return_time(pmap, x, period0) or period0
    result = shoot(pmap, x, period0, progress=progress)
    pmap.advance(result.state, result.period, linearise=True, keep_path=True)
    path = list(pmap.path)
    mults = []
    if "in-plane" in families:
        mults.append(floquet.in_plane(pmap))
    if "out-of-plane" in families:
        spatial = PeriodMap(scene, nodes, steps, planar=False)
        rates = pmap.unpack(result.state)[1]
        mults.append(floquet.out_of_plane(spatial, path, result.period, rates))
    return Cycle(nodes, steps, result, path, pmap.centrelines(path), mults)


def resample(pmap_from: PeriodMap, x: np.ndarray, pmap_to: PeriodMap) -> np.ndarray:
    """A state of one grid on another, y and rates interpolated linearly in s (a guess for
    shooting: the first periods pull it onto the cycle; the simulator's self-starting sub-step
    would need the interpolated v, w, k to satisfy the compatibility equations exactly)."""
    y, yd = pmap_from.unpack(x)
    s_from, s_to = pmap_from.stepper.op.s, pmap_to.stepper.op.s
    interp = lambda a: np.stack([np.interp(s_to, s_from, a[:, j]) for j in range(12)], 1)
    return pmap_to.pack(interp(y), interp(yd))


def _multiplier_errors(fine: Cycle, coarse: Cycle, gain: float) -> list[float]:
    """For each fine multiplier, |fine - nearest coarse of its family| / gain."""
    c_pairs = coarse.all_multipliers()
    errs = []
    for v, fam in fine.all_multipliers():
        cands = [c for c, f in c_pairs if f == fam]
        errs.append(float(min(abs(v - c) for c in cands) / gain) if cands else float("inf"))
    return errs


def periodic_orbit(scene: Scene, *, nodes: int | None = None, dt: float | None = None,
                   rtol: float | None = None, check: bool = True, guess=None,
                   families=("in-plane", "out-of-plane"), progress=None) -> PeriodicOrbit:
    """Converge the cycle a scene's time run settles on, with multipliers and error bars.

    Parameters
    ----------
    scene : Scene
        A scene whose run beats (its perturbation starts the motion); its numerics' nodes and
        dt are used when given, else 128 nodes and the default step of `simulate`.
    nodes, dt : optional
        Override the resolution.
    rtol : float, optional
        Relative tolerance the frequency is checked against (default 1e-2, as `simulate`).
    check : bool
        Estimate the errors.  With no nodes or dt given, by a ladder of resolutions refined
        by 4/3 until it is in its asymptotic range (`_ladder`; the finest level is reported);
        with them, by one orbit at 3/4 of the nodes and 4/3 of the step.
    guess : (PeriodMap, x, period), optional
        Start from this orbit guess instead of a settling run (continuation).
    families : tuple of str
        Which multipliers to compute.
    progress : callable, optional
        Receives one line per stage.

    Raises
    ------
    NoCycle
        When the settling run ends at rest.
    ConvergenceError
        When shooting fails (with the Newton residual history in the message).
    """
    from ..accuracy import AUTO_NODES, SIM_RTOL, default_dt
    t_wall = time.perf_counter()
    require_orbit_scene(scene)
    num = scene.numerics
    explicit = nodes is not None or dt is not None       # numerics given as arguments
    nodes = nodes or num.nodes or AUTO_NODES
    dt = dt or num.dt or default_dt(scene)
    rtol = rtol or num.rtol or SIM_RTOL
    settle = {}
    if guess is None:
        pmap, x0, period0, settle = _settle(scene, nodes, dt, progress)
    else:
        pmap, x0, period0 = guess
    steps = int(round(period0 / dt))
    if pmap.nodes != nodes or pmap.steps != steps:
        target = PeriodMap(scene, nodes, steps)
        x0 = resample(pmap, x0, target)
    given = any(v is not None for v in (num.nodes, num.dt)) or explicit
    if check and not given:
        levels, errors, mult = _ladder(scene, nodes, steps, x0, period0, rtol, families,
                                       progress)
    else:
        levels, errors = _pair(scene, nodes, steps, x0, period0, check, families, progress)
        mult = levels[-1]
    fine = levels[-1]
    coarse = levels[-2] if len(levels) > 1 else None
    return PeriodicOrbit(scene, fine, coarse, mult.all_multipliers(), mult.trivial(), errors,
                         rtol, time.perf_counter() - t_wall, settle,
                         [(c.nodes, c.steps, 1.0 / c.period, c.amplitude) for c in levels],
                         mult.nodes)


def _refined(scene, cycle: Cycle, factor: float, families, progress) -> Cycle:
    """The same cycle with nodes and steps per period scaled by ``factor``, started from it
    (factor 1: the same cycle again, with the multipliers of ``families``)."""
    n, k = int(round(cycle.nodes * factor)), int(round(cycle.steps * factor))
    if factor == 1.0:
        return converge_cycle(scene, n, k, cycle.shooting.state, cycle.period,
                              families=families, relax=0, progress=progress)
    if progress:
        progress(f"orbit: {n} nodes, {k} steps per period")
    x = resample(PeriodMap(scene, cycle.nodes, cycle.steps), cycle.shooting.state,
                 PeriodMap(scene, n, k))
    return converge_cycle(scene, n, k, x, cycle.period, families=families, progress=progress)


def _pair(scene, nodes, steps, x0, period0, check, families, progress):
    """Given numerics: the cycle there, and its estimate from 3/4 of the nodes and 4/3 of the
    step (second order in both: error = |fine - coarse| / ((4/3)^2 - 1))."""
    from ..accuracy import REFINE
    fine = converge_cycle(scene, nodes, steps, x0, period0, families=families, progress=progress)
    if not check:
        return [fine], {}
    try:
        coarse = _refined(scene, fine, 1.0 / REFINE, families, progress)
    except ConvergenceError as exc:
        # the reported cycle stands; without its check it carries no estimate and says why
        return [fine], {CHECK_FAILURE: f"the coarser orbit failed: {exc}"}
    # whether two levels are in the asymptotic range is not known: None, reported as such
    return [coarse, fine], _errors(fine, coarse, 1.0 / (REFINE ** 2 - 1.0), None)


def _errors(fine: Cycle, coarse: Cycle, tail: float, asymptotic: bool) -> dict:
    return {"period": abs(fine.period - coarse.period) * tail,
            "frequency_hz": abs(1 / fine.period - 1 / coarse.period) * tail,
            "amplitude": abs(fine.amplitude - coarse.amplitude) * tail,
            "multipliers": _multiplier_errors(fine, coarse, 1.0 / tail),
            ASYMPTOTIC_KEY: asymptotic}


def _ladder(scene, nodes, steps, x0, period0, rtol, families, progress):
    """rodstab's own numerics: refine by 4/3 in nodes and steps until the frequencies of
    successive levels converge like a sequence in its asymptotic range and the tail meets rtol
    (`refinement_ladder`).  For the paper's beating rod, 96 and 128 nodes differ by 1.7e-4 Hz
    while 128 nodes are 1.5e-3 Hz from the converged frequency (the snap of the beat is not yet
    resolved): two levels alone cannot tell the asymptotic range.
    """
    first = converge_cycle(scene, nodes, steps, x0, period0, families=(), progress=progress)
    levels, tail, asymptotic, failure = refinement_ladder(
        first, lambda c, factor: _refined(scene, c, factor, (), progress),
        lambda c: 1.0 / c.period, rtol)
    if len(levels) == 1:
        fine = _refined(scene, first, 1.0, families, progress) if families else first
        return [fine], {CHECK_FAILURE: failure}, fine
    errors = _errors(levels[-1], levels[-2], tail, asymptotic)
    if failure:
        errors[CHECK_FAILURE] = failure
    if not families:
        return levels, errors, levels[-1]
    # the multipliers from the first two levels, their change scaled by the same tail: at the
    # finest levels the 3D tangent costs several times the whole ladder, and the multipliers
    # of this cycle move by 3e-2 from 96 to 128 nodes against a distance from the unit circle
    # of 0.3
    with_mult = [_refined(scene, c, 1.0, families, progress) for c in levels[:2]]
    errors["multipliers"] = _multiplier_errors(with_mult[1], with_mult[0], 1.0 / tail)
    return levels, errors, with_mult[1]


def refinement_ladder(first, refine, frequency, rtol: float):
    """Levels of one orbit refined by 4/3 (nodes and steps) until converged.

    With d_k the change of the frequency from level k-1 to k and rho = |d_k / d_(k-1)|, a
    second-order method in its asymptotic range gives rho = 9/16; the remaining error of level
    k is then the geometric tail |d_k| rho / (1 - rho).  The ladder stops once rho is below
    `ASYMPTOTIC_RATIO` and that tail meets rtol, or after `MAX_LEVELS` refinements.

    Parameters
    ----------
    first : orbit
        The starting level.
    refine : callable
        ``refine(orbit, factor)``: the orbit with nodes and steps scaled by factor.
    frequency : callable
        The frequency (Hz) of an orbit.
    rtol : float

    Returns
    -------
    levels : list
        Coarsest first.  When the level below ``first`` fails (a coarse grid can move a
        branch along the load by as much as its width, so that the cycle is not there), the
        ladder starts at ``first`` and goes up; ``[first]`` alone when the level above fails
        too.
    tail : float
        The factor from the last change to the error estimate (3: not asymptotic).
    asymptotic : bool
    failure : str or None
        Why the ladder stopped short (the levels computed are kept).
    """
    from ..accuracy import REFINE
    try:
        levels = [refine(first, 1.0 / REFINE), first]
    except ConvergenceError as below:
        try:
            levels = [first, refine(first, REFINE)]
        except ConvergenceError as above:
            return [first], 3.0, False, (f"the coarser orbit failed: {below}; the finer "
                                         f"one too: {above}")
    asymptotic, tail, failure = False, 3.0, None
    while len(levels) < 2 + MAX_LEVELS:
        try:
            levels.append(refine(levels[-1], REFINE))
        except ConvergenceError as exc:
            # keep the levels computed; the estimate is the conservative one, not asymptotic
            return levels, 3.0, False, f"level {len(levels)} failed: {exc}"
        d_new = frequency(levels[-1]) - frequency(levels[-2])
        d_old = frequency(levels[-2]) - frequency(levels[-3])
        rho = abs(d_new) / max(abs(d_old), 1e-300)
        if rho <= ASYMPTOTIC_RATIO:
            r = max(rho, 1.0 / REFINE ** 2)
            tail, asymptotic = r / (1.0 - r), True
            if abs(d_new) * tail <= rtol * frequency(levels[-1]):
                break
    return levels, tail, asymptotic, failure


def _settle(scene: Scene, nodes: int, dt: float, progress):
    """Run the scene at the orbit's numerics; the final state and the last half's period."""
    from ..analysis import dominant_frequency
    from ..sim.integrator import simulate
    t_end = scene.numerics.t_end
    if progress:
        progress(f"orbit: settling run of {t_end:g} s at {nodes} nodes, dt {dt:g} s")
    try:
        traj = simulate(scene, nodes=nodes, dt=dt, t_end=t_end, planar=True)
    except ConvergenceError as exc:
        raise ConvergenceError(f"the settling run failed ({exc})", time=exc.time,
                               iteration=exc.iteration, residual=exc.residual) from None
    half = traj.t.size // 2
    freq = dominant_frequency(traj.t[half:], traj.records["shear_midspan"][half:])
    if freq is None:
        raise NoCycle(f"the run of {t_end:g} s comes to rest; there is no cycle to "
                      "converge (raise the load, or numerics.t_end if it is still growing)")
    period = 1.0 / freq
    pmap = PeriodMap(scene, nodes, int(round(period / dt)))
    info = {"t_end": t_end, "nodes": nodes, "dt": dt, "frequency_hz": freq,
            "runtime_s": traj.runtime_s}
    return pmap, pmap.start(traj.state, period), period, info
