"""Planar static equilibria of a scene by Chebyshev collocation, Newton and continuation.

Model (dimensionless: lengths in L, forces in EI/L^2, s in [0, 1])
-----------------------------------------------------------------
Unknowns on the N + 1 Chebyshev points: tangent angle theta, position (x, z) and the internal
force n = (nx, nz) in inertial components (the force of the part beyond s on the part before s).
With a3 = (sin theta, cos theta) and the compressive follower density F = -q a3,

    theta'' + nx cos(theta) - nz sin(theta) = 0        (moment:  EI kappa2' + f1 = 0)
    x' - sin(theta) = 0,    z' - cos(theta) = 0        (inextensible, unshearable)
    nx' - q sin(theta) = 0, nz' - q cos(theta) = 0     (force:   n' + F = 0)

with q = F L^3 / EI.  Body components are f1 = n . a1 = nx cos - nz sin (shear) and
f3 = n . a3 = nx sin + nz cos (tension).  End conditions (three per end):

    clamped: theta = 0, x = 0, z = 0 (left) or z = end_to_end (right)
    pinned:  theta' = 0 and the same positions
    free:    theta' = 0, n = 0 (left) or n(1) = -P a3(1) (right), P = tip_follower L^2 / EI

The two theta conditions replace the theta-equation rows at the two ends; the two other
conditions of the left end replace the x- and z-equation rows at s = 0 and those of the right end
replace the nx- and nz-equation rows at s = 1.  The residual of the dynamics (``linear.py``) uses
the same rows, so the stiffness operator of the stability problem is minus this Jacobian.
"""
from __future__ import annotations

import dataclasses
import functools
import warnings
from dataclasses import dataclass, field
from typing import Mapping

import numpy as np
import scipy.linalg as sla
import scipy.special as ssp

from ..errors import ConvergenceError, SceneError
from ..files import PlainData
from ..model import LOADS, in_plane_ends
from ..model import load_scale as model_load_scale
from ..scene import Scene, require_untwisted
from . import cheb

__all__ = ["BaseState", "Discretization", "equilibrium", "continuation", "solve_at",
           "PARAMETERS", "load_scale"]

#: continuation parameters and their dimensionless scale exponent (value * L**k / EI)
PARAMETERS = {**{k: v.exponent for k, v in LOADS.items()}, "end_to_end": None}


def load_scale(scene: Scene, param: str) -> float:
    """Dimensional value of one unit of the dimensionless parameter (EI/L^3, EI/L^2 or 1)."""
    if param not in PARAMETERS:
        raise SceneError("param", f"must be one of {' | '.join(PARAMETERS)}, got {param!r}")
    if PARAMETERS[param] is None:
        return 1.0
    return model_load_scale(scene, param)


@functools.lru_cache(maxsize=32)
def _grid(N: int):
    """Points, D, D^2 and Clenshaw-Curtis weights on [0, 1] (cached, read-only: a load sweep
    builds thousands of discretisations of a handful of degrees)."""
    s = cheb.points(N, 1.0)
    D = cheb.diff_matrix(N, 1.0)
    out = (s, D, D @ D, cheb.clenshaw_curtis_weights(N, 1.0))
    for a in out:
        a.setflags(write=False)
    return out


@functools.lru_cache(maxsize=32)
def _dense(N: int):
    """Interpolation from the N grid to 8 N + 1 equispaced points of [0, 1] (cached)."""
    P = cheb.interp_matrix(N, 1.0, np.linspace(0.0, 1.0, 8 * N + 1))
    P.setflags(write=False)
    return P


class Discretization:
    """Collocation operators and row layout for one scene's ends at N Chebyshev intervals.

    Unknown and row vectors are five blocks of N + 1: theta, x, z, nx, nz (dimensionless).
    """

    BLOCKS = ("theta", "x", "z", "nx", "nz")

    def __init__(self, scene: Scene, N: int):
        if N < 8:
            raise SceneError("numerics.chebyshev_points", f"must be >= 8, got {N}")
        self.scene = scene
        self.N = N
        self.n1 = N + 1
        self.size = 5 * self.n1
        self.s, self.D, self.D2, self.w = _grid(N)
        n1 = self.n1
        self.sl = {b: slice(k * n1, (k + 1) * n1) for k, b in enumerate(self.BLOCKS)}
        # rows overwritten by end conditions (see module docstring)
        self.bc_rows = np.array([0, N, n1, 2 * n1, 3 * n1 + N, 4 * n1 + N])
        # the planar problem sees a hinge (free to turn in the plane) as a pin
        self.left_end, self.right_end = in_plane_ends(scene)

    # -- helpers ---------------------------------------------------------------------------------
    def split(self, u: np.ndarray):
        """The five fields (theta, x, z, nx, nz) of a state vector, each (N+1,)."""
        return [u[self.sl[b]] for b in self.BLOCKS]

    def pack(self, theta, x, z, nx, nz) -> np.ndarray:
        return np.concatenate([theta, x, z, nx, nz])

    def dimensionless(self, params: Mapping[str, float]) -> tuple[float, float, float]:
        """(q, P, e) from dimensional parameter values."""
        return (params["follower_density"] / load_scale(self.scene, "follower_density"),
                params["tip_follower"] / load_scale(self.scene, "tip_follower"),
                params["end_to_end"])

    # -- residual and Jacobian ---------------------------------------------------------------------
    def _bc(self, u, q, P, e):
        """End-condition residuals (6,) and their gradient rows (6, size)."""
        N = self.N
        th, x, z, nx, nz = self.split(u)
        r = np.zeros(6)
        G = np.zeros((6, self.size))
        col = {b: self.sl[b].start for b in self.BLOCKS}
        # theta conditions
        for k, (cond, i) in enumerate(((self.left_end, 0), (self.right_end, N))):
            if cond.clamps:
                r[k] = th[i]
                G[k, col["theta"] + i] = 1.0
            else:  # pinned or free: zero moment
                r[k] = self.D[i] @ th
                G[k, self.sl["theta"]] = self.D[i]
        # left end, two rows
        if self.left_end.held:
            r[2], r[3] = x[0], z[0]
            G[2, col["x"]] = G[3, col["z"]] = 1.0
        else:
            r[2], r[3] = nx[0], nz[0]
            G[2, col["nx"]] = G[3, col["nz"]] = 1.0
        # right end, two rows
        if self.right_end.held and self.left_end.held and e >= 1.0:
            # straight between supports: z(1) = 1 holds by inextensibility, and the axial
            # reaction is indeterminate; fix it by a stress-free left end, nz(0) = 0
            r[4], r[5] = x[N], nz[0]
            G[4, col["x"] + N] = G[5, col["nz"]] = 1.0
        elif self.right_end.held:
            r[4], r[5] = x[N], z[N] - e
            G[4, col["x"] + N] = G[5, col["z"] + N] = 1.0
        else:
            c, s_ = np.cos(th[N]), np.sin(th[N])
            r[4], r[5] = nx[N] + P * s_, nz[N] + P * c
            G[4, col["nx"] + N] = G[5, col["nz"] + N] = 1.0
            G[4, col["theta"] + N] = P * c
            G[5, col["theta"] + N] = -P * s_
        return r, G

    def residual(self, u: np.ndarray, q: float, P: float, e: float) -> np.ndarray:
        """Collocation residual, shape (size,)."""
        th, x, z, nx, nz = self.split(u)
        c, s_ = np.cos(th), np.sin(th)
        D = self.D
        R = np.concatenate([self.D2 @ th + nx * c - nz * s_, D @ x - s_, D @ z - c,
                            D @ nx - q * s_, D @ nz - q * c])
        R[self.bc_rows] = self._bc(u, q, P, e)[0]
        return R

    def jacobian(self, u: np.ndarray, q: float, P: float, e: float) -> np.ndarray:
        """Jacobian dR/du, shape (size, size)."""
        th, x, z, nx, nz = self.split(u)
        c, s_ = np.cos(th), np.sin(th)
        n1, D = self.n1, self.D
        f3 = nx * s_ + nz * c
        # assembled in place (np.block costs more than the arithmetic at these sizes)
        J = np.zeros((self.size, self.size))
        d = np.arange(n1)
        T, X, Zc, NX, NZ = (k * n1 for k in range(5))
        J[:n1, :n1] = self.D2
        J[T + d, T + d] -= f3
        J[T + d, NX + d] = c
        J[T + d, NZ + d] = -s_
        for row, coef in ((X, -c), (Zc, s_), (NX, -q * c), (NZ, q * s_)):
            J[row + d, T + d] = coef
            J[row:row + n1, row:row + n1] = D
        J[self.bc_rows] = self._bc(u, q, P, e)[1]
        return J

    def jacobian_derivative(self, u: np.ndarray, v: np.ndarray, q: float, P: float,
                            e: float) -> np.ndarray:
        """d(J(u) v)/du, shape (size, size): the second derivative of R along v."""
        th, x, z, nx, nz = self.split(u)
        vt, vx, vz, vnx, vnz = self.split(v)
        c, s_ = np.cos(th), np.sin(th)
        n1 = self.n1
        H = np.zeros((self.size, self.size))
        d = np.arange(n1)
        T, NX, NZ = self.sl["theta"].start, self.sl["nx"].start, self.sl["nz"].start
        H[T + d, T + d] = -(nx * c - nz * s_) * vt - s_ * vnx - c * vnz
        H[T + d, NX + d] = -s_ * vt
        H[T + d, NZ + d] = -c * vt
        for k, coef in enumerate((s_ * vt, c * vt, q * s_ * vt, q * c * vt), start=1):
            H[k * n1 + d, T + d] = coef
        H[self.bc_rows] = 0.0
        if self.right_end.free:
            N = self.N
            H[self.bc_rows[4], T + N] = -P * s_[N] * vt[N]
            H[self.bc_rows[5], T + N] = -P * c[N] * vt[N]
        return H

    def jacobian_param_derivative(self, u: np.ndarray, v: np.ndarray, param: str, q: float,
                                  P: float, e: float) -> np.ndarray:
        """d(J(u) v)/d(param), shape (size,)."""
        th = self.split(u)[0]
        vt = self.split(v)[0]
        out = np.zeros(self.size)
        distributed = param in LOADS and LOADS[param].distributed
        if distributed:
            out[self.sl["nx"]] = -np.cos(th) * vt
            out[self.sl["nz"]] = np.sin(th) * vt
            out[self.bc_rows] = 0.0
        elif param in LOADS and self.right_end.free:
            out[self.bc_rows[4]] = np.cos(th[-1]) * vt[-1]
            out[self.bc_rows[5]] = -np.sin(th[-1]) * vt[-1]
        return out

    def param_derivative(self, u: np.ndarray, param: str, q: float, P: float, e: float) -> np.ndarray:
        """dR/d(dimensionless param), shape (size,)."""
        th = self.split(u)[0]
        out = np.zeros(self.size)
        if param in LOADS and LOADS[param].distributed:
            out[self.sl["nx"]] = -np.sin(th)
            out[self.sl["nz"]] = -np.cos(th)
            out[self.bc_rows] = 0.0
        elif param in LOADS:  # the tip load
            if self.right_end.free:
                out[self.bc_rows[4]] = np.sin(th[-1])
                out[self.bc_rows[5]] = np.cos(th[-1])
        elif param == "end_to_end":
            if self.right_end.held:
                out[self.bc_rows[5]] = -1.0
        else:
            raise SceneError("param", f"must be one of {' | '.join(PARAMETERS)}, got {param!r}")
        return out

    def resample(self, u: np.ndarray, N_from: int) -> np.ndarray:
        """A state vector given on an N_from grid, interpolated onto this grid."""
        P = cheb.interp_matrix(N_from, 1.0, self.s)
        return np.concatenate([P @ f for f in np.split(u, 5)])


@dataclass(frozen=True)
class BaseState(PlainData):
    """A planar static equilibrium on a Chebyshev grid (SI units).

    Attributes
    ----------
    s : ndarray, shape (N+1,)
        Arc length (m), Chebyshev-Lobatto points from 0 to L.
    theta : ndarray, shape (N+1,)
        Tangent angle (rad), a3 = (sin theta, 0, cos theta).
    x, z : ndarray, shape (N+1,)
        Position (m) in the (e1, e3) plane.
    f1, f3 : ndarray, shape (N+1,)
        Internal force in body components (N): shear and tension (negative = compression).
    kappa2 : ndarray, shape (N+1,)
        Curvature theta' (1/m).
    nx, nz : ndarray, shape (N+1,)
        Internal force in inertial components (N).
    compression : float
        Magnitude of the internal force along the chord at s = 0 (N).
    max_deflection : float
        Largest distance of the centreline from its chord (m).
    params : Mapping[str, float]
        follower_density (N/m), tip_follower (N), end_to_end (-) of this state.
    N : int
        Chebyshev degree.
    residual : float
        Max-norm of the dimensionless collocation residual.
    newton_iterations : int
        Newton iterations of the last solve.
    u : ndarray, shape (5 (N+1),)
        Dimensionless state vector (theta, x/L, z/L, nx L^2/EI, nz L^2/EI), for reuse as a guess.
    """

    s: np.ndarray
    theta: np.ndarray
    x: np.ndarray
    z: np.ndarray
    f1: np.ndarray
    f3: np.ndarray
    kappa2: np.ndarray
    nx: np.ndarray
    nz: np.ndarray
    compression: float
    max_deflection: float
    params: Mapping[str, float]
    N: int
    residual: float
    newton_iterations: int
    u: np.ndarray = field(repr=False)

    def interpolation(self, s) -> np.ndarray:
        """The matrix that evaluates a field given on this state's points (theta, a mode's
        block, ...) at the arc lengths ``s`` (m): the collocation polynomial, not the polygon."""
        from . import cheb
        return cheb.interp_matrix(self.s.size - 1, self.s[-1], np.asarray(s, dtype=float))


def _params_of(scene: Scene) -> dict[str, float]:
    return {"follower_density": scene.loads.follower_density,
            "tip_follower": scene.loads.tip_follower,
            "end_to_end": scene.prestress.end_to_end}


def _make_state(disc: Discretization, u: np.ndarray, params: Mapping[str, float],
                residual: float, iterations: int) -> BaseState:
    rod = disc.scene.rod
    L, EI = rod.length, rod.EI2
    Fs = EI / L ** 2
    th, x, z, nx, nz = disc.split(u)
    c, s_ = np.cos(th), np.sin(th)
    chord = np.array([x[-1] - x[0], z[-1] - z[0]])
    norm = np.hypot(*chord)
    chord = chord / norm if norm > 0 else np.array([0.0, 1.0])
    compression = abs(nx[0] * chord[0] + nz[0] * chord[1]) * Fs
    # distance from the chord line through r(0), maximised over the interpolant (not only the
    # Chebyshev points: under a follower load the peak lies between them)
    dev = _max_abs((x - x[0]) * chord[1] - (z - z[0]) * chord[0])
    return BaseState(s=disc.s * L, theta=th.copy(), x=x * L, z=z * L, f1=(nx * c - nz * s_) * Fs,
                     f3=(nx * s_ + nz * c) * Fs, kappa2=(disc.D @ th) / L, nx=nx * Fs, nz=nz * Fs,
                     compression=float(compression), max_deflection=float(dev * L),
                     params=dict(params), N=disc.N, residual=float(residual),
                     newton_iterations=iterations, u=u.copy())


def _max_abs(g: np.ndarray) -> float:
    """Largest |p| over [0, 1] of the interpolant p of samples g on the Chebyshev points:
    the best of 8 N + 1 equispaced values, polished by Newton on p' = 0 (p', p'' from the
    Chebyshev coefficients)."""
    N = g.size - 1
    if not np.any(g):
        return 0.0
    vals = _dense(N) @ g
    j = int(np.argmax(np.abs(vals)))
    best = abs(vals[j])
    if 0 < j < vals.size - 1:
        C = np.polynomial.chebyshev
        c = cheb.coefficients(g)
        c1 = C.chebder(c)
        c2 = C.chebder(c1)
        x = 2.0 * j / (vals.size - 1) - 1.0
        for _ in range(4):
            d2 = C.chebval(x, c2)
            if d2 == 0.0:
                break
            x = min(1.0, max(-1.0, x - C.chebval(x, c1) / d2))
        best = max(best, abs(C.chebval(x, c)))
    return float(best)


#: the chord iteration keeps its factorisation while each step is at most this fraction of
#: the one before (linear convergence at that rate or better), and refactors at the iterate
#: when it is not
CHORD_RATE = 0.2
#: Newton gives up after this many fresh-Jacobian steps no shorter than an earlier step
STALLS = 4


class _Chord:
    """The LU factors of the Jacobian at one iterate, or least squares where it is exactly
    singular: a gauge of the state (a pinned-free rod under follower loads turned rigidly
    about its pin is again an equilibrium), whose least-norm step leaves that turn where it
    is."""

    def __init__(self, J: np.ndarray):
        self.J = J
        with np.errstate(all="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", sla.LinAlgWarning)
            self.lu = sla.lu_factor(J, check_finite=False)
        if not np.all(np.isfinite(self.lu[0])) or np.any(np.diag(self.lu[0]) == 0.0):
            self.lu = None

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        if self.lu is None:
            return np.linalg.lstsq(self.J, rhs, rcond=None)[0]
        return sla.lu_solve(self.lu, rhs, check_finite=False)


def _newton(disc: Discretization, u: np.ndarray, q: float, P: float, e: float, tol: float,
            max_iter: int) -> tuple[np.ndarray, float, int]:
    """Newton's method as a chord iteration: one factorisation serves while the steps shrink
    by `CHORD_RATE` per iteration (from a nearby equilibrium, nearly always), so that a
    solve costs one dense factorisation and a few triangular solves instead of one
    factorisation per iteration.  Stops when the step is below ``tol`` relative to the state."""
    r0 = None
    chord, fresh, last = None, False, None
    smallest, stalls = np.inf, 0
    for it in range(1, max_iter + 1):
        R = disc.residual(u, q, P, e)
        r = np.max(np.abs(R))
        r0 = r if r0 is None else r0
        if not np.isfinite(r) or r > 1e6 * max(r0, 1.0):
            break  # diverging: let the caller fall back to continuation
        if chord is None:
            chord, fresh = _Chord(disc.jacobian(u, q, P, e)), True
        du = chord.solve(-R)
        step = np.max(np.abs(du))
        if not fresh and (not np.isfinite(step) or step > CHORD_RATE * last):
            chord, fresh = _Chord(disc.jacobian(u, q, P, e)), True
            du = chord.solve(-R)
            step = np.max(np.abs(du))
        if fresh and step >= smallest:
            # a step on a fresh Jacobian no shorter than one before: past a fold, where the
            # callers expect a failure, this goes on to max_iter otherwise
            stalls += 1
            if stalls >= STALLS:
                break
        smallest = min(smallest, step)
        fresh = False
        last = step
        u = u + du
        # relative step test: loads of a few hundred EI/L^3 make the forces O(100)
        size = max(1.0, np.max(np.abs(u)))
        if step < tol * size:
            return u, float(np.max(np.abs(disc.residual(u, q, P, e)))), it
    res = float(np.max(np.abs(disc.residual(u, q, P, e))))
    size = max(1.0, np.max(np.abs(u)))
    if res < 1e3 * tol * size:
        # rounding floor of the residual reached without a tiny step
        return u, res, max_iter
    raise ConvergenceError("static Newton did not converge", time=None, iteration=max_iter,
                           residual=res)


def _straight_guess(disc: Discretization, q: float, P: float, e: float) -> np.ndarray:
    s = disc.s
    zero = np.zeros_like(s)
    if disc.right_end.free:
        nz = -P - q * (1.0 - s)
    else:
        # left free, or both supported at end_to_end = 1 (nz(0) = 0 convention, see _bc)
        nz = q * s
    return disc.pack(zero, zero, s.copy(), zero, nz)


def _buckled_guess(disc: Discretization, e: float) -> np.ndarray:
    """First symmetric buckling mode scaled so that z(1) = J0(A) matches the end-to-end ratio."""
    s = disc.s
    if disc.left_end.pins and disc.right_end.pins:
        shape, load = np.cos(np.pi * s), np.pi ** 2
    else:
        shape, load = np.sin(2 * np.pi * s), 4 * np.pi ** 2
    # J0(A) = e for the amplitude; Newton on the Bessel function from the small-A expansion
    A = 2.0 * np.sqrt(max(1.0 - e, 1e-12))
    for _ in range(30):
        A -= (ssp.j0(A) - e) / (-ssp.j1(A))
    th = A * shape
    # integrate the kinematics with the Clenshaw-Curtis-consistent spectral antiderivative
    Dinv = _antiderivative(disc)
    x, z = Dinv @ np.sin(th), Dinv @ np.cos(th)
    return disc.pack(th, x, z, np.zeros_like(s), -load * np.ones_like(s))


def _antiderivative(disc: Discretization) -> np.ndarray:
    """Matrix of f -> integral_0^s f on the grid (inverse of D with the row at s = 0 replaced)."""
    A = disc.D.copy()
    A[0] = 0.0
    A[0, 0] = 1.0
    E = np.eye(disc.n1)
    E[0, 0] = 0.0
    return np.linalg.solve(A, E)


def _arclength(disc: Discretization, param: str, args, u: np.ndarray, p: float, h: float,
               h_max: float, direction: float, tangent: np.ndarray | None = None):
    """Pseudo-arclength steps along the static branch; yields (u, p, Newton iterations, dp/ds).

    dp/ds is the parameter component of the unit tangent at the new point (oriented along the
    direction of travel): its sign change marks a limit point (fold) between two points.

    ``direction`` orients the first tangent by the sign of its parameter component (or, with
    ``tangent`` given, that state-and-parameter tangent is used as the first one).  The metric is
    |du|_rms^2 + dp^2 (dimensionless); steps grow by 1.5 after fast corrections, up to h_max,
    and halve on a failed correction.
    """
    n = disc.size
    wu = 1.0 / np.sqrt(n)  # rms weight of the state in the arclength metric
    A = np.empty((n + 1, n + 1))
    if tangent is None:
        J = disc.jacobian(u, *args(p))
        Rp = disc.param_derivative(u, param, *args(p))
        t = np.concatenate([np.linalg.solve(J, -Rp), [1.0]])
        if np.sign(t[-1]) != np.sign(direction):
            t = -t
    else:
        t = tangent.copy()
    t /= np.sqrt((wu * np.linalg.norm(t[:-1])) ** 2 + t[-1] ** 2)
    while True:
        for _attempt in range(12):
            wp = np.concatenate([u, [p]]) + h * t
            w = wp.copy()
            ok = False
            for it in range(12):
                uu, pp = w[:-1], w[-1]
                R = disc.residual(uu, *args(pp))
                g = (wu ** 2) * t[:-1] @ (uu - wp[:-1]) + t[-1] * (pp - wp[-1])
                A[:n, :n] = disc.jacobian(uu, *args(pp))
                A[:n, n] = disc.param_derivative(uu, param, *args(pp))
                A[n, :n] = (wu ** 2) * t[:-1]
                A[n, n] = t[-1]
                dw = np.linalg.solve(A, -np.concatenate([R, [g]]))
                w = w + dw
                if np.max(np.abs(dw)) < 1e-11 * max(1.0, np.max(np.abs(w))):
                    ok = True
                    break
            if ok:
                break
            h *= 0.5
        else:
            raise ConvergenceError(f"continuation in {param} stalled", time=None, iteration=it,
                                   residual=float(np.max(np.abs(R))))
        u_new, p_new = w[:-1], w[-1]
        # new tangent from the bordered system, keeping the orientation
        A[n, :n] = (wu ** 2) * t[:-1]
        A[n, n] = t[-1]
        A[:n, :n] = disc.jacobian(u_new, *args(p_new))
        A[:n, n] = disc.param_derivative(u_new, param, *args(p_new))
        t_new = np.linalg.solve(A, np.concatenate([np.zeros(n), [1.0]]))
        t_new /= np.sqrt((wu * np.linalg.norm(t_new[:-1])) ** 2 + t_new[-1] ** 2)
        if t_new @ np.concatenate([(wu ** 2) * t[:-1], [t[-1]]]) < 0:
            t_new = -t_new
        yield u_new, p_new, it, float(t_new[-1])
        u, p, t = u_new, p_new, t_new
        h = min(h * (1.5 if it < 4 else 1.0), h_max)


def continuation(scene: Scene, param: str, target: float, start: BaseState | None = None, *,
                 N: int | None = None, step: float | None = None, max_steps: int = 400,
                 tol: float = 1e-12, keep_path: bool = False):
    """Pseudo-arclength continuation of the static branch in one parameter up to a target value.

    Parameters
    ----------
    scene : Scene
        Supplies the rod, ends and the values of the other parameters.
    param : {"follower_density", "tip_follower", "end_to_end"}
        Continuation parameter (dimensional: N/m, N, -).
    target : float
        Value to reach (dimensional).
    start : BaseState, optional
        Starting equilibrium; default `equilibrium` of the scene with ``param`` at its start value.
    N : int, optional
        Chebyshev degree (default ``scene.numerics.chebyshev_points``, or that of ``start``).
    step : float, optional
        Initial arclength step in the metric |du|_rms^2 + dp^2 (dimensionless units).
    keep_path : bool
        Also return the list of states visited.

    Returns
    -------
    state : BaseState
        Equilibrium at ``param = target`` (the first one reached along the branch, which is
        followed through limit points).
    path : list of BaseState
        Only when ``keep_path``.

    Raises
    ------
    ConvergenceError
        When the target is not reached within ``max_steps``.
    """
    if start is None:
        start = equilibrium(scene, N=N)
    N = start.N
    disc = Discretization(scene, N)
    scale = load_scale(scene, param)
    pars = dict(start.params)
    base = list(disc.dimensionless(pars))
    k = {"follower_density": 0, "tip_follower": 1, "end_to_end": 2}[param]
    p_target = target / scale
    u, p = start.u.copy(), base[k]
    if p == p_target:
        return (start, [start]) if keep_path else start
    path = [start]

    def args(pv):
        b = list(base)
        b[k] = pv
        return b

    h = step if step is not None else min(0.1 * abs(p_target - p), 0.05 + 0.02 * abs(p_target - p))
    h_max = max(4 * h, 0.25 * abs(p_target - p))
    direction = np.sign(p_target - p)
    p_start = p
    p_turn = None
    steps = _arclength(disc, param, args, u, p, h, h_max, direction)
    for _, (u_new, p_new, it, _dp) in zip(range(max_steps), steps):
        if p_turn is None and (p_new - p) * direction < 0:
            p_turn = p  # a limit point: the branch turned away from the target
        back = (p_new - p_start) * direction < 0.5 * (p_turn - p_start) * direction \
            if p_turn is not None else False
        if back:
            raise ConvergenceError(f"the static branch turns at {param} = {p_turn * scale:.10g} "
                                   f"(a fold) before reaching {target:g}")
        if keep_path:
            pars_k = dict(pars)
            pars_k[param] = p_new * scale
            path.append(_make_state(disc, u_new, pars_k, 0.0, it + 1))
        if (p_new - p_target) * (p - p_target) <= 0:
            # passed the target: natural-parameter Newton from the interpolated point
            a = (p_target - p) / (p_new - p)
            u_guess = u + a * (u_new - u)
            u_fin, res, its = _newton(disc, u_guess, *args(p_target), tol, 50)
            pars[param] = target
            state = _make_state(disc, u_fin, pars, res, its)
            return (state, path + [state]) if keep_path else state
        u, p = u_new, p_new
    raise ConvergenceError(f"continuation in {param} did not reach {target:g} in {max_steps} "
                           "steps")


def solve_at(scene: Scene, params: Mapping[str, float], guess: BaseState, *, N: int | None = None,
             tol: float = 1e-12, max_iter: int = 20) -> BaseState:
    """Newton solve at given (dimensional) parameter values from a nearby equilibrium.

    ``guess`` may be on another grid; it is interpolated onto degree N (default guess.N).
    """
    N = guess.N if N is None else N
    disc = Discretization(scene, N)
    u0 = guess.u if guess.N == N else disc.resample(guess.u, guess.N)
    full = dict(guess.params)
    full.update(params)
    u, res, its = _newton(disc, u0, *disc.dimensionless(full), tol, max_iter)
    return _make_state(disc, u, full, res, its)


#: base states solved along one load, by (scene, load, N): the in-plane and the out-of-plane
#: branches of one critical search ask for the same planar states, at the same loads
_PATHS: dict = {}
_PATHS_KEEP = 16


def _same_path(a: Mapping[float, BaseState], b: Mapping[float, BaseState]) -> bool:
    """Whether two registered load paths are of one scene and load (at two degrees)."""
    ka = next((k for k, v in _PATHS.items() if v is a), None)
    kb = next((k for k, v in _PATHS.items() if v is b), None)
    return ka is not None and kb is not None and ka[:2] == kb[:2]


def load_path(scene: Scene, param: str, N: int, first: BaseState) -> dict:
    """The base states of a scene along one load at degree N, keyed by the dimensionless load:
    shared by every branch that starts from the scene's own equilibrium (``first`` at the
    scene's load), private to a branch that starts elsewhere (at a located fold, say)."""
    p_first = first.params[param] / load_scale(scene, param)
    if first.params[param] != getattr(scene.loads, param):
        return {p_first: first}
    key = (scene, param, N)
    if key not in _PATHS:
        if len(_PATHS) >= _PATHS_KEEP:
            _PATHS.pop(next(iter(_PATHS)))
        _PATHS[key] = {p_first: first}
    return _PATHS[key]


def secant_guess(path: Mapping[float, BaseState], p: float) -> BaseState:
    """A start for Newton at the load p on a load path: the same state solved at another
    degree, when one was (the refinement pairs of a sweep solve each load twice); else the
    nearest solved state moved to p along the secant through the two nearest."""
    for other in _PATHS.values():
        if other is not path and p in other and _same_path(other, path):
            return other[p]
    near = sorted(path, key=lambda k: abs(k - p))
    guess = path[near[0]]
    if len(near) > 1 and abs(near[1] - near[0]) > 0:
        a = (p - near[0]) / (near[0] - near[1])
        guess = dataclasses.replace(guess, u=guess.u + a * (guess.u - path[near[1]].u))
    return guess


#: equilibria solved lately, by (scene, N, tol): a critical search asks for the same base
#: state from its resolution choice, each family's tracker and each family's search
_SOLVED: dict = {}
_SOLVED_KEEP = 32


def equilibrium(scene: Scene, N: int | None = None, *, tol: float = 1e-12) -> BaseState:
    """The planar static equilibrium of a scene (its loads and pre-stress).

    Straight when an end is free (the follower loads keep a straight rod straight) or when
    end_to_end = 1 without load (then the axial force, indeterminate for an inextensible rod
    between two supports - any uniform tension is an equilibrium - is taken as zero: the rod just
    fits, stress-free; with a load that convention would decide the answer, so it is a
    SceneError naming prestress.end_to_end); otherwise the first symmetric buckled state,
    reached from a nearly straight one by continuation in end_to_end and then in
    follower_density.

    Parameters
    ----------
    scene : Scene
    N : int, optional
        Chebyshev degree; default ``scene.numerics.chebyshev_points``.
    tol : float
        Newton step tolerance (dimensionless).

    Returns
    -------
    BaseState
    """
    require_untwisted(scene, "the spectral stability analysis")
    N = scene.numerics.chebyshev_degree if N is None else N
    key = (scene, N, tol)
    if key not in _SOLVED:
        if len(_SOLVED) >= _SOLVED_KEEP:
            _SOLVED.pop(next(iter(_SOLVED)))
        _SOLVED[key] = _equilibrium(scene, N, tol)
    return _SOLVED[key]


def _equilibrium(scene: Scene, N: int, tol: float) -> BaseState:
    """`equilibrium`, solved: from a coarser degree's equilibrium of the same scene when one
    was solved (resampled, then Newton), else by continuation from a nearly straight rod."""
    coarser = [k for k in _SOLVED if k[0] == scene and k[2] == tol and k[1] < N]
    if coarser:
        guess = _SOLVED[max(coarser, key=lambda k: k[1])]
        try:
            return solve_at(scene, {}, guess, N=N, tol=tol)
        except ConvergenceError:
            pass            # the continuation below, as without a coarser state
    disc = Discretization(scene, N)
    pars = _params_of(scene)
    q, P, e = disc.dimensionless(pars)
    if disc.left_end.held and disc.right_end.held and e >= 1.0 and (q != 0.0 or P != 0.0):
        raise SceneError("prestress.end_to_end",
                         "= 1 with both ends held and a load: the axial force of the straight "
                         "inextensible rod is indeterminate; use end_to_end < 1 or free one end")
    if disc.left_end.free or disc.right_end.free or e >= 1.0:
        u, res, its = _newton(disc, _straight_guess(disc, q, P, e), q, P, e, tol, 30)
        return _make_state(disc, u, pars, res, its)
    e0 = max(e, 0.995)
    u, res, its = _newton(disc, _buckled_guess(disc, e0), 0.0, 0.0, e0, tol, 50)
    state = _make_state(disc, u, {"follower_density": 0.0, "tip_follower": 0.0, "end_to_end": e0},
                        res, its)
    if e0 != e:
        state = continuation(scene, "end_to_end", e, state, tol=tol)
    if q != 0.0:
        state = continuation(scene, "follower_density", pars["follower_density"], state, tol=tol)
    return state
