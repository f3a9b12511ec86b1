"""Critical loads from time-domain simulations alone.

Each *probe* is one run of the simulator at a load value p: the rod starts at rest in its
perturbed rest state at a load p_from already found stable (the scene's perturbation on the
simulator's own rest state; ``perturbation.amplitude``), the load is ramped linearly from p_from
to p over ``ramp_time`` (quasi-statically: the rod follows its branch while the branch exists)
and then held for ``hold_time``.  The mid-span transverse position x(t) = R_1(L/2, t) is
recorded and the probe is judged from it:

* **departed**: over the hold, x leaves its value at the end of the ramp by more than
  ``jump_tol`` L (a jump to a distant state: past a fold of the static branch there is no nearby
  rest state, or a flutter that has grown to large amplitude);
* otherwise the exponents of x(t) over the hold are found by the matrix pencil
  (`rodstab.onset.pencil`); the real mode that changes by less than 5 % over the window is the
  rest value and is skipped; the leading one of the others gives the growth rate sigma and the
  frequency (a slow drift through a fold's bottleneck is a real growing mode).

The onset is bracketed (stable at ``lo``: stayed and sigma <= sigma_tol; unstable at ``hi``),
the bracket is bisected down to ``rel_tol``, and the value is refined by the law of the rate
near each kind of onset:

* ``hopf`` (damped: a complex pair crosses): sigma is linear in p, the zero of the secant
  through the bracketing probes;
* ``flutter`` (undamped: two frequencies merge): sigma = 0 below, sigma^2 = a (p - p_cr) above;
  the zero of a straight-line fit of sigma^2 over the unstable probes nearest the onset;
* ``fold`` (the rod jumps to a distant state with no oscillation at onset, the leading rate on
  the stable side is real and slows down as lambda^2 ~ a (p_fold - p)): the midpoint of the
  bisected bracket (the rate extrapolation is reported beside it as ``extrapolated``);
* ``divergence``: a real exponent grows with no jump.

The kind is inferred from the time signal only: the frequency of the leading exponent at the
unstable probe nearest the onset (finite: hopf or flutter, ~0: a real crossing) and whether the
rod departed.  A Newton failure after the rod has departed counts as a departure (the probe keeps
the message); one before it is retried once at half the time step, then raised.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from typing import Callable

import numpy as np

from ..errors import ConvergenceError, NothingFound, SceneError
from ..files import PlainData
from ..model import UNITS, load, time_scale
from ..scene import Scene
from ..sim import RecordSpec, simulate
from ..stability.base_state import load_scale  # noqa: F401 (used by the studies too)
from ..stability.bifurcation import default_param
from .pencil import leading, matrix_pencil

__all__ = ["Probe", "Onset", "Hysteresis", "probe", "find_onset", "sweep_down", "load_key",
           "load_scale"]

LOAD_KEYS = {"follower_density": "loads.follower_density", "tip_follower": "loads.tip_follower"}


def load_key(param: str) -> str:
    """Dotted scene key of a load parameter."""
    if param not in LOAD_KEYS:
        raise SceneError("param", f"must be one of {', '.join(LOAD_KEYS)}, got {param!r}")
    return LOAD_KEYS[param]


@dataclass(frozen=True)
class Probe(PlainData):
    """One fixed-load time run (ramp, then hold) and its verdict.

    Attributes
    ----------
    value : float
        Load held (units of the parameter).
    start : float
        Load at which the run started at rest (ramped from it to ``value``).
    unstable : bool
        Departed, or the leading growth rate exceeds the probe's ``sigma_tol``.
    departed : bool
        Jumped more than ``jump_tol`` L away from the end-of-ramp state during the hold.
    growth_rate : float
        Re lambda of the leading exponent over the hold (1/s; over its small-amplitude part).
    frequency : float
        Im lambda (rad/s) of that exponent (0 for a real one).
    excursion : float
        max |x - x(end of ramp)| / L over the hold.
    runtime_s : float
    failure : str or None
        Newton failure message (after a departure).
    """

    value: float
    start: float
    unstable: bool
    departed: bool
    growth_rate: float
    frequency: float
    excursion: float
    runtime_s: float
    failure: str | None = None


@dataclass(frozen=True)
class Hysteresis(PlainData):
    """Result of sweeping the load down from a large-amplitude state.

    ``persists`` are the loads at which the motion was still large (peak-to-peak of x over the
    last third of the stage above ``amp_tol`` L), ``dies`` the first load at which it returned to
    rest (None if it never did); ``loop`` is True when the motion persisted below the onset's
    stable value ``lo`` (bistability: the onset is subcritical).
    """

    persists: tuple
    amplitudes: tuple
    dies: float | None
    loop: bool
    runtime_s: float


@dataclass(frozen=True)
class Onset:
    """A critical load located in the time domain.

    Attributes
    ----------
    param, units : str
    value : float
        Refined critical load (see the module doc for the refinement of each kind).
    bracket : tuple of float
        (lo, hi): largest load found stable, smallest found unstable.
    kind : str
        ``hopf``, ``flutter``, ``fold`` or ``divergence``.
    frequency : float
        Angular frequency (rad/s) of the leading exponent at the unstable probe nearest onset.
    extrapolated : float or None
        For a fold: the zero of a straight-line fit of lambda^2 against p over the stable probes
        nearest onset with a real leading exponent.
    probes : tuple of Probe
    hysteresis : Hysteresis or None
    runtime_s : float
    settings : dict
        nodes, dt, rho_inf, ramp_time, hold_time, rel_tol, jump_tol.
    """

    param: str
    units: str
    value: float
    bracket: tuple
    kind: str
    frequency: float
    extrapolated: float | None
    probes: tuple
    hysteresis: Hysteresis | None
    runtime_s: float
    settings: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        """The `rodstab onset` JSON (keys of docs/commands.md and a few more)."""
        d = {"param": self.param, "value": self.value, "bracket": list(self.bracket),
             "kind": self.kind, "runtime_s": self.runtime_s, "units": self.units,
             "frequency": self.frequency, "extrapolated": self.extrapolated,
             "probes": len(self.probes), "settings": self.settings}
        if self.hysteresis is not None:
            h = self.hysteresis
            d["hysteresis"] = {"persists": list(h.persists), "dies": h.dies, "loop": h.loop}
        return d


def _mid_x(traj) -> np.ndarray:
    return traj.records["positions"][:, 0, 0]


#: a stage moves when the mid-span's x spans more than this fraction of L over its last third
MOVING_SPAN = 0.02


def mid_span_excursion(traj, length: float) -> float:
    """Peak-to-peak of the mid-span x (the first recorded position) over the run's last third,
    over ``length``: the measure by which a load-lowering stage still moves."""
    x = _mid_x(traj)
    return float(np.ptp(x[-max(3, x.size // 3):]) / length)


def probe(scene: Scene, param: str, value: float, *, start: float, ramp_time: float,
          hold_time: float, nodes: int, dt: float, rho_inf: float, jump_tol: float = 0.02,
          lin_tol: float = 0.005, sigma_tol: float | None = None, record_dt: float | None = None,
          retry: bool = True) -> Probe:
    """Run one probe (see the module doc) and judge it.

    Parameters
    ----------
    scene : Scene
        The other loads and the pre-stress as in the scene; ``param`` is set by the run.
    start, value : float
        Load at the start (rest state + the scene's perturbation) and after the ramp.
    jump_tol : float
        Departure threshold on |x - x_ramp_end| / L.
    lin_tol : float
        The exponents are fitted only while |x - x_ramp_end| / L < lin_tol (small amplitude).
    sigma_tol : float, optional
        Growth rates above it count as unstable; default 0.2 / hold_time (an amplitude change
        below 20 % over the hold is not told from a neutral mode: weakly damped rods, e.g.
        Morrison drag, whose linear damping vanishes at rest, fit rates of +-0.002 1/s).
    """
    t0 = time.perf_counter()
    key = load_key(param)
    L = scene.rod.length
    sigma_tol = 0.2 / hold_time if sigma_tol is None else sigma_tol
    sc_start = scene.with_values(**{key: float(start)})
    ramp = (lambda t: start + (value - start) * min(t / ramp_time, 1.0)) if ramp_time > 0 else \
        (lambda t: value)
    kw = {"follower_load" if load(param).distributed else "tip_load": ramp}
    # at least ~16 samples per period of modes up to ~100 / T (no aliasing of fast onsets)
    record_dt = record_dt or max(dt, min(0.02, 0.002 * time_scale(scene)))
    every = max(1, int(round(record_dt / dt)))
    spec = RecordSpec(every=every, shear_midspan=False, positions_at=(0.5 * L,), closure=False)
    t_end = ramp_time + hold_time
    failure = None
    try:
        traj = simulate(sc_start, t_end=t_end, dt=dt, nodes=nodes, rho_inf=rho_inf, record=spec,
                        planar=True, **kw)
    except ConvergenceError as exc:
        traj, failure = exc.partial, str(exc)
    t, x = traj.t, _mid_x(traj)
    i0 = int(np.searchsorted(t, ramp_time - 1e-9))
    x_ref = x[min(i0, x.size - 1)]
    dev = np.abs(x[i0:] - x_ref) / L
    excursion = float(np.max(dev)) if dev.size else 0.0
    departed = excursion > jump_tol
    if failure is not None and not departed:
        if retry:
            return probe(scene, param, value, start=start, ramp_time=ramp_time,
                         hold_time=hold_time, nodes=nodes, dt=0.5 * dt, rho_inf=rho_inf,
                         jump_tol=jump_tol, lin_tol=lin_tol, sigma_tol=sigma_tol,
                         record_dt=record_dt, retry=False)
        raise ConvergenceError(f"onset probe at {param} = {value:g}: {failure}")
    # exponents over the small-amplitude part of the hold
    small = np.flatnonzero(dev > lin_tol)
    i1 = i0 + (int(small[0]) if small.size else dev.size)
    sigma, freq = np.nan, np.nan
    if i1 - i0 >= 12:
        seg_t, seg = t[i0:i1], x[i0:i1] - x_ref
        if np.max(np.abs(seg)) > 0:
            # a mode that changes by less than 5 % over the window is the rest value
            lam = leading(matrix_pencil(seg_t, seg / np.max(np.abs(seg))),
                          constant_below=0.05 / max(seg_t[-1] - seg_t[0], 1e-300))
            sigma, freq = lam.real, lam.imag
    unstable = departed or (np.isfinite(sigma) and sigma > sigma_tol)
    return Probe(value=float(value), start=float(start), unstable=bool(unstable),
                 departed=bool(departed), growth_rate=float(sigma), frequency=float(freq),
                 excursion=excursion, runtime_s=time.perf_counter() - t0, failure=failure)


def _line_zero(p: np.ndarray, y: np.ndarray) -> float | None:
    if p.size < 2 or np.ptp(p) == 0:
        return None
    a, b = np.polyfit(p, y, 1)
    return float(-b / a) if a != 0 else None


def find_onset(scene: Scene, param: str | None = None, *, guess: float | None = None,
               rel_tol: float = 1e-3, nodes: int | None = None, dt: float | None = None,
               rho_inf: float | None = None, ramp_time: float | None = None,
               hold_time: float | None = None, jump_tol: float = 0.02, max_probes: int = 40,
               hysteresis: bool = False, workers: int = 1,
               progress: Callable[[Probe], None] | None = None) -> Onset:
    """Locate the first loss of stability along a load from time runs (module doc).

    Parameters
    ----------
    scene : Scene
    param : {"follower_density", "tip_follower"}, optional
        Default: ``tip_follower`` when the scene sets only that load.
    guess : float, optional
        Where to look first (e.g. the spectral value or a neighbour of a sweep): the first
        bracket is guess (1 -+ 3 %) and is widened until it brackets.  Without it the load grows
        geometrically (x 1.3) from 2 (EI/L^3 or EI/L^2 units) until a probe is unstable.  The
        answer does not depend on the guess, only the cost.
    rel_tol : float
        Bisection stops when hi - lo < rel_tol hi.
    nodes, dt, rho_inf : optional
        Simulator numerics (default the scene's).
    ramp_time, hold_time : float, optional
        Default: 1 and 6 characteristic times T (T = sqrt(m L^4 / EI), or c_n L^4 / EI for an
        overdamped rod), at least 5 s and 30 s for a massive rod.
    hysteresis : bool
        After locating the onset, sweep the load down from a large-amplitude state (`sweep_down`).
    workers : int
        Probes run in parallel during the bracketing scan (two values at a time when 2).

    Returns
    -------
    Onset
    """
    t_wall = time.perf_counter()
    param = default_param(scene) if param is None else param
    load_key(param)
    num = scene.numerics
    nodes = nodes or num.grid_nodes
    dt = num.time_step if dt is None else dt
    rho_inf = num.rho_inf if rho_inf is None else rho_inf
    T = time_scale(scene)
    ramp_time = max(1.0 * T, 5.0 if scene.rod.mass_per_length > 0 else 0.0) if ramp_time is None \
        else ramp_time
    hold_time = max(6.0 * T, 30.0 if scene.rod.mass_per_length > 0 else 0.0) if hold_time is None \
        else hold_time
    scale = load_scale(scene, param)
    probes: list[Probe] = []
    settings = dict(nodes=nodes, dt=dt, rho_inf=rho_inf, ramp_time=ramp_time, hold_time=hold_time,
                    rel_tol=rel_tol, jump_tol=jump_tol, guess=guess)

    def run(value, start):
        pr = probe(scene, param, value, start=start, ramp_time=ramp_time, hold_time=hold_time,
                   nodes=nodes, dt=dt, rho_inf=rho_inf, jump_tol=jump_tol)
        probes.append(pr)
        if progress:
            progress(pr)
        return pr

    def run_pair(values, start):
        if workers > 1 and len(values) > 1:
            from concurrent.futures import ProcessPoolExecutor
            with ProcessPoolExecutor(min(workers, len(values))) as pool:
                futs = [pool.submit(probe, scene, param, v, start=start, ramp_time=ramp_time,
                                    hold_time=hold_time, nodes=nodes, dt=dt, rho_inf=rho_inf,
                                    jump_tol=jump_tol) for v in values]
                out = [f.result() for f in futs]
            for pr in out:
                probes.append(pr)
                if progress:
                    progress(pr)
            return out
        return [run(v, start) for v in values]

    # --- bracket ---------------------------------------------------------------------------
    if guess is not None:
        lo, hi = _bracket_around(guess, run, run_pair, probes)
    else:
        lo, hi = _bracket_upwards(2.0 * scale, run, probes, max_probes, param)
    # --- bisect ----------------------------------------------------------------------------
    while hi - lo > rel_tol * hi and len(probes) < max_probes:
        mid = 0.5 * (lo + hi)
        pr = run(mid, lo)
        if pr.unstable:
            hi = mid
        else:
            lo = mid
    kind, value, freq, extrap = _classify(scene, probes, lo, hi)
    hyst = None
    if hysteresis:
        hyst = sweep_down(scene, param, hi, lo, nodes=nodes, dt=dt, rho_inf=rho_inf)
    return Onset(param=param, units=UNITS[param], value=value, bracket=(lo, hi), kind=kind,
                 frequency=freq, extrapolated=extrap, probes=tuple(probes), hysteresis=hyst,
                 runtime_s=time.perf_counter() - t_wall, settings=settings)


def _bracket_around(guess: float, run, run_pair, probes) -> tuple[float, float]:
    """(largest stable, smallest unstable) probe value, starting from guess (1 -+ 3 %) and
    widening (6 % steps) until the bracket holds the onset."""
    hi = None
    a, b = guess * 0.97, guess * 1.03
    pa, pb = run_pair([a, b], 0.9 * a)
    while pa.unstable:
        hi, b = a, a
        a = 0.94 * a
        pa = run(a, 0.9 * a)
    lo = a
    if pb.unstable:
        hi = b if hi is None else min(hi, b)
    while hi is None:
        if run(b * 1.06, lo).unstable:
            hi = b * 1.06
        else:
            lo, b = b * 1.06, b * 1.06
    return (max([p.value for p in probes if not p.unstable], default=lo),
            min([p.value for p in probes if p.unstable]))


def _bracket_upwards(start: float, run, probes, max_probes: int, param: str):
    """(last stable, first unstable) load of a geometric scan (x 1.3) from ``start``."""
    lo, p = 0.0, start
    while True:
        if len(probes) >= max_probes:
            raise NothingFound(f"onset: stable up to {param} = {lo:g} after {max_probes} probes")
        if run(p, lo).unstable:
            return lo, p
        lo, p = p, 1.3 * p


def _classify(scene, probes, lo, hi):
    """Kind, refined value, onset frequency and (fold) rate extrapolation from the probes."""
    unstable = sorted([p for p in probes if p.unstable], key=lambda p: p.value)
    stable = sorted([p for p in probes if not p.unstable], key=lambda p: -p.value)
    near_u = unstable[0]
    # frequency at onset: from the unstable probe nearest onset if it was fitted, else from
    # the least-damped mode of the stable side
    f_u = near_u.frequency if np.isfinite(near_u.frequency) else np.nan
    f_s = stable[0].frequency if stable and np.isfinite(stable[0].frequency) else np.nan
    ref = f_u if np.isfinite(f_u) else f_s
    # "real" when the leading exponent turns less than a tenth of a radian over the hold
    undamped = not scene.drag.model.acts and scene.rod.mass_per_length > 0
    T = time_scale(scene)
    real = not np.isfinite(ref) or ref < 0.2 / T
    # a Hopf or flutter pair keeps its frequency across the onset; a departing probe whose
    # leading exponent turns four times slower than the least-damped mode below the onset is a
    # real crossing seen through other motion (Morrison drag leaves the rest state's
    # oscillations undamped at linear order, and they fill the stable side's fits)
    departed = any(p.departed for p in unstable)
    if departed and np.isfinite(f_u) and np.isfinite(f_s) and f_u < 0.25 * f_s:
        real = True
    extrap = None
    if real and departed:
        kind = "fold"
        value = 0.5 * (lo + hi)
        reals = [p for p in stable[:4] if np.isfinite(p.growth_rate) and p.frequency < 0.2 / T]
        if len(reals) >= 2:
            extrap = _line_zero(np.array([p.value for p in reals]),
                                np.array([p.growth_rate ** 2 for p in reals]))
    elif real:
        kind, value = "divergence", 0.5 * (lo + hi)
    elif undamped:
        kind = "flutter"
        grow = [p for p in unstable if np.isfinite(p.growth_rate) and p.growth_rate > 0][:3]
        value = _line_zero(np.array([p.value for p in grow]),
                           np.array([p.growth_rate ** 2 for p in grow])) if len(grow) >= 2 else None
        if value is None or not (lo - (hi - lo) <= value <= hi):
            value = 0.5 * (lo + hi)
    else:
        kind = "hopf"
        value = 0.5 * (lo + hi)
        if stable and np.isfinite(near_u.growth_rate) and np.isfinite(stable[0].growth_rate):
            s0, s1 = stable[0].growth_rate, near_u.growth_rate
            if s1 > s0:
                value = float(stable[0].value + (near_u.value - stable[0].value) * (-s0) / (s1 - s0))
                value = min(max(value, lo), hi)
    return kind, float(value), float(ref) if np.isfinite(ref) else 0.0, extrap


def sweep_down(scene: Scene, param: str, high: float, lo: float, *, nodes: int, dt: float,
               rho_inf: float, factor_up: float = 1.2, step: float = 0.03, stages: int = 8,
               stage_time: float | None = None, amp_tol: float = MOVING_SPAN,
               refine: int = 0) -> Hysteresis:
    """Sweep the load down from a large-amplitude state and see where the motion dies.

    The rod starts at ``factor_up`` x ``high`` (loads applied at t = 0 to the rest state of a
    stable load when no rest state exists, as the simulator does), runs one stage, and each next
    stage starts from the previous final state with the load lowered by ``step`` (relative to
    ``lo``).  The motion persists at a stage when the peak-to-peak of x over its last third
    exceeds ``amp_tol`` L.  With ``refine`` > 0, once the motion dies the sweep goes back to the
    last state that still moved and descends again in steps five times smaller, ``refine``
    times: the end of the bistable window is then bracketed to ``step`` / 5**refine of ``lo``.
    """
    t0 = time.perf_counter()
    key = load_key(param)
    L = scene.rod.length
    stage_time = stage_time or max(20.0, 4.0 * time_scale(scene))
    spec = RecordSpec(every=max(1, int(round(0.02 / dt))), shear_midspan=False,
                      positions_at=(0.5 * L,), closure=False)
    values = [factor_up * high] + [lo * (1.0 + step * (1 - j)) for j in range(stages - 1)]

    def stage(value, state, t_stage):
        sc = scene.with_values(**{key: float(value)})
        try:
            traj = simulate(sc, t_end=t_stage, dt=dt, nodes=nodes, rho_inf=rho_inf, record=spec,
                            initial=state, planar=True)
        except ConvergenceError:
            # large-amplitude motion can need a finer step than the onset probes
            traj = simulate(sc, t_end=t_stage, dt=0.5 * dt, nodes=nodes, rho_inf=rho_inf,
                            record=replace(spec, every=2 * spec.every), initial=state, planar=True)
        return mid_span_excursion(traj, L), traj.state

    state = None
    persists, amps, dies = [], [], None
    for k, value in enumerate(values):
        amp, new_state = stage(value, state, stage_time if k else 2 * stage_time)
        amps.append(amp)
        if amp > amp_tol:
            persists.append(float(value))
        else:
            dies = float(value)
            break
        state = new_state
    fine = step
    for _ in range(refine if dies is not None and state is not None else 0):
        # back to the last moving state, down again in smaller steps until it dies again
        fine /= 5.0
        top = min(persists)
        for j in range(1, 5):
            value = top - j * fine * lo
            amp, new_state = stage(value, state, stage_time)
            amps.append(amp)
            if amp <= amp_tol:
                dies = float(value)
                break
            persists.append(float(value))
            state = new_state
    loop = bool(persists and min(persists) < lo)
    return Hysteresis(persists=tuple(persists), amplitudes=tuple(amps), dies=dies, loop=loop,
                      runtime_s=time.perf_counter() - t0)
