"""Critical loads: first loss of stability along a load, located on its defining system.

`critical_load` follows the least-stable trusted eigenvalue (`eigen.spectrum`) from zero load
upward, brackets the first load at which a trusted eigenvalue has a positive real part, narrows
the bracket by a few bisections, classifies the crossing and then solves the defining system of
that kind of point by Newton's method (quadratic convergence; the bisection only seeds it):

* ``hopf`` (damped or overdamped): (K + i w C - w^2 M) x = 0, c^H x = 1; unknowns x (complex),
  w, load.
* ``flutter`` (undamped, C = 0): mu = w^2 is a double, defective eigenvalue of K x = mu M x:
  (K - mu M) x = 0, (K - mu M) y = M x, c.x = 1, c.y = 0; unknowns x, y, mu, load.
* ``divergence`` / ``fold`` (real crossing): K x = 0, c.x = 1; unknowns x, load.  It is a fold
  when the static branch turns there (the load derivative of the static residual is not in the
  range of the Jacobian), a divergence otherwise.

The load derivatives of K and C (through the base state, which is re-solved by Newton at every
iterate) are central differences; an approximate Jacobian slows Newton but leaves its root exact.
The whole location is repeated at a finer resolution; the difference is the error estimate.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..errors import ConvergenceError, SceneError
from ..scene import Scene
from .base_state import BaseState, Discretization, equilibrium, load_scale, solve_at
from .eigen import default_refinement, drift, eigenvalues
from .linear import Operators, operators, time_scale

__all__ = ["CriticalPoint", "critical_load", "stability_boundary", "default_param"]

UNITS = {"tip_follower": "N", "follower_density": "N/m"}
KINDS = ("hopf", "flutter", "fold", "divergence")


def default_param(scene: Scene) -> str:
    """``tip_follower`` when the scene sets only that load, else ``follower_density``."""
    if scene.loads.tip_follower != 0.0 and scene.loads.follower_density == 0.0:
        return "tip_follower"
    return "follower_density"


@dataclass(frozen=True)
class CriticalPoint:
    """The first loss of stability of a scene's equilibrium along a load.

    Attributes
    ----------
    param : str
        ``tip_follower`` or ``follower_density``.
    value : float
        Critical load at the finer resolution (``units``).
    units : str
        ``"N"`` or ``"N/m"``.
    kind : str
        ``hopf``, ``flutter``, ``fold`` or ``divergence``.
    frequency : float
        Onset angular frequency (rad/s); 0 for a real crossing.
    error_estimate : float
        |value(N) - value(N_coarse)|, absolute, in ``units``.
    runtime_s : float
    N : int
        Chebyshev degree of ``value``.
    N_coarse : int
        The coarser degree of the refinement.
    value_coarse : float
    dimensionless : float
        value L^3/EI (follower_density) or value L^2/EI (tip_follower).
    newton_iterations : int
        Iterations of the defining-system Newton at N.
    residual : float
        Max-norm residual of the defining system at N.
    mode : ndarray, shape (5 (N+1),)
        Critical mode at N (complex for hopf).
    """

    param: str
    value: float
    units: str
    kind: str
    frequency: float
    error_estimate: float
    runtime_s: float
    N: int
    N_coarse: int
    value_coarse: float
    dimensionless: float
    newton_iterations: int
    residual: float
    mode: np.ndarray

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"kind must be one of {KINDS}, got {self.kind!r}")


class _Branch:
    """Base states and operators along one load (dimensionless p) at degree N, cached."""

    def __init__(self, scene: Scene, param: str, N: int, start: BaseState | None = None,
                 resample_only: bool = False):
        self.scene, self.param, self.N = scene, param, N
        self.scale = load_scale(scene, param)
        first = start if start is not None else equilibrium(scene, N=N)
        if first.N != N and resample_only:
            # e.g. a fold point, where the static Jacobian is singular and Newton is not used
            disc = Discretization(scene, N)
            first = _state_from(disc, self, disc.resample(first.u, first.N), None, first.params)
        elif first.N != N:
            first = solve_at(scene, {}, first, N=N)
        self.cache: dict[float, BaseState] = {first.params[param] / self.scale: first}

    def state(self, p: float) -> BaseState:
        if p in self.cache:
            return self.cache[p]
        near = min(self.cache, key=lambda k: abs(k - p))
        guess = self.cache[near]
        # natural-parameter Newton only: a failure means the branch ended at a fold, which the
        # caller locates (pseudo-arclength would silently move to another branch)
        st = solve_at(self.scene, {self.param: p * self.scale}, guess, N=self.N)
        if len(self.cache) > 64:
            self.cache.pop(next(iter(self.cache)))
        self.cache[p] = st
        return st

    def ops(self, p: float) -> Operators:
        return operators(self.scene, self.state(p))

    def dops(self, p: float) -> tuple[np.ndarray, np.ndarray]:
        """(dK/dp, dC/dp) by central differences."""
        h = 1e-6 * max(1.0, abs(p))
        a, b = self.ops(p + h), self.ops(p - h)
        return (a.K - b.K) / (2 * h), (a.C - b.C) / (2 * h)

    def static_dp(self, p: float) -> np.ndarray:
        st = self.state(p)
        disc = Discretization(self.scene, self.N)
        return disc.param_derivative(st.u, self.param, *disc.dimensionless(st.params))


def _newton(fun, z0: np.ndarray, *, tol: float = 1e-12, max_iter: int = 30):
    """Plain Newton on fun(z) -> (F, J); returns (z, iterations, max|F|)."""
    z = z0.copy()
    for it in range(1, max_iter + 1):
        F, J = fun(z)
        dz = np.linalg.solve(J, -F)
        z = z + dz
        if np.max(np.abs(dz)) < tol * max(1.0, np.max(np.abs(z))):
            F, _ = fun(z)
            return z, it, float(np.max(np.abs(F)))
    F, _ = fun(z)
    raise ConvergenceError("defining-system Newton did not converge", time=None,
                           iteration=max_iter, residual=float(np.max(np.abs(F))))


# -- defining systems --------------------------------------------------------------------------

def _hopf(branch: _Branch, x0: np.ndarray, w0: float, p0: float):
    n = x0.size
    c = x0 / np.vdot(x0, x0)

    def fun(z):
        x = z[:n] + 1j * z[n:2 * n]
        w, p = z[2 * n], z[2 * n + 1]
        o = branch.ops(p)
        dK, dC = branch.dops(p)
        A = o.K + 1j * w * o.C - w * w * o.M
        Ax = A @ x
        nrm = np.vdot(c, x) - 1.0
        F = np.concatenate([Ax.real, Ax.imag, [nrm.real, nrm.imag]])
        J = np.zeros((2 * n + 2, 2 * n + 2))
        J[:n, :n], J[n:2 * n, :n] = A.real, A.imag
        J[:n, n:2 * n], J[n:2 * n, n:2 * n] = -A.imag, A.real
        dw = (1j * o.C - 2 * w * o.M) @ x
        dp = (dK + 1j * w * dC) @ x
        J[:2 * n, 2 * n] = np.concatenate([dw.real, dw.imag])
        J[:2 * n, 2 * n + 1] = np.concatenate([dp.real, dp.imag])
        a = c.conj()
        J[2 * n, :n], J[2 * n, n:2 * n] = a.real, -a.imag
        J[2 * n + 1, :n], J[2 * n + 1, n:2 * n] = a.imag, a.real
        return F, J

    z0 = np.concatenate([x0.real, x0.imag, [w0, p0]])
    z, its, res = _newton(fun, z0)
    return {"p": z[-1], "frequency": abs(z[2 * n]), "mode": z[:n] + 1j * z[n:2 * n],
            "iterations": its, "residual": res, "w": z[2 * n]}


def _flutter(branch: _Branch, x0: np.ndarray, y0: np.ndarray, mu0: float, p0: float):
    n = x0.size
    c = x0 / (x0 @ x0)

    def fun(z):
        x, y, mu, p = z[:n], z[n:2 * n], z[2 * n], z[2 * n + 1]
        o = branch.ops(p)
        dK, _ = branch.dops(p)
        A = o.K - mu * o.M
        F = np.concatenate([A @ x, A @ y - o.M @ x, [c @ x - 1.0, c @ y]])
        J = np.zeros((2 * n + 2, 2 * n + 2))
        J[:n, :n] = A
        J[n:2 * n, :n] = -o.M
        J[n:2 * n, n:2 * n] = A
        J[:n, 2 * n] = -o.M @ x
        J[n:2 * n, 2 * n] = -o.M @ y
        J[:n, 2 * n + 1] = dK @ x
        J[n:2 * n, 2 * n + 1] = dK @ y
        J[2 * n, :n] = c
        J[2 * n + 1, n:2 * n] = c
        return F, J

    z, its, res = _newton(fun, np.concatenate([x0, y0, [mu0, p0]]))
    mu = z[2 * n]
    return {"p": z[-1], "frequency": float(np.sqrt(max(mu, 0.0))), "mode": z[:n], "y": z[n:2 * n],
            "mu": mu, "iterations": its, "residual": res}


def _real(branch: _Branch, x0: np.ndarray, p0: float):
    n = x0.size
    c = x0 / (x0 @ x0)

    def fun(z):
        x, p = z[:n], z[n]
        o = branch.ops(p)
        dK, _ = branch.dops(p)
        F = np.concatenate([o.K @ x, [c @ x - 1.0]])
        J = np.zeros((n + 1, n + 1))
        J[:n, :n] = o.K
        J[:n, n] = dK @ x
        J[n, :n] = c
        return F, J

    z, its, res = _newton(fun, np.concatenate([x0, [p0]]))
    p = z[-1]
    # fold or divergence: is the load derivative of the static residual in the range of K?
    K = branch.ops(p).K
    U, _, _ = np.linalg.svd(K)
    psi = U[:, -1]
    Rp = branch.static_dp(p)
    turning = abs(psi @ Rp) > 1e-6 * np.linalg.norm(Rp)
    return {"p": p, "frequency": 0.0, "mode": z[:n], "iterations": its, "residual": res,
            "kind": "fold" if turning else "divergence"}


def _fold(branch: _Branch, u0: np.ndarray, x0: np.ndarray, p0: float):
    """Limit point of the static branch: R(u, p) = 0, J(u, p) x = 0, c.x = 1 (unknowns u, x, p)."""
    disc = Discretization(branch.scene, branch.N)
    n = disc.size
    c = x0 / (x0 @ x0)
    k = {"follower_density": 0, "tip_follower": 1}[branch.param]
    pars = list(disc.dimensionless(branch.state(next(iter(branch.cache))).params))

    def args(p):
        a = list(pars)
        a[k] = p
        return a

    def fun(z):
        u, x, p = z[:n], z[n:2 * n], z[2 * n]
        a = args(p)
        J = disc.jacobian(u, *a)
        F = np.concatenate([disc.residual(u, *a), J @ x, [c @ x - 1.0]])
        G = np.zeros((2 * n + 1, 2 * n + 1))
        G[:n, :n] = J
        G[:n, 2 * n] = disc.param_derivative(u, branch.param, *a)
        G[n:2 * n, :n] = disc.jacobian_derivative(u, x, *a)
        G[n:2 * n, n:2 * n] = J
        G[n:2 * n, 2 * n] = disc.jacobian_param_derivative(u, x, branch.param, *a)
        G[2 * n, n:2 * n] = c
        return F, G

    z, its, res = _newton(fun, np.concatenate([u0, x0, [p0]]))
    p = z[2 * n]
    branch.cache[p] = _state_from(disc, branch, z[:n], p)
    return {"p": p, "frequency": 0.0, "mode": z[n:2 * n], "u": z[:n], "iterations": its,
            "residual": res, "kind": "fold"}


def _state_from(disc: Discretization, branch: _Branch, u: np.ndarray, p: float | None,
                params=None) -> BaseState:
    from .base_state import _make_state  # the fold point itself: no Newton at a singular J
    params = dict(branch.state(next(iter(branch.cache))).params if params is None else params)
    if p is not None:
        params[branch.param] = p * branch.scale
    q, P, e = disc.dimensionless(params)
    res = float(np.max(np.abs(disc.residual(u, q, P, e))))
    return _make_state(disc, u, params, res, 0)


def _fold_from(tracker: "_Tracker", p_a: float):
    """Seed and solve the fold system from the last equilibrium before the branch was lost."""
    branch = tracker.lo
    st = branch.state(p_a)
    K = branch.ops(p_a).K
    _, _, Vt = np.linalg.svd(K)
    return _fold(branch, st.u, Vt[-1], p_a)


# -- following the spectrum ------------------------------------------------------------------

class _Tracker:
    """Trusted spectra along a load, from two branches (N and the drift resolution N2)."""

    def __init__(self, scene: Scene, param: str, N: int, N2: int, drift_tol: float,
                 start: BaseState | None = None):
        self.scene = scene
        self.lo = _Branch(scene, param, N, start)
        self.hi = _Branch(scene, param, N2, self.lo.state(next(iter(self.lo.cache))))
        self.rate = 1.0 / time_scale(scene)
        self.drift_tol = drift_tol

    def spectrum(self, p: float):
        lam, V = eigenvalues(self.lo.ops(p))
        lam2, _ = eigenvalues(self.hi.ops(p), vectors=False)
        ok = drift(lam, lam2, self.rate) < self.drift_tol
        return lam[ok], V[:, ok]

    def growth(self, p: float):
        """(max Re lambda T, eigenvalue, mode) of the least-stable trusted eigenvalue."""
        lam, V = self.spectrum(p)
        if lam.size == 0:
            raise ConvergenceError("no trusted eigenvalue; raise numerics.chebyshev_points",
                                   time=None, iteration=0, residual=np.inf)
        k = int(np.argmax(lam.real + 1e-12 * np.abs(lam.imag) * self.rate))
        return lam[k].real / self.rate, lam[k], V[:, k]


def _unstable(g: float) -> bool:
    # growth rates are in units of 1/T; below ~1e-8 they are rounding of a neutral pair
    return g > 1e-7


def _locate(tracker: _Tracker, p_a: float, p_b: float, bisections: int = 6):
    """Narrow [p_a stable, p_b unstable], classify, and solve the defining system at N."""
    branch = tracker.lo
    for _ in range(bisections):
        mid = 0.5 * (p_a + p_b)
        if _unstable(tracker.growth(mid)[0]):
            p_b = mid
        else:
            p_a = mid
    g_a, lam_a, _ = tracker.growth(p_a)
    g_b, lam_b, x_b = tracker.growth(p_b)
    o = branch.ops(p_b)
    real_crossing = abs(lam_b.imag) < 1e-6 * max(abs(lam_b), tracker.rate)
    if real_crossing:
        x0 = _real_vector(x_b)
        return _real(branch, x0, p_a + (p_b - p_a) * (-g_a) / (g_b - g_a + 1e-300))
    if not o.damped:
        # undamped: the two real mu = w^2 that merge at the flutter point
        mu_b = -(lam_b ** 2)
        lam, V = tracker.spectrum(p_a)
        mu = -(lam ** 2)
        pos = np.flatnonzero(lam.imag > 0)
        pair = pos[np.argsort(np.abs(mu[pos] - mu_b.real))[:2]]
        m1, m2 = mu[pair].real
        gA, gB = (m1 - m2) ** 2, -4.0 * mu_b.imag ** 2
        p0 = p_a + (p_b - p_a) * gA / (gA - gB)
        mu0 = 0.5 * (m1 + m2)
        x0 = _real_vector(V[:, pair[0]])
        A = branch.ops(p0).K - mu0 * branch.ops(p0).M
        c = x0 / (x0 @ x0)
        rhs = np.concatenate([o.M @ x0, [0.0]])
        y0 = np.linalg.lstsq(np.vstack([A, c]), rhs, rcond=None)[0]
        out = _flutter(branch, x0, y0, mu0, p0)
        out["kind"] = "flutter"
        return out
    # Hopf: interpolate the crossing of the real part between the bracket ends
    p0 = p_a + (p_b - p_a) * (-g_a) / (g_b - g_a)
    out = _hopf(branch, x_b, abs(lam_b.imag), p0)
    out["kind"] = "hopf"
    return out


def _real_vector(v: np.ndarray) -> np.ndarray:
    """A complex mode of a real eigenvalue rotated to be real."""
    k = int(np.argmax(np.abs(v)))
    r = (v * np.exp(-1j * np.angle(v[k]))).real
    return r / np.linalg.norm(r)


def _refine(scene, param, N_fine, found, start: BaseState):
    """Re-solve a located point's defining system at another resolution from its solution."""
    branch = _Branch(scene, param, N_fine, start, resample_only=found["kind"] == "fold")
    disc = Discretization(scene, N_fine)
    N_from = (found["mode"].size // 5) - 1
    x0 = disc.resample(found["mode"], N_from)
    kind = found["kind"]
    if kind == "fold" and "u" in found:
        out = _fold(branch, disc.resample(found["u"], N_from), x0, found["p"])
    elif kind == "hopf":
        out = _hopf(branch, x0, found["w"], found["p"])
    elif kind == "flutter":
        out = _flutter(branch, x0, disc.resample(found["y"], N_from), found["mu"], found["p"])
    else:
        out = _real(branch, x0, found["p"])
    out["kind"] = kind if kind in ("hopf", "flutter") else out["kind"]
    return out


def critical_load(scene: Scene, param: str | None = None, *, N: int | None = None,
                  N_refine: int | None = None, step: float = 1.0, max_step: float = 8.0,
                  load_max: float = 2000.0, drift_tol: float = 1e-6) -> CriticalPoint:
    """First loss of stability of the scene's planar equilibrium as a follower load grows from 0.

    Parameters
    ----------
    scene : Scene
        The other load and the pre-stress are kept at the scene's values; ``param`` starts at 0.
    param : {"tip_follower", "follower_density"}, optional
        Default `default_param` (scene).
    N : int, optional
        Chebyshev degree of the search (default ``scene.numerics.chebyshev_points``).
    N_refine : int, optional
        Degree of the refinement that gives ``value`` and ``error_estimate`` (default
        ``N + 16``).
    step, max_step : float
        Initial and largest sweep steps in dimensionless load (L^3/EI or L^2/EI units); the
        step grows by 1.25 while stable.  An instability window narrower than the step can be
        missed.
    load_max : float
        Largest dimensionless load searched.
    drift_tol : float
        Trust threshold of the eigenvalue drift between N and 1.5 N.

    Returns
    -------
    CriticalPoint

    Raises
    ------
    ConvergenceError
        No loss of stability up to ``load_max``, or a Newton failure.
    """
    t0 = time.perf_counter()
    param = default_param(scene) if param is None else param
    if param not in UNITS:
        raise SceneError("param", f"must be tip_follower | follower_density, got {param!r}")
    N = scene.numerics.chebyshev_points if N is None else N
    N_refine = N + 16 if N_refine is None else N_refine
    scene0 = scene.with_values(**{f"loads.{param}": 0.0})
    tracker = _Tracker(scene0, param, N, default_refinement(N), drift_tol)
    p, h = 0.0, step
    g, _, _ = tracker.growth(p)
    if _unstable(g):
        raise ConvergenceError(f"the equilibrium is already unstable at {param} = 0", time=None,
                               iteration=0, residual=g)
    while True:
        p_new = p + h
        if p_new > load_max:
            raise ConvergenceError(f"stable up to {param} = {load_max * tracker.lo.scale:g} "
                                   f"{UNITS[param]}", time=None, iteration=0, residual=0.0)
        try:
            g_new, _, _ = tracker.growth(p_new)
        except ConvergenceError:
            # the static branch cannot be followed this far: shorten, and below a small step
            # take it as a limit point and solve the fold system from the last equilibrium
            if h > 1e-3 * max(1.0, p):
                h *= 0.25
                continue
            found = _fold_from(tracker, p)
            break
        if _unstable(g_new):
            found = _locate(tracker, p, p_new)
            break
        p, h = p_new, min(1.25 * h, max_step)
    start = tracker.lo.state(found["p"])
    fine = _refine(scene0, param, N_refine, found, start)
    scale = tracker.lo.scale
    return CriticalPoint(param=param, value=float(fine["p"] * scale), units=UNITS[param],
                         kind=fine["kind"], frequency=float(fine["frequency"]),
                         error_estimate=float(abs(fine["p"] - found["p"]) * scale),
                         runtime_s=time.perf_counter() - t0, N=N_refine, N_coarse=N,
                         value_coarse=float(found["p"] * scale), dimensionless=float(fine["p"]),
                         newton_iterations=int(found["iterations"]),
                         residual=float(found["residual"]), mode=found["mode"])


def stability_boundary(scene: Scene, param: str | None = None, second: str = "end_to_end",
                       values: Sequence[float] = (), *, N: int | None = None,
                       check: bool = True, **kwargs):
    """Critical load along a second parameter, by continuation of the critical point.

    The first value is found by `critical_load`; each next one by Newton on the same defining
    system from the previous solution, with the base state carried over by continuation in the
    second parameter.  When that fails, the kind changes, or (``check``) an eigenvalue is already
    unstable at 0.98 of the continued load, a full `critical_load` search is made instead.

    Parameters
    ----------
    scene : Scene
    param : str, optional
        Load, as in `critical_load`.
    second : str
        ``end_to_end`` (prestress) or the other load.
    values : sequence of float
        Values of the second parameter, in order (continuation follows this order).

    Returns
    -------
    value : ndarray, shape (k,)
        Critical loads (units of ``param``).
    kind : ndarray of str, shape (k,)
    frequency : ndarray, shape (k,)
        Onset angular frequencies (rad/s).
    """
    param = default_param(scene) if param is None else param
    key = {"end_to_end": "prestress.end_to_end", "follower_density": "loads.follower_density",
           "tip_follower": "loads.tip_follower"}[second]
    N = scene.numerics.chebyshev_points if N is None else N
    out_v, out_k, out_f = [], [], []
    prev = None
    for v in values:
        sc = scene.with_values(**{key: float(v)})
        cp = None
        if prev is not None:
            try:
                cp = _continue_point(sc, param, second, v, prev, N, check, **kwargs)
            except (ConvergenceError, np.linalg.LinAlgError):
                cp = None
        if cp is None:
            cp = critical_load(sc, param, N=N, **kwargs)
        prev = cp
        out_v.append(cp.value)
        out_k.append(cp.kind)
        out_f.append(cp.frequency)
    return np.array(out_v), np.array(out_k), np.array(out_f)


def _continue_point(sc: Scene, param: str, second: str, v: float, prev: CriticalPoint, N: int,
                    check: bool, N_refine: int | None = None, drift_tol: float = 1e-6, **_):
    if prev.kind not in ("hopf", "flutter", "divergence"):
        return None
    t0 = time.perf_counter()
    scene0 = sc.with_values(**{f"loads.{param}": 0.0})
    N_refine = N + 16 if N_refine is None else N_refine
    # base state at the new second-parameter value and the previous critical load
    start = equilibrium(scene0.with_values(**{f"loads.{param}": prev.value}), N=N)
    branch = _Branch(scene0, param, N, start)
    p_prev = prev.dimensionless
    x0 = Discretization(sc, N).resample(prev.mode, (prev.mode.size // 5) - 1)
    if prev.kind == "hopf":
        found = _hopf(branch, x0, prev.frequency, p_prev)
        found["kind"] = "hopf"
        if found["frequency"] < 1e-6 * prev.frequency:
            return None
    else:
        return None  # flutter/divergence continuation: fall back to the full search
    if check:
        tracker = _Tracker(scene0, param, N, default_refinement(N), drift_tol,
                           start=branch.state(found["p"]))
        if _unstable(tracker.growth(0.98 * found["p"])[0]):
            return None
    fine = _refine(scene0, param, N_refine, found, branch.state(found["p"]))
    scale = branch.scale
    return CriticalPoint(param=param, value=float(fine["p"] * scale), units=UNITS[param],
                         kind="hopf", frequency=float(fine["frequency"]),
                         error_estimate=float(abs(fine["p"] - found["p"]) * scale),
                         runtime_s=time.perf_counter() - t0, N=N_refine, N_coarse=N,
                         value_coarse=float(found["p"] * scale), dimensionless=float(fine["p"]),
                         newton_iterations=int(found["iterations"]),
                         residual=float(found["residual"]), mode=found["mode"])
