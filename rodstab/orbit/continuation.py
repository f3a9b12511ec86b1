"""Pseudo-arclength continuation of a beating cycle in a load, with its bifurcations.

A branch point is u = (x, T / T_ref, p / p_ref) with P(x, T; p) = x.  From a point and its unit
tangent t (weighted inner product: the state counts by its change relative to its size, so that a
branch step is measured as much by the load as by the shape), the next point solves

    P(x, T; p) - x = 0,     c . dx = 0 (phase),     w t . (u - u_k - ds t) = 0 (arclength)

by Newton with bordered GMRES corrections (`PeriodMap.tangent` gives dP/dx, dP/dT and dP/dp
exactly).  The tangent at each point is the null vector of the first two rows, normalised and
oriented along the previous one, so the branch goes round folds.

Between two points, a change of sign of dp/ds is a fold of cycles; the largest non-trivial
multiplier of a family crossing the unit circle is a period doubling (real, -1), a torus
(Neimark-Sacker: a complex pair) or, in-plane, a fold (real, +1); any crossing in the
out-of-plane family is an ``out-of-plane`` instability of the planar cycle.  Each is located by
secant iterations on its defining function (dp/ds, or |mu| - 1) along the branch, each
evaluation a corrected branch point: Newton on the condition, not bisection on time runs.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import ConvergenceError, SceneError
from ..model import load
from ..scene import Scene
from . import floquet
from .period_map import PeriodMap, mid_span_amplitude
from .secant import secant_zero
from .shooting import bordered_solve, flow_direction

MAX_CORRECTOR = 8
LOCATE_ITERATIONS = 8
#: a bifurcation is located when its defining function is below this
LOCATE_TOL = 1e-8
#: beside a fold of cycles, an in-plane crossing whose multiplier's argument is below this
#: (rad) is the fold's own multiplier at +1, not a torus or a branch point
FOLD_ARGUMENT = 0.3
#: a bifurcation located again on another discretisation is the same one when its frequency
#: is within this fraction of the first's
SAME_BIFURCATION = 0.05


@dataclass(frozen=True)
class BranchPoint:
    """One converged cycle on the branch.

    Attributes
    ----------
    value : float
        Parameter value (N/m or N).
    period, amplitude : float
        s, m.
    multipliers : list of (complex, str)
        Leading multipliers with their family (largest modulus first).
    trivial : list of int
        Indices of the symmetry multipliers.
    dp_ds : float
        The tangent's parameter component (its sign changes at a fold).
    """

    value: float
    period: float
    amplitude: float
    multipliers: list
    trivial: list
    dp_ds: float
    newton_iterations: int
    state: np.ndarray = field(repr=False)
    tangent: np.ndarray = field(repr=False)

    def _family(self, family: str) -> list:
        return [v for i, (v, f) in enumerate(self.multipliers) if f == family
                and i not in self.trivial]

    def leading(self, family: str) -> complex:
        """Largest non-trivial multiplier of a family."""
        vals = self._family(family)
        return max(vals, key=abs) if vals else 0.0

    @property
    def stable(self) -> bool:
        return all(abs(self.leading(f)) < 1.0 for f in ("in-plane", "out-of-plane"))

    def to_dict(self) -> dict:
        lead_in, lead_out = self.leading("in-plane"), self.leading("out-of-plane")
        return {"value": self.value, "period": self.period, "frequency_hz": 1.0 / self.period,
                "amplitude": self.amplitude, "stable": bool(self.stable),
                "leading_in_plane": [float(np.real(lead_in)), float(np.imag(lead_in))],
                "leading_out_of_plane": [float(np.real(lead_out)), float(np.imag(lead_out))],
                "dp_ds": self.dp_ds, "newton_iterations": self.newton_iterations}


@dataclass(frozen=True)
class Bifurcation:
    """A located bifurcation of the cycle branch.

    Attributes
    ----------
    kind : str
        ``fold``, ``period-doubling``, ``torus``, ``out-of-plane`` or ``branch-point`` (an
        in-plane multiplier through +1 where the load does not turn).
    value : float
        Parameter value.
    frequency_hz : float
    multiplier : complex or None
        The critical multiplier (None for a fold found from dp/ds).
    residual : float
        |defining function| at the located point.
    located : bool
        The secant iteration met `LOCATE_TOL`.
    bracket : (BranchPoint, BranchPoint)
        The branch points it was found between.
    error_estimate : float or None
        (|value - coarse_value| + |value - coarse_step_value|) / ((4/3)^2 - 1) (None when
        not checked, or not found on a coarser discretisation).
    coarse_value, coarse_step_value : float or None
        The same bifurcation located at 3/4 of the nodes, and at 4/3 of the step.
    """

    kind: str
    value: float
    frequency_hz: float
    multiplier: complex | None
    residual: float
    located: bool
    bracket: tuple = field(default=(), repr=False, compare=False)
    error_estimate: float | None = None
    coarse_value: float | None = None
    coarse_step_value: float | None = None

    @property
    def error_parts(self) -> tuple:
        """(space, time): |value - coarse_value| and |value - coarse_step_value|, each over
        (4/3)^2 - 1 (None where not located again)."""
        from ..accuracy import refinement_parts
        return refinement_parts(self.value, (self.coarse_value, self.coarse_step_value))

    def to_dict(self) -> dict:
        m = self.multiplier
        return {"kind": self.kind, "value": self.value, "frequency_hz": self.frequency_hz,
                "multiplier": None if m is None else [float(np.real(m)), float(np.imag(m))],
                "residual": float(self.residual), "located": bool(self.located),
                "between": [p.value for p in self.bracket],
                "error_estimate": self.error_estimate, "coarse_value": self.coarse_value,
                "coarse_step_value": self.coarse_step_value}


@dataclass(frozen=True)
class CycleBranch:
    """A continued branch of cycles (`continue_cycle`)."""

    param: str
    points: list
    bifurcations: list
    nodes: int
    steps: int
    runtime_s: float
    stopped: str

    def to_dict(self) -> dict:
        return {"param": self.param, "points": [p.to_dict() for p in self.points],
                "bifurcations": [b.to_dict() for b in self.bifurcations],
                "numerics": {"nodes": self.nodes, "steps_per_period": self.steps},
                "stopped": self.stopped, "runtime_s": self.runtime_s}

    def table(self) -> tuple[list[str], np.ndarray]:
        """Columns and rows of the branch's CSV."""
        cols = ["value", "period", "frequency_hz", "amplitude", "stable", "mod_in_plane",
                "mod_out_of_plane", "dp_ds"]
        rows = [[p.value, p.period, 1 / p.period, p.amplitude, float(p.stable),
                 abs(p.leading("in-plane")), abs(p.leading("out-of-plane")), p.dp_ds]
                for p in self.points]
        return cols, np.array(rows)


class _Continuer:
    """The corrector, the tangent and the multipliers of one branch (one discretisation)."""

    def __init__(self, scene: Scene, param: str, nodes: int, steps: int, T_ref: float,
                 p_ref: float, x_ref: np.ndarray, families):
        self.pmap = PeriodMap(scene, nodes, steps)
        self.spatial = (PeriodMap(scene, nodes, steps, planar=False)
                        if "out-of-plane" in families else None)
        self.param, self.T_ref, self.p_ref = param, T_ref, p_ref
        self.families = families
        n = self.pmap.size
        # the state part measures the relative change of the cycle (x_ref: its first state)
        x_rms2 = max(float(np.mean(x_ref ** 2)), 1e-300)
        self.weights = np.concatenate([np.full(n, 1.0 / (n * x_rms2)), [1.0, 1.0]])
        self._last = None

    # u = (x, T / T_ref, p / p_ref)
    def _linearise(self, u):
        """Residual, dP/dT, dP/dp and the phase direction at u; the map stays linearised at u
        (with its path kept) for `tangent_at` and `point`, which reuse it."""
        if self._last is not None and np.array_equal(self._last[0], u):
            return self._last[1]
        n = self.pmap.size
        T, p = u[n] * self.T_ref, u[n + 1] * self.p_ref
        self.pmap.set_param(self.param, p)
        r = self.pmap.advance(u[:n], T, linearise=True, keep_path=True) - u[:n]
        b_T = self.pmap.tangent(np.zeros(n), np.array([self.T_ref]))
        b_p = self.pmap.tangent(np.zeros(n), None, np.array([self.p_ref]))
        out = (r, b_T, b_p, flow_direction(self.pmap, u[:n]))
        self._last = (u.copy(), out)
        return out

    def _bordered_solve(self, b_T, b_p, c, last_row, rhs, rtol):
        """The corrector's system: phase row c . dx, then the arclength (or tangent) row,
        made unit like the phase row (GMRES stalls on badly scaled rows)."""
        n = self.pmap.size
        size = max(np.linalg.norm(last_row), 1e-300)
        rhs = rhs.copy()
        rhs[n + 1] /= size
        phase_row = np.concatenate([c, [0.0, 0.0]])
        return bordered_solve(self.pmap, [b_T, b_p], [phase_row, last_row / size], rhs, rtol)[0]

    def unit(self, v):
        """v over its weighted norm."""
        return v / np.sqrt(np.sum(self.weights * v * v))

    def tangent_at(self, u, previous):
        """Unit tangent (weighted norm) at a converged point, oriented along ``previous``."""
        n = self.pmap.size
        _, b_T, b_p, c = self._linearise(u)
        rhs = np.zeros(n + 2)
        rhs[n + 1] = 1.0
        t = self._bordered_solve(b_T, b_p, c, self.weights * previous, rhs, 1e-8)
        t /= np.sqrt(np.sum(self.weights * t * t))
        return t if np.sum(self.weights * t * previous) >= 0 else -t

    def correct(self, u_pred, t):
        """Newton on the branch equations from a predicted point; (u, iterations)."""
        n = self.pmap.size
        u = u_pred.copy()
        for it in range(MAX_CORRECTOR + 1):
            r, b_T, b_p, c = self._linearise(u)
            rel = np.max(np.abs(r)) / max(np.max(np.abs(u[:n])), 1e-300)
            arc = np.sum(self.weights * t * (u - u_pred))
            if rel < 1e-9 and abs(arc) < 1e-10:
                return u, it
            if it == MAX_CORRECTOR:
                break
            rhs = np.concatenate([-r, [0.0, -arc]])
            forcing = min(1e-4, max(1e-10, 0.1 * rel))     # inexact Newton (Eisenstat-Walker)
            u = u + self._bordered_solve(b_T, b_p, c, self.weights * t, rhs, forcing)
        raise ConvergenceError("the corrector did not converge", time=None,
                               iteration=MAX_CORRECTOR, residual=float(rel))

    def point(self, u, t, iterations) -> BranchPoint:
        n = self.pmap.size
        T, p = u[n] * self.T_ref, u[n + 1] * self.p_ref
        self._linearise(u)
        mults = [floquet.in_plane(self.pmap)]
        if self.spatial is not None:
            self.spatial.set_param(self.param, p)
            rates = self.pmap.unpack(u[:n])[1]
            mults.append(floquet.out_of_plane(self.spatial, list(self.pmap.path), T, rates))
        pairs, trivial = floquet.combine(mults)
        amp = mid_span_amplitude(self.pmap.centrelines(self.pmap.path))
        return BranchPoint(p, T, amp, pairs, trivial, float(t[n + 1] * self.p_ref), iterations,
                           u.copy(), t.copy())


def continue_cycle(scene: Scene, param: str, to: float, *, nodes: int | None = None,
                   dt: float | None = None, first_step: float | None = None,
                   max_points: int = 40, families=("in-plane", "out-of-plane"),
                   check: bool = True, guess=None, until_fold: bool = False,
                   progress=None) -> CycleBranch:
    """Continue the cycle of a scene in a load from the scene's value towards ``to``.

    Parameters
    ----------
    scene : Scene
        Its time run must beat (see `periodic_orbit`).
    param : {"follower_density", "tip_follower"}
    to : float
        The branch is followed until the parameter passes this value (through folds), the
        branch ends, or ``max_points`` points.
    nodes, dt : optional
        Resolution (default: that of `periodic_orbit`).
    first_step : float, optional
        First parameter step (default 2 % of the distance to ``to``).
    check : bool
        Locate every bifurcation again at 3/4 of the nodes and 4/3 of the step (a short branch
        from the fine one's bracketing point), for its ``error_estimate``.
    guess : (PeriodMap, x, period), optional
        Start from this cycle (at the scene's load) instead of a settling run.
    until_fold : bool
        Stop at the first fold of cycles (one point past the turn, so that it is located).
    """
    from .cycle import periodic_orbit
    t_wall = time.perf_counter()
    load(param)  # a registered load, or a SceneError naming them
    p0 = float(getattr(scene.loads, param))
    if to == p0:
        raise SceneError("to", f"= {to:g} is the scene's own {param}; give another value")
    orbit = periodic_orbit(scene, nodes=nodes, dt=dt, check=False, families=(), guess=guess,
                           progress=progress)
    fine = orbit.fine
    p_ref = max(abs(p0), abs(to), 1e-300)
    cont = _Continuer(scene, param, fine.nodes, fine.steps, fine.period, p_ref,
                      fine.shooting.state, families)
    points, stopped = _follow(cont, fine, p0, to, first_step or 0.02 * abs(to - p0),
                              max_points, progress, until_fold)
    bifs = _detect(cont, points, progress)
    if check and bifs:
        bifs = [_with_error(scene, cont, b, families, progress) for b in bifs]
    return CycleBranch(param, points, bifs, fine.nodes, fine.steps,
                       time.perf_counter() - t_wall, stopped)


def _follow(cont: _Continuer, start, p0: float, to: float, first_step: float, max_points: int,
            progress, until_fold: bool = False):
    """Branch points from a converged `Cycle` at p0 towards ``to``; (points, why it stopped)."""
    n = cont.pmap.size
    u = np.concatenate([start.shooting.state, [1.0 * start.period / cont.T_ref,
                                               p0 / cont.p_ref]])
    direction = np.sign(to - p0)
    seed = np.zeros(n + 2)
    seed[n + 1] = direction
    t = cont.tangent_at(u, seed)
    points = [cont.point(u, t, start.shooting.newton_iterations)]
    ds = first_step / cont.p_ref / max(abs(t[n + 1]), 1e-3)
    ds_min, ds_max = ds / 64, ds * 8
    while len(points) < max_points:
        try:
            u_new, its = cont.correct(u + ds * t, t)
        except ConvergenceError:
            ds *= 0.5
            if ds < ds_min:
                return points, "step too small"
            continue
        t_new = cont.unit(u_new - u)       # the secant: an exact tangent costs a Krylov solve
        u, t = u_new, t_new
        points.append(cont.point(u, t, its))
        if progress:
            pt = points[-1]
            progress(f"orbits: {cont.param} = {pt.value:.6g}, {1 / pt.period:.6g} Hz, "
                     f"{'stable' if pt.stable else 'unstable'}")
        if (points[-1].value - to) * direction >= 0:
            return points, "reached"
        if until_fold and len(points) > 2 and points[-1].dp_ds * points[-2].dp_ds < 0:
            return points, "fold"
        ds = min(ds * 1.4, ds_max) if its <= 3 else (ds * 0.7 if its >= 6 else ds)
    return points, "max_points"


def _with_error(scene: Scene, fine_cont: _Continuer, bif: "Bifurcation", families,
                progress) -> "Bifurcation":
    pm = fine_cont.pmap
    return with_error_estimate(scene, fine_cont.param, bif, nodes=pm.nodes, steps=pm.steps,
                               families=families, p_ref=fine_cont.p_ref, progress=progress)


def with_error_estimate(scene: Scene, param: str, bif: "Bifurcation", *, nodes: int,
                        steps: int, start: "BranchPoint | None" = None,
                        start_steps: int | None = None, families=("in-plane",),
                        p_ref: float | None = None, progress=None) -> "Bifurcation":
    """``bif`` (located at ``nodes`` and ``steps`` per period) with its error estimate: located
    again at 3/4 of the nodes, and apart from that at 4/3 of the step (`relocate`, from
    ``start``, a branch point at ``start_steps``, default its own bracket), the error is the
    sum of the two changes, each over (4/3)^2 - 1.  The two parts are kept apart because their
    signs can differ: at the fold that ends the Stokes beating one refinement of both at once
    moved it 25 times less than either alone.  A part whose relocation fails stays None, and
    so does the estimate."""
    from dataclasses import replace

    from ..accuracy import REFINE, refinement_estimate
    again = []
    for n, k in ((int(round(nodes / REFINE)), steps), (nodes, int(round(steps / REFINE)))):
        c = relocate(scene, param, bif, from_nodes=nodes, from_steps=start_steps or steps,
                     nodes=n, steps=k, start=start, families=families, p_ref=p_ref,
                     progress=progress)
        again.append(None if c is None else c.value)
    return replace(bif, coarse_value=again[0], coarse_step_value=again[1],
                   error_estimate=refinement_estimate(bif.value, again))


def relocate(scene: Scene, param: str, bif: "Bifurcation", *, from_nodes: int, from_steps: int,
             nodes: int, steps: int, start: "BranchPoint | None" = None,
             families=("in-plane",), p_ref: float | None = None,
             progress=None) -> "Bifurcation | None":
    """A bifurcation of a branch computed at ``from_nodes`` and ``from_steps`` per period,
    located again at ``nodes`` and ``steps``, on a short branch started from a point of that
    branch before it (``start``; default the point bracketing it on the near side); None when
    the other discretisation does not show it (or its branch fails).

    For a fold the short branch stops one point past its turn.  The fold moves with the
    discretisation, so a start close to it may lie past the other discretisation's fold, where
    there is no cycle: give a ``start`` further back when the shift may exceed the bracket.
    For a crossing the short branch starts three brackets before and goes six past, since the
    crossing moves by the discretisation error, which can exceed the bracket several times."""
    from .cycle import converge_cycle, resample
    a, b = bif.bracket
    p_ref = p_ref or max(abs(bif.value), 1e-300)
    width = b.value - a.value
    if bif.kind == "fold":
        a = start or a
        p_start, reach = a.value, a.value + 4.0 * (bif.value - a.value)
        step = 0.5 * max(abs(width) if start is None else 0.0, abs(bif.value - a.value),
                         1e-6 * p_ref)
    else:
        p_start, reach = a.value - 3.0 * width, b.value + 6.0 * width
        step = 0.5 * abs(width)
    at_start = scene.with_values(**{f"loads.{param}": p_start})
    at_a = scene.with_values(**{f"loads.{param}": a.value})
    if progress:
        progress(f"orbits: {bif.kind} at {bif.value:.8g} again at {nodes} nodes, "
                 f"{steps} steps per period")
    try:
        fine_map = PeriodMap(at_a, from_nodes, from_steps)
        x = resample(fine_map, a.state[:fine_map.size], PeriodMap(at_start, nodes, steps))
        start = converge_cycle(at_start, nodes, steps, x, a.period, families=())
        cont = _Continuer(at_start, param, nodes, steps, start.period, p_ref,
                          start.shooting.state, families)
        points, _ = _follow(cont, start, p_start, reach, step, 20, None,
                            until_fold=bif.kind == "fold")
        same = [c for c in _detect(cont, points, None) if c.kind == bif.kind]
    except ConvergenceError as exc:
        if progress:
            progress(f"orbits: the check at {nodes} nodes failed ({exc})")
        return None
    # another discretisation's branch can reach a different bifurcation of the same kind (on
    # another cycle): only one at nearly the same frequency is this one
    same = [c for c in same if abs(c.frequency_hz - bif.frequency_hz)
            <= SAME_BIFURCATION * bif.frequency_hz]
    return min(same, key=lambda c: abs(c.value - bif.value)) if same else None


def _multiplier_crossings(a: BranchPoint, b: BranchPoint):
    """(kind, family, mu_a, mu_b) for each multiplier (one of each conjugate pair) that crosses
    the unit circle between two consecutive branch points, matched from b to its nearest
    multiplier at a."""
    out = []
    for fam in ("in-plane", "out-of-plane"):
        va = [v for v in a._family(fam) if np.imag(v) >= -1e-12]
        for mb in (v for v in b._family(fam) if np.imag(v) >= -1e-12):
            if not va:
                break
            ma = min(va, key=lambda v: abs(v - mb))
            if (abs(ma) - 1.0) * (abs(mb) - 1.0) >= 0:
                continue
            kind = "out-of-plane" if fam == "out-of-plane" else crossing_kind(0.5 * (ma + mb))
            out.append((kind, fam, ma, mb))
    return out


def crossing_kind(mu: complex) -> str:
    """What a multiplier leaving the unit circle at mu makes of the cycle: ``torus`` (a
    complex pair), ``period-doubling`` (-1) or ``branch-point`` (+1 without a turn in the
    load; at a turn it is the fold's, which the callers locate from the load's slope)."""
    if abs(np.imag(mu)) > 1e-6 * abs(mu):
        return "torus"
    return "period-doubling" if np.real(mu) < 0 else "branch-point"


def _detect(cont: _Continuer, points: list, progress) -> list:
    """Locate every fold (a sign change of the secant dp/ds: the load is extremal at the middle
    one of three points) and every multiplier crossing between consecutive points."""
    bifs, folds = [], set()
    for k in range(1, len(points) - 1):
        if points[k].dp_ds * points[k + 1].dp_ds < 0:
            folds.update((k - 1, k, k + 1))
            bifs.append(_locate(cont, points[k - 1], points[k + 1], "fold", None, None))
            if progress:
                progress(f"orbits: fold at {bifs[-1].value:.8g}")
    for k, (a, b) in enumerate(zip(points[:-1], points[1:])):
        for kind, fam, ma, mb in _multiplier_crossings(a, b):
            if {k, k + 1} & folds and fam == "in-plane" and _near_one(ma, mb):
                # the fold's own multiplier through +1 (beside the phase's 1, with which it
                # can pair into a complex couple of small argument), located above as the fold
                continue
            bifs.append(_locate(cont, a, b, kind, fam, (ma, mb)))
            if progress:
                progress(f"orbits: {kind} at {bifs[-1].value:.8g}")
    return sorted(bifs, key=lambda b: -b.value)


def _near_one(ma: complex, mb: complex) -> bool:
    """Whether a crossing is of a multiplier near +1 (argument below `FOLD_ARGUMENT`)."""
    return abs(np.angle(0.5 * (ma + mb))) < FOLD_ARGUMENT


def _locate(cont: _Continuer, a: BranchPoint, b: BranchPoint, kind: str, fam,
            ends) -> Bifurcation:
    """Secant iterations on the defining function along the chord from a to b: each evaluation
    corrects the point at arclength s on the chord back onto the branch (the hyperplane normal
    to the chord cuts the arc between a and b once).  A multiplier is followed by continuity:
    at arclength s it is the one nearest the interpolation of its values ``ends`` at a and b."""
    chord = b.state - a.state
    direction = cont.unit(chord)
    s_b = float(np.sqrt(np.sum(cont.weights * chord * chord)))

    def followed(pt, s):
        guess = ends[0] + (ends[1] - ends[0]) * s / s_b
        return min(pt._family(fam), key=lambda v: abs(v - guess))

    def evaluate(u, its, s):
        if fam is None:
            pt = _fold_point(cont, u, cont.tangent_at(u, direction), its)
            return pt, pt.dp_ds
        pt = cont.point(u, direction, its)
        return pt, abs(followed(pt, s)) - 1.0

    if fam is None:
        pa, g0 = evaluate(a.state, 0, 0.0)
        pb, g1 = evaluate(b.state, 0, s_b)
    else:
        pa, g0, pb, g1 = a, abs(ends[0]) - 1.0, b, abs(ends[1]) - 1.0

    def on_chord(s):
        u, its = cont.correct(a.state + s * direction, direction)
        pt, gs = evaluate(u, its, s)
        return gs, pt

    found = secant_zero(on_chord, (0.0, g0, pa), (s_b, g1, pb), tol=LOCATE_TOL,
                        iterations=LOCATE_ITERATIONS)
    best = found.point
    mu = None if fam is None else followed(best, found.s)
    return Bifurcation(kind, best.value, 1.0 / best.period, mu, abs(found.g), found.located,
                       (a, b))


def _fold_point(cont: _Continuer, u, t, its) -> BranchPoint:
    """A branch point without multipliers (a fold is located on dp/ds alone)."""
    n = cont.pmap.size
    return BranchPoint(u[n + 1] * cont.p_ref, u[n] * cont.T_ref, 0.0, [], [],
                       float(t[n + 1] * cont.p_ref), its, u.copy(), t.copy())
