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
from scipy.sparse.linalg import LinearOperator, gmres

from ..errors import ConvergenceError, SceneError
from ..scene import Scene
from . import floquet
from .period_map import PeriodMap
from .shooting import flow_direction

MAX_CORRECTOR = 8
LOCATE_ITERATIONS = 8
#: a bifurcation is located when its defining function is below this
LOCATE_TOL = 1e-8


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

    def leading(self, family: str) -> complex:
        """Largest non-trivial multiplier of a family."""
        vals = [v for i, (v, f) in enumerate(self.multipliers) if f == family
                and i not in self.trivial]
        return max(vals, key=abs) if vals else 0.0

    @property
    def stable(self) -> bool:
        return all(abs(self.leading(f)) < 1.0 for f in ("in-plane", "out-of-plane"))

    def to_json(self) -> dict:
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
        ``fold``, ``period-doubling``, ``torus`` or ``out-of-plane``.
    value : float
        Parameter value.
    frequency_hz : float
    multiplier : complex or None
        The critical multiplier (None for a fold found from dp/ds).
    residual : float
        |defining function| at the located point.
    located : bool
        The secant iteration met `LOCATE_TOL`.
    """

    kind: str
    value: float
    frequency_hz: float
    multiplier: complex | None
    residual: float
    located: bool

    def to_json(self) -> dict:
        m = self.multiplier
        return {"kind": self.kind, "value": self.value, "frequency_hz": self.frequency_hz,
                "multiplier": None if m is None else [float(np.real(m)), float(np.imag(m))],
                "residual": self.residual, "located": self.located}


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

    def to_json(self) -> dict:
        return {"param": self.param, "points": [p.to_json() for p in self.points],
                "bifurcations": [b.to_json() for b in self.bifurcations],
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

    def _bordered_solve(self, b_T, b_p, c, last_row, rhs):
        n = self.pmap.size

        def matvec(z):
            z = np.asarray(z).ravel()
            out = np.empty(n + 2)
            out[:n] = self.pmap.tangent(z[:n]) - z[:n] + b_T * z[n] + b_p * z[n + 1]
            out[n] = c @ z[:n]
            out[n + 1] = last_row @ z
            return out

        op = LinearOperator((n + 2, n + 2), matvec=matvec, dtype=float)
        sol, info = gmres(op, rhs, rtol=1e-10, atol=0.0, restart=100, maxiter=4)
        if info < 0:
            raise ConvergenceError("orbits: the Krylov solve broke down", time=None,
                                   iteration=0, residual=float(np.max(np.abs(rhs))))
        return sol

    def tangent_at(self, u, previous):
        """Unit tangent (weighted norm) at a converged point, oriented along ``previous``."""
        n = self.pmap.size
        _, b_T, b_p, c = self._linearise(u)
        rhs = np.zeros(n + 2)
        rhs[n + 1] = 1.0
        t = self._bordered_solve(b_T, b_p, c, self.weights * previous, rhs)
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
            u = u + self._bordered_solve(b_T, b_p, c, self.weights * t, rhs)
        raise ConvergenceError("orbits: the corrector did not converge", time=None,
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
        from .cycle import _shapes
        shapes = _shapes(self.pmap, self.pmap.path)
        mid = shapes.shape[1] // 2
        amp = 0.5 * float(np.ptp(shapes[:, mid, 0]))
        return BranchPoint(p, T, amp, pairs, trivial, float(t[n + 1] * self.p_ref), iterations,
                           u.copy(), t.copy())


def continue_cycle(scene: Scene, param: str, to: float, *, nodes: int | None = None,
                   dt: float | None = None, first_step: float | None = None,
                   max_points: int = 40, families=("in-plane", "out-of-plane"),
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
    """
    from .cycle import periodic_orbit
    t_wall = time.perf_counter()
    if param not in ("follower_density", "tip_follower"):
        raise SceneError("param", f"{param!r}: allowed follower_density, tip_follower")
    p0 = float(getattr(scene.loads, param))
    if to == p0:
        raise SceneError("to", f"= {to:g} is the scene's own {param}; give another value")
    orbit = periodic_orbit(scene, nodes=nodes, dt=dt, check=False, families=(),
                           progress=progress)
    fine = orbit.fine
    T0 = fine.period
    p_ref = max(abs(p0), abs(to), 1e-300)
    cont = _Continuer(scene, param, fine.nodes, fine.steps, T0, p_ref, fine.shooting.state,
                     families)
    n = cont.pmap.size
    u = np.concatenate([fine.shooting.state, [1.0, p0 / p_ref]])
    direction = np.sign(to - p0)
    seed = np.zeros(n + 2)
    seed[n + 1] = direction
    t = cont.tangent_at(u, seed)
    points = [cont.point(u, t, fine.shooting.newton_iterations)]
    ds = (first_step or 0.02 * abs(to - p0)) / p_ref / max(abs(t[n + 1]), 1e-3)
    ds_min, ds_max = ds / 64, ds * 8
    stopped = "max_points"
    while len(points) < max_points:
        try:
            u_new, its = cont.correct(u + ds * t, t)
        except ConvergenceError:
            ds *= 0.5
            if ds < ds_min:
                stopped = "step too small"
                break
            continue
        t_new = cont.tangent_at(u_new, t)
        u, t = u_new, t_new
        points.append(cont.point(u, t, its))
        if progress:
            pt = points[-1]
            progress(f"orbits: {param} = {pt.value:.6g}, {1 / pt.period:.6g} Hz, "
                     f"{'stable' if pt.stable else 'unstable'}")
        if (points[-1].value - to) * direction >= 0:
            stopped = "reached"
            break
        ds = min(ds * 1.4, ds_max) if its <= 3 else (ds * 0.7 if its >= 6 else ds)
    bifs = _detect(cont, points, progress)
    return CycleBranch(param, points, bifs, fine.nodes, fine.steps,
                       time.perf_counter() - t_wall, stopped)


def _crossings(a: BranchPoint, b: BranchPoint):
    """(kind, family, defining-function name) of what happens between two branch points."""
    out = []
    if a.dp_ds * b.dp_ds < 0:
        out.append(("fold", None))
    for fam in ("in-plane", "out-of-plane"):
        ma, mb = abs(a.leading(fam)), abs(b.leading(fam))
        if (ma - 1.0) * (mb - 1.0) < 0:
            mu = b.leading(fam) if mb > 1 else a.leading(fam)
            if fam == "out-of-plane":
                kind = "out-of-plane"
            elif abs(np.imag(mu)) > 1e-6 * abs(mu):
                kind = "torus"
            elif np.real(mu) < 0:
                kind = "period-doubling"
            else:
                kind = "fold"
            out.append((kind, fam))
    return out


def _detect(cont: _Continuer, points: list, progress) -> list:
    bifs = []
    for a, b in zip(points[:-1], points[1:]):
        for kind, fam in _crossings(a, b):
            if kind == "fold" and fam == "in-plane" and a.dp_ds * b.dp_ds < 0:
                continue                     # the same fold, found from dp/ds
            bifs.append(_locate(cont, a, b, kind, fam))
            if progress:
                progress(f"orbits: {kind} at {bifs[-1].value:.8g}")
    return bifs


def _locate(cont: _Continuer, a: BranchPoint, b: BranchPoint, kind: str, fam) -> Bifurcation:
    """Secant iterations on the defining function along the branch between a and b."""
    n = cont.pmap.size

    def g(pt: BranchPoint) -> float:
        return pt.dp_ds if fam is None else abs(pt.leading(fam)) - 1.0

    u_a, u_b = a.state, b.state
    s_b = float(np.sqrt(np.sum(cont.weights * (u_b - u_a) ** 2)))
    s0, g0, s1, g1 = 0.0, g(a), s_b, g(b)
    best = a if abs(g0) < abs(g1) else b
    for _ in range(LOCATE_ITERATIONS):
        s = s1 - g1 * (s1 - s0) / (g1 - g0) if g1 != g0 else 0.5 * (s0 + s1)
        if not min(0.0, s_b) - 0.5 * s_b <= s <= 1.5 * s_b:
            s = 0.5 * (s0 + s1)
        try:
            u, its = cont.correct(u_a + s * a.tangent, a.tangent)
        except ConvergenceError:
            break
        t = cont.tangent_at(u, a.tangent)
        pt = cont.point(u, t, its)
        gs = g(pt)
        if abs(gs) < abs(g(best)):
            best = pt
        if abs(gs) < LOCATE_TOL:
            break
        s0, g0, s1, g1 = s1, g1, s, gs
    mu = None if fam is None else best.leading(fam)
    return Bifurcation(kind, best.value, 1.0 / best.period, mu, abs(g(best)),
                       abs(g(best)) < LOCATE_TOL)
