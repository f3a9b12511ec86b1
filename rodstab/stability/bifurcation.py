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

  When the natural-parameter branch cannot be followed further (Newton fails at ever smaller
  load steps) the fold system R(u, p) = 0, J(u, p) x = 0, c.x = 1 (unknowns u, x, p) is solved
  from the last equilibrium.

The load derivatives of K and C (through the base state, which is re-solved by Newton at every
iterate) are central differences; an approximate Jacobian slows Newton but leaves its root exact.
The whole location is repeated at a finer resolution; the difference is the error estimate.

Resolution.  Without an explicit N, `critical_load` picks the smallest degree of `AUTO_N`
(from ``numerics.chebyshev_points`` up) whose base state has a Chebyshev tail below `TAIL_TOL`
(`resolution`), and moves to the next degree when a search fails for lack of resolution (no
trusted eigenvalue, a Newton failure) or its error estimate exceeds ``rtol`` times the value.

Boundaries.  `boundary` continues the critical point in a second parameter (L_ee/L or the other
load): Newton on the same defining system (fold, Hopf or flutter) from the previous solution,
with a linear predictor from the last two, refinement at N + 16, and a check that every trusted
eigenvalue is stable at 0.98 of the continued load; a full search where any of that fails.
"""
from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..errors import ConvergenceError, NothingFound, SceneError, UnresolvedSpectrum
from ..files import PlainData
from ..model import UNITS, time_scale
from ..scene import Scene, require_determinate
from . import cheb
from .base_state import (BaseState, Discretization, equilibrium, load_path, load_scale,
                         secant_guess, solve_at)
from .eigen import TrustPolicy, default_refinement, eigenvalue_text, eigenvalues
from .eigen import mode as eigen_mode
from .defining import (drift_point, flutter_from_bracket, flutter_point, fold_system, hopf_point,
                       real_crossing, real_vector)
from .linear import Operators, operators

__all__ = ["CriticalPoint", "critical_load", "stability_boundary", "default_param", "Boundary",
           "boundary", "resolution", "coefficient_tail", "UnresolvedSpectrum", "NoInstability"]



KINDS = ("hopf", "flutter", "fold", "divergence", "drift")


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
        ``hopf``, ``flutter``, ``fold``, ``divergence`` or ``drift`` (a real eigenvalue through
        zero next to a symmetry's neutral mode, e.g. the rigid rotation of a pinned-free rod:
        onset of steady motion along the symmetry).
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
    rtol : float or None
        Relative accuracy asked of ``value`` (None: none asked, a fixed resolution).
    stable_at_zero : bool
        False when the equilibrium is already unstable with the load at zero: ``value`` is then
        0, ``kind`` that of the unstable eigenvalue (``divergence`` for a real one, ``hopf`` for
        a complex pair) and ``frequency`` its imaginary part.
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
    rtol: float | None = None
    stable_at_zero: bool = True

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"kind must be one of {KINDS}, got {self.kind!r}")

    @property
    def converged(self) -> bool:
        """Whether ``error_estimate`` meets ``rtol`` (True when no tolerance was asked)."""
        if self.rtol is None:
            return True
        return bool(self.error_estimate <= self.rtol * max(abs(self.value), 1e-300))

    def to_dict(self) -> dict:
        """The `rodstab critical` JSON keys."""
        return {"param": self.param, "value": self.value, "units": self.units,
                "kind": self.kind, "frequency": self.frequency,
                "error_estimate": self.error_estimate, "rtol": self.rtol,
                "converged": self.converged, "stable_at_zero": self.stable_at_zero,
                "runtime_s": self.runtime_s, "N": self.N}


class PlanarBranch:
    """In-plane perturbations: base states and operators along one load (dimensionless p) at
    degree N, cached.  A `rodstab.stability.defining.Branch`."""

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
        self.cache: dict[float, BaseState] = load_path(scene, param, N, first)

    def state(self, p: float) -> BaseState:
        if p in self.cache:
            return self.cache[p]
        guess = secant_guess(self.cache, p)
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


def _fold(branch: PlanarBranch, u0: np.ndarray, x0: np.ndarray, p0: float):
    """`fold_system` on a branch's scene and parameters; caches the fold state on the branch."""
    pars = branch.state(next(iter(branch.cache))).params
    out = fold_system(branch.scene, branch.param, branch.N, pars, u0, x0, p0)
    disc = Discretization(branch.scene, branch.N)
    branch.cache[out["p"]] = _state_from(disc, branch, out["u"], out["p"])
    return out


def _state_from(disc: Discretization, branch: PlanarBranch, u: np.ndarray, p: float | None,
                params=None) -> BaseState:
    from .base_state import _make_state  # the fold point itself: no Newton at a singular J
    params = dict(branch.state(next(iter(branch.cache))).params if params is None else params)
    if p is not None:
        params[branch.param] = p * branch.scale
    q, P, e = disc.dimensionless(params)
    res = float(np.max(np.abs(disc.residual(u, q, P, e))))
    return _make_state(disc, u, params, res, 0)


def _fold_from(tracker: "PlanarTracker", p_a: float):
    """Seed and solve the fold system from the last equilibrium before the branch was lost."""
    branch = tracker.lo
    st = branch.state(p_a)
    K = branch.ops(p_a).K
    _, _, Vt = np.linalg.svd(K)
    return _fold(branch, st.u, Vt[-1], p_a)


# -- following the spectrum ------------------------------------------------------------------

class PlanarTracker:
    """Trusted in-plane spectra along a load, from two branches (N and the drift resolution
    N2).  A `rodstab.stability.defining.Tracker`."""

    def __init__(self, scene: Scene, param: str, N: int, N2: int, drift_tol: float,
                 start: BaseState | None = None):
        self.scene = scene
        self.lo = PlanarBranch(scene, param, N, start)
        self.hi = PlanarBranch(scene, param, N2, self.lo.state(next(iter(self.lo.cache))))
        self.rate = 1.0 / time_scale(scene)
        self.drift_tol = drift_tol
        self.trust = TrustPolicy(drift_tol=drift_tol)
        self._memo: dict[float, np.ndarray] = {}
        self.resolved_once = False      # a full (N and N2) spectrum was computed
        # symmetry modes: eigenvalues exactly 0 at zero load (e.g. the rigid rotation about the
        # pin of a pinned-free rod, neutral at every follower load) are left out of the growth
        lam0, _ = self.spectrum(self.lo.state(next(iter(self.lo.cache))).params[param]
                                / self.lo.scale, vectors=False)
        self.neutral = int(np.sum(np.abs(lam0) < 1e-8 * self.rate))

    def spectrum(self, p: float, vectors: bool = True):
        if not vectors and p in self._memo:
            return self._memo[p], None
        lam, V = eigenvalues(self.lo.ops(p), vectors=vectors)
        lam2, _ = eigenvalues(self.hi.ops(p), vectors=False)
        ok = self.trust.trusted(lam, lam2, self.rate)
        self._memo[p] = lam[ok]
        return lam[ok], (None if V is None else V[:, ok])

    def growth(self, p: float):
        """(max Re lambda T, eigenvalue, mode) of the least-stable trusted eigenvalue."""
        screened = screened_growth(self, p)
        if screened is not None:
            return screened
        lam, _ = self.spectrum(p, vectors=False)
        self.resolved_once = True
        lam = _without_neutral(lam, self.neutral, self.rate)
        if lam.size == 0:
            raise UnresolvedSpectrum(f"no eigenvalue agrees between N = {self.lo.N} and "
                                     f"{self.hi.N} at {self.lo.param} = "
                                     f"{p * self.lo.scale:.6g} {UNITS[self.lo.param]} "
                                     f"(unresolved at this N)", N=self.lo.N)
        g = self.trust.growth(lam, lam, self.rate)
        k = int(np.argmax(g + 1e-12 * np.abs(lam.imag)))
        # the mode of that one eigenvalue only (all vectors cost as much as the spectrum)
        return g[k], lam[k], _LazyMode(self.lo, p, lam[k])


def screened_growth(tracker, p: float):
    """The tracker's growth at p from the spectrum at N alone, when that already settles it.

    A trusted growth is at most the largest (Re lambda - rounding guard |lambda|) / rate over
    all the eigenvalues at N (the trust test only removes eigenvalues, the confirmation at N2
    only lowers real parts).  When that bound is not growth the point is stable whatever N2
    says, and the N2 spectrum (3.4 times the cost at N2 = 1.5 N; its base state is still
    solved) is skipped; the bound is returned as the growth, with its eigenvalue and no mode
    (stable points need none).  Returns None, for the full test, when the bound shows growth
    or before the tracker has once checked its resolution (a first full test, which raises when
    nothing is trusted).
    """
    if not tracker.resolved_once:
        return None
    # the N2 branch is still followed through p (its base states continue from the nearest
    # one solved: skipping points would make a long jump near a fold land on another branch)
    tracker.hi.state(p)
    lam, _ = eigenvalues(tracker.lo.ops(p), vectors=False)
    lam = lam[not_neutral(lam, tracker.neutral, tracker.rate)]
    if lam.size == 0:
        return None
    g = tracker.trust.growth(lam, lam, tracker.rate)
    k = int(np.argmax(g))
    return None if is_unstable(g[k]) else (float(g[k]), lam[k], None)


def not_neutral(lam: np.ndarray, neutral: int, rate: float) -> np.ndarray:
    """Mask of lam without the ``neutral`` eigenvalues nearest 0 (those below 1e-6 rate): the
    symmetry modes, exactly neutral at every load."""
    keep = np.ones(lam.size, bool)
    if neutral and lam.size:
        near = np.argsort(np.abs(lam))[:neutral]
        keep[near[np.abs(lam[near]) < 1e-6 * rate]] = False
    return keep


def _without_neutral(lam: np.ndarray, neutral: int, rate: float) -> np.ndarray:
    """lam without the ``neutral`` eigenvalues nearest 0 (`not_neutral`)."""
    return lam[not_neutral(lam, neutral, rate)]


class _LazyMode:
    """The mode of one eigenvalue, computed when first used as an array."""

    def __init__(self, branch: PlanarBranch, p: float, lam: complex):
        self.branch, self.p, self.lam, self._v = branch, p, lam, None

    def __array__(self, dtype=None, copy=None):
        if self._v is None:
            self._v = eigen_mode(self.branch.ops(self.p), self.lam)
        return self._v if dtype is None else self._v.astype(dtype)


def is_unstable(g: float) -> bool:
    # growth rates are in units of 1/T; below ~1e-8 they are rounding of a neutral pair
    return g > 1e-7


def narrow_bracket(tracker, p_a: float, p_b: float, bisections: int):
    """Bisect [p_a stable, p_b unstable] on the tracker's growth rate; returns the new ends."""
    for _ in range(bisections):
        mid = 0.5 * (p_a + p_b)
        if is_unstable(tracker.growth(mid)[0]):
            p_b = mid
        else:
            p_a = mid
    return p_a, p_b


def _locate(tracker: PlanarTracker, p_a: float, p_b: float, bisections: int = 3):
    """Narrow [p_a stable, p_b unstable], classify, and solve the defining system at N."""
    branch = tracker.lo
    p_a, p_b = narrow_bracket(tracker, p_a, p_b, bisections)
    g_a, lam_a, _ = tracker.growth(p_a)
    g_b, lam_b, x_b = tracker.growth(p_b)
    x_b = np.asarray(x_b)
    o = branch.ops(p_b)
    is_real = abs(lam_b.imag) < 1e-6 * max(abs(lam_b), tracker.rate)
    if is_real and tracker.neutral:
        return drift_point(branch, tracker.neutral, tracker.rate, p_a, p_b)
    if is_real:
        x0 = real_vector(x_b)
        return real_crossing(branch, x0, p_a + (p_b - p_a) * (-g_a) / (g_b - g_a + 1e-300))
    if not o.damped:
        return flutter_from_bracket(branch, tracker, p_a, p_b, lam_b)
    # Hopf: interpolate the crossing of the real part between the bracket ends
    p0 = p_a + (p_b - p_a) * (-g_a) / (g_b - g_a)
    out = hopf_point(branch, x_b, abs(lam_b.imag), p0)
    out["kind"] = "hopf"
    return out


def _refine(scene, param, N_fine, found, start: BaseState):
    """Re-solve a located point's defining system at another resolution from its solution."""
    branch = PlanarBranch(scene, param, N_fine, start, resample_only=found["kind"] == "fold")
    disc = Discretization(scene, N_fine)
    N_from = (found["mode"].size // 5) - 1
    x0 = disc.resample(found["mode"], N_from)
    kind = found["kind"]
    if kind == "drift":
        p = found["p"]
        out = drift_point(branch, found["neutral"], 1.0 / time_scale(scene), p * (1 - 1e-4),
                     p * (1 + 1e-4))
    elif kind == "fold" and "u" in found:
        out = _fold(branch, disc.resample(found["u"], N_from), x0, found["p"])
    elif kind == "hopf":
        out = hopf_point(branch, x0, found["w"], found["p"])
    elif kind == "flutter":
        out = flutter_point(branch, x0, disc.resample(found["y"], N_from), found["mu"], found["p"])
    else:
        out = real_crossing(branch, x0, found["p"])
    out["kind"] = kind if kind in ("hopf", "flutter") else out["kind"]
    return out


#: relative rounding level of a located critical point: its defining system is solved to a
#: relative Newton step of 1e-12 with load derivatives by central differences
ROUNDING = 1e-11


def error_bar(p_fine: float, p_coarse: float, scale: float) -> float:
    """Absolute error estimate of a critical load located at two resolutions (dimensionless
    p_fine, p_coarse; ``scale`` per unit): their difference, never below `ROUNDING`."""
    return float(max(abs(p_fine - p_coarse), ROUNDING * abs(p_fine)) * scale)


#: Chebyshev degrees tried, in order, when the resolution is chosen automatically
AUTO_N = (24, 32, 40, 48, 56, 64, 80, 96)
#: largest trailing Chebyshev coefficient (relative) of the base state's theta for a chosen N
TAIL_TOL = 1e-9


class NoInstability(NothingFound):
    """A search that ended with a physical answer other than a critical point (stable up to the
    largest load searched, the branch ends first): no resolution change can alter that.  Its
    message is that answer alone."""

    def __str__(self) -> str:
        return self.args[0]


class UnstableAtRest(NoInstability):
    """The equilibrium is unstable before any follower load: no critical load exists.

    Attributes ``eigenvalue`` (rad/s, the least stable trusted one) and ``N`` (the resolution
    at which both it and its refinement show the instability), beside those of
    `ConvergenceError`.
    """

    def __init__(self, message: str, eigenvalue: complex, N: int):
        self.eigenvalue = complex(eigenvalue)
        self.N = N
        super().__init__(message)


#: relative accuracy `critical_load` aims at when neither N nor ``numerics.rtol`` is given
CRITICAL_RTOL = 1e-8


def spectral_numerics(scene: Scene, N: int | None, rtol: float | None) -> tuple[int | None, float]:
    """(N, rtol) of a spectral search: an explicit N, else the scene's ``chebyshev_points`` (None:
    chosen automatically); an explicit rtol, else ``numerics.rtol``, else `CRITICAL_RTOL`."""
    N = scene.numerics.chebyshev_points if N is None else N
    rtol = (scene.numerics.rtol or CRITICAL_RTOL) if rtol is None else rtol
    return N, rtol


def at_resolution(scene0: Scene, N: int | None, rtol: float, attempt):
    """``attempt(N) -> (CriticalPoint, extra)`` at a resolution that meets ``rtol``.

    With N given, one attempt at N.  Otherwise from `resolution` (scene0) up through `AUTO_N`
    while an attempt fails for lack of resolution (any `ConvergenceError` that is not a physical
    outcome, `NoInstability`) or its ``error_estimate`` exceeds ``rtol`` times its value.  When
    none meets ``rtol`` the attempt with the smallest estimate is returned (its ``converged``
    says so); the search stops early when the estimate stops shrinking (not halved from one
    successful degree to the next) or two finer degrees fail after a success.
    """
    if N is not None:
        return attempt(N)
    N = resolution(scene0)
    last_error: Exception | None = None
    best = None
    failures = 0           # failed attempts since the best one
    while N is not None:
        try:
            current = attempt(N)
        except (NoInstability, SceneError):
            raise
        except (ConvergenceError, np.linalg.LinAlgError) as exc:
            last_error = exc
            failures += 1
            if best is not None and failures >= 2:
                break      # two finer degrees fail where a coarser one succeeded
        else:
            err = current[0].error_estimate
            if err <= rtol * abs(current[0].value):
                return current
            if best is not None and err > 0.5 * best[0].error_estimate:
                # the estimate no longer shrinks with N (spectral convergence would cut it by
                # orders of magnitude): the error is not the resolution's, more N cannot help
                break
            best, failures = current, 0
        N = next_degree(N)
    if best is not None:
        return best
    if isinstance(last_error, np.linalg.LinAlgError):
        raise UnresolvedSpectrum(f"the stability operators stay singular up to "
                                 f"N = {AUTO_N[-1]}", N=AUTO_N[-1]) from None
    raise last_error


def check_determinate(scene: Scene) -> None:
    require_determinate(scene, ", so a critical follower load is not defined")


def coefficient_tail(state: BaseState, count: int = 4) -> float:
    """max |c_k| of the last ``count`` Chebyshev coefficients of theta, relative to max |c_k|
    (0 for a straight state): the resolution of a base state."""
    c = np.abs(cheb.coefficients(state.theta))
    top = c.max()
    return float(c[-count:].max() / top) if top > 1e-14 else 0.0


def resolution(scene: Scene, N0: int | None = None, tail_tol: float = TAIL_TOL) -> int:
    """Smallest degree of `AUTO_N` that is >= N0 (default ``numerics.chebyshev_points``) at which
    the scene's equilibrium has a `coefficient_tail` below ``tail_tol``."""
    N0 = scene.numerics.chebyshev_degree if N0 is None else N0
    candidates = [n for n in AUTO_N if n >= N0] or [N0]
    if candidates[0] != N0:
        candidates.insert(0, N0)
    for n in candidates:
        if coefficient_tail(equilibrium(scene, N=n)) < tail_tol:
            return n
    return candidates[-1]


def next_degree(N: int) -> int | None:
    """The next degree of `AUTO_N` above N (None past the last)."""
    bigger = [n for n in AUTO_N if n > N]
    return bigger[0] if bigger else None


def critical_load(scene: Scene, param: str | None = None, *, N: int | None = None,
                  N_refine: int | None = None, rtol: float | None = None, step: float = 1.0,
                  max_step: float = 8.0, load_max: float = 2000.0,
                  drift_tol: float = 1e-6) -> CriticalPoint:
    """First loss of stability of the scene's planar equilibrium as a follower load grows from 0.

    Parameters
    ----------
    scene : Scene
        The other load and the pre-stress are kept at the scene's values; ``param`` starts at 0.
        A rod held at both ends must be pre-buckled (``prestress.end_to_end < 1``): straight
        between two supports its axial force is indeterminate (SceneError).
    param : {"tip_follower", "follower_density"}, optional
        Default `default_param` (scene).
    N : int, optional
        Chebyshev degree of the search.  Default: chosen automatically - the smallest degree of
        `AUTO_N` from ``scene.numerics.chebyshev_points`` up whose base state is resolved
        (`resolution`), raised further while the search fails (no trusted eigenvalue, a Newton
        failure) or the error estimate exceeds ``rtol`` times the value.
    N_refine : int, optional
        Degree of the refinement that gives ``value`` and ``error_estimate`` (default
        ``N + 16``).
    rtol : float, optional
        Relative accuracy the automatic resolution aims at (default ``numerics.rtol``, else
        `CRITICAL_RTOL`).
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
    SceneError
        Both ends held at end_to_end = 1, or a bad ``param``.
    ConvergenceError
        No loss of stability up to ``load_max`` (`NoInstability`), or a failure at every
        resolution tried.
    """
    t0 = time.perf_counter()
    param = default_param(scene) if param is None else param
    if param not in UNITS:
        raise SceneError("param", f"must be tip_follower | follower_density, got {param!r}")
    check_determinate(scene)
    N, rtol = spectral_numerics(scene, N, rtol)
    opts = dict(step=step, max_step=max_step, load_max=load_max, drift_tol=drift_tol)
    return _critical_auto(scene, param, N, N_refine, rtol, t0, opts)[0]


def _critical_auto(scene: Scene, param: str, N: int | None, N_refine: int | None, rtol: float,
                   t0: float, opts: dict):
    """(CriticalPoint, coarse solution) with the automatic choice of N when N is None."""
    scene0 = scene.with_values(**{f"loads.{param}": 0.0})
    cp, found = at_resolution(scene0, N, rtol,
                              lambda n: _critical(scene0, param, n, N_refine, t0, **opts))
    return dataclasses.replace(cp, rtol=None if N is not None else rtol), found


def _critical(scene0: Scene, param: str, N: int, N_refine: int | None, t0: float, *, step: float,
              max_step: float, load_max: float, drift_tol: float):
    """`critical_load` at a fixed resolution; also returns the coarse defining-system solution."""
    N_refine = N + 16 if N_refine is None else N_refine
    tracker = PlanarTracker(scene0, param, N, default_refinement(N), drift_tol)
    p, h = 0.0, step
    g, lam0, _ = tracker.growth(p)
    if is_unstable(g):
        raise UnstableAtRest(f"the equilibrium is already unstable (in its plane) at {param} = 0: "
                             f"eigenvalue {eigenvalue_text(lam0)}", lam0, N)
    while True:
        p_new = p + h
        if p_new > load_max:
            raise NoInstability(f"stable up to {param} = {load_max * tracker.lo.scale:g} "
                                f"{UNITS[param]}")
        try:
            g_new, _, _ = tracker.growth(p_new)
        except UnresolvedSpectrum:
            raise
        except ConvergenceError:
            # the static branch cannot be followed this far: shorten, and below a small step
            # take it as a limit point and solve the fold system from the last equilibrium
            if h > 1e-3 * max(1.0, p):
                h *= 0.25
                continue
            found = _fold_from(tracker, p)
            break
        if is_unstable(g_new):
            found = _locate(tracker, p, p_new)
            break
        p, h = p_new, min(1.25 * h, max_step)
    start = tracker.lo.state(found["p"])
    fine = _refine(scene0, param, N_refine, found, start)
    cp = _point(param, tracker.lo.scale, found, fine, N, N_refine, t0)
    return cp, found


def _point(param, scale, found, fine, N, N_refine, t0) -> CriticalPoint:
    return CriticalPoint(param=param, value=float(fine["p"] * scale), units=UNITS[param],
                         kind=fine["kind"], frequency=float(fine["frequency"]),
                         error_estimate=error_bar(fine["p"], found["p"], scale),
                         runtime_s=time.perf_counter() - t0, N=N_refine, N_coarse=N,
                         value_coarse=float(found["p"] * scale), dimensionless=float(fine["p"]),
                         newton_iterations=int(found["iterations"]),
                         residual=float(found["residual"]), mode=found["mode"])


_SEARCH = dict(step=1.0, max_step=8.0, load_max=2000.0)

SECOND_KEYS = {"end_to_end": "prestress.end_to_end", "follower_density": "loads.follower_density",
               "tip_follower": "loads.tip_follower"}


@dataclass(frozen=True)
class Boundary(PlainData):
    """A critical load along a second parameter (`boundary`).

    Attributes
    ----------
    param, second : str
        The load and the second parameter.
    values : ndarray, shape (k,)
        Second-parameter values.
    points : tuple of CriticalPoint, length k
    method : tuple of str
        ``search`` (a full `critical_load`) or ``continued`` (Newton on the defining system from
        the previous point) for each point.
    checked_growth : ndarray, shape (k,)
        Largest trusted growth rate (1/s) at 0.98 of each continued critical load (NaN where not
        checked): negative means stable just below, as a first loss of stability requires.
    runtime_s : float
    """

    param: str
    second: str
    values: np.ndarray
    points: tuple
    method: tuple
    checked_growth: np.ndarray
    runtime_s: float

    @property
    def value(self) -> np.ndarray:
        return np.array([cp.value for cp in self.points])

    @property
    def kind(self) -> np.ndarray:
        return np.array([cp.kind for cp in self.points])

    @property
    def frequency(self) -> np.ndarray:
        return np.array([cp.frequency for cp in self.points])

    @property
    def error_estimate(self) -> np.ndarray:
        return np.array([cp.error_estimate for cp in self.points])


def boundary(scene: Scene, param: str | None = None, second: str = "end_to_end",
             values: Sequence[float] = (), *, N: int | None = None,
             N_refine: int | None = None, check: bool = True, rtol: float | None = None,
             drift_tol: float = 1e-6, **kwargs) -> Boundary:
    """Critical load along a second parameter, by continuation of the critical point.

    The first value is found by `critical_load`.  Each next one is found by Newton on the same
    defining system (fold: static equations, null vector and load; Hopf: complex mode, frequency
    and load) from the previous solution, extrapolated linearly from the last two; it is refined
    at N + 16 for the error estimate, and N is raised (see `AUTO_N`) while that estimate exceeds
    ``rtol`` (only when N is not given).  When the continuation fails, or (``check``) a trusted
    eigenvalue is already unstable at 0.98 of the continued load (another instability came
    first), a full `critical_load` search is made instead.

    Parameters
    ----------
    scene : Scene
    param : str, optional
        Load, as in `critical_load`.
    second : str
        ``end_to_end`` (prestress) or the other load.
    values : sequence of float
        Values of the second parameter, in order (continuation follows this order).
    N : int, optional
        Fixed Chebyshev degree; default automatic (as in `critical_load`).
    N_refine : int, optional
        Refinement degree of the full searches (continued points refine at N + 16).
    **kwargs
        ``step``, ``max_step``, ``load_max`` of the full searches (`critical_load`).

    Returns
    -------
    Boundary
    """
    t0 = time.perf_counter()
    param = default_param(scene) if param is None else param
    if second not in SECOND_KEYS or second == param:
        allowed = " | ".join(k for k in SECOND_KEYS if k != param)
        raise SceneError("second", f"must be one of {allowed}, got {second!r}")
    N, rtol = spectral_numerics(scene, N, rtol)
    auto = N is None
    points, methods, checked = [], [], []
    prev = None     # (CriticalPoint, coarse solution dict, N) of the last point
    history = []    # (value, coarse solution) at the current N, for the linear predictor
    for v in values:
        sc = scene.with_values(**{SECOND_KEYS[second]: float(v)})
        check_determinate(sc)
        cp, found, g = None, None, np.nan
        if prev is not None:
            try:
                cp, found, g = _continue(sc, param, second, float(v), prev, history, check,
                                         rtol if auto else None, drift_tol)
            except (ConvergenceError, np.linalg.LinAlgError):
                cp = None
        if cp is None:
            cp, found = _critical_auto(sc, param, N, N_refine, rtol, time.perf_counter(),
                                       dict(drift_tol=drift_tol, **{**_SEARCH, **kwargs}))
            methods.append("search")
            history = []
        else:
            methods.append("continued")
        if prev is not None and prev[2] != cp.N_coarse:
            history = []
        history.append((float(v), found))
        history = history[-2:]
        prev = (cp, found, cp.N_coarse)
        points.append(cp)
        checked.append(g)
    return Boundary(param=param, second=second, values=np.asarray(values, float),
                    points=tuple(points), method=tuple(methods), checked_growth=np.array(checked),
                    runtime_s=time.perf_counter() - t0)


def stability_boundary(scene: Scene, param: str | None = None, second: str = "end_to_end",
                       values: Sequence[float] = (), *, N: int | None = None,
                       check: bool = True, **kwargs):
    """`boundary` as three arrays: (value (units of param), kind, frequency (rad/s))."""
    b = boundary(scene, param, second, values, N=N, check=check, **kwargs)
    return b.value, b.kind, b.frequency


def _continue(sc: Scene, param: str, second: str, v: float, prev, history, check: bool,
              rtol: float | None, drift_tol: float):
    """Continue the previous critical point to the second-parameter value v; (cp, found, g)."""
    t0 = time.perf_counter()
    cp_prev, found_prev, N = prev
    scene0 = sc.with_values(**{f"loads.{param}": 0.0})
    scale = load_scale(sc, param)
    kind = cp_prev.kind
    if kind not in ("fold", "hopf", "flutter"):
        return None, None, np.nan

    def predict(key):
        if len(history) == 2 and key in history[0][1] and history[0][1][key] is not None:
            (v0, f0), (v1, f1) = history
            a = (v - v1) / (v1 - v0)
            return f1[key] + a * (f1[key] - f0[key])
        return found_prev[key]

    def solve_at_N(N_, guess):
        disc = Discretization(sc, N_)
        N_from = guess["mode"].size // 5 - 1
        x0 = disc.resample(guess["mode"], N_from) if N_from != N_ else guess["mode"]
        if kind == "fold":
            u0 = disc.resample(guess["u"], N_from) if N_from != N_ else guess["u"]
            pars = {"follower_density": sc.loads.follower_density,
                    "tip_follower": sc.loads.tip_follower, "end_to_end": sc.prestress.end_to_end}
            return fold_system(scene0, param, N_, pars, u0, np.real(x0), guess["p"])
        start = equilibrium(sc.with_values(**{f"loads.{param}": guess["p"] * scale}), N=N_)
        branch = PlanarBranch(scene0, param, N_, start)
        if kind == "flutter":
            y0 = disc.resample(guess["y"], N_from) if N_from != N_ else guess["y"]
            out = flutter_point(branch, x0, y0, guess["mu"], guess["p"])
        else:
            out = hopf_point(branch, x0, guess["w"], guess["p"])
        out["kind"] = kind
        return out

    guess = {key: predict(key) for key in ("p", "mode", "u", "w", "y", "mu") if key in found_prev}
    found = solve_at_N(N, guess)
    if kind in ("hopf", "flutter") and found["frequency"] < 1e-6 * cp_prev.frequency:
        return None, None, np.nan  # the pair reached zero frequency: another kind of point
    while True:
        fine = solve_at_N(N + 16, found)
        fine["kind"] = found["kind"]
        err = abs(fine["p"] - found["p"])
        if rtol is None or err <= rtol * abs(fine["p"]) or next_degree(N) is None:
            break
        N = next_degree(N)
        found = solve_at_N(N, found)
    g = np.nan
    if check:
        below = equilibrium(sc.with_values(**{f"loads.{param}": 0.98 * found["p"] * scale}), N=N)
        from .eigen import spectrum
        sp = spectrum(sc, below, drift_tol=drift_tol)
        lam = sp.trusted_eigenvalues
        if lam.size == 0:
            return None, None, np.nan
        g = float(lam.real.max())
        if is_unstable(g / sp.rate):
            return None, None, g
    return _point(param, scale, found, fine, N, N + 16, t0), found, g
