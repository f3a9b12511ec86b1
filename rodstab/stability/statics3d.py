"""3D rest states by Chebyshev collocation: the spectral companion of `rodstab.sim.static3d`.

The Kirchhoff rod at rest, in the body frame and in terms of s / L, is a first-order system of
13 fields: the internal force f and curvature k (body components), the unit quaternion q of the
frame Lambda and the centreline r,

    f' = -k x f + F e3,                 B k' = -k x B k - e3 x f,
    q' = q (0, k) / 2,                  r'   = Lambda(q) e3,

with the follower load -F e3 per length (constant in the body frame) and B = diag(EI1, EI2, GJ).
The left end is clamped (q = 1, r = 0); the right end gives six conditions: its fixed force and
curvature components (`rodstab.model.ENDS`) and, for a held end, its position and what its
frame keeps (a clamp: the vector part of conj(q_T) q, q_T the clamp's frame turned by the
twist; a hinge: the director a2 on e2).  The quaternion's norm is an invariant of the system,
so the 13 left and right conditions close it.

Discretisation (rectangular collocation, Driscoll & Hale): the fields are sampled at the N + 1
Chebyshev-Lobatto points; the equations u' - g(u) = 0 are imposed at the N points of the
first-kind grid (the derivative's interpolant resampled there), 13 N rows, and the 13 boundary
conditions complete a square system.  The pointwise Jacobian of g comes from complex-step
derivatives (exact to rounding).

A rod that turns freely about its chord (isotropic section, both ends on the chord) has a
one-parameter family of rest states: the turn n (d f = e3 x f, d k = e3 x k,
d q = ((0, e3) q - q (0, e3)) / 2, d r = e3 x r) spans the Jacobian's null space, and Newton
solves the system bordered by it (the step orthogonal to the turn).

Newton starts from a state of the simulator's statics (any grid: it only has to be on the
branch); the degree is raised until two degrees agree to the tolerance.
"""
from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import ConvergenceError, SceneError
from ..files import PlainData
from ..model import clamp_frame, end
from ..scene import Scene
from . import cheb

__all__ = ["ChebyshevRest3D", "chebyshev_rest_state", "solve_degree", "DEGREES"]

#: degrees tried in turn by `chebyshev_rest_state`
DEGREES = (32, 48, 64, 96, 128, 192, 256)
#: relative agreement of two degrees below which the state is taken as converged
RTOL = 1e-10
#: field slices of the 13 unknowns per point
F, K, Q, R = slice(0, 3), slice(3, 6), slice(6, 10), slice(10, 13)
FIELDS = 13
E3 = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True)
class ChebyshevRest3D(PlainData):
    """A 3D rest state from Chebyshev collocation.

    Attributes
    ----------
    degree : int
        Polynomial degree N (N + 1 Lobatto points).
    s : ndarray, shape (N + 1,)
        Arc length (m) of the Lobatto points, increasing.
    force, curvature : ndarray, shape (N + 1, 3)
        Internal force (N) and curvature (1/m), body components.
    quaternion : ndarray, shape (N + 1, 4)
        The frame's unit quaternion (w, x, y, z).
    positions : ndarray, shape (N + 1, 3)
        Centreline (m).
    compression : float
        -f3 at the left clamp (N); negative for a rod under tension.
    torque : float
        Moment about the chord at the left clamp, GJ k3 there (N m).
    compression_error, torque_error : float
        Difference from the previous degree (`chebyshev_rest_state`; nan from `solve_degree`).
    residual : float
        Largest scaled residual at the solution.
    iterations : int
    runtime_s : float
    degrees : tuple of int
        Degrees solved, coarse to fine.
    coarser : ChebyshevRest3D or None
        The state at the previous degree (what the error estimates compare with).
    """

    degree: int
    s: np.ndarray
    force: np.ndarray
    curvature: np.ndarray
    quaternion: np.ndarray
    positions: np.ndarray
    compression: float
    torque: float
    residual: float
    iterations: int
    runtime_s: float
    compression_error: float = float("nan")
    torque_error: float = float("nan")
    degrees: tuple = ()
    settings: dict = field(default_factory=dict)
    coarser: "ChebyshevRest3D | None" = field(default=None, repr=False)

    @classmethod
    def guess(cls, length: float, force, curvature, frames, positions) -> "ChebyshevRest3D":
        """A start for `solve_degree` from fields sampled at the N + 1 Lobatto points
        `rodstab.stability.cheb.points` (N, ``length``): force and curvature in body
        components, frames (N + 1, 3, 3) with the directors as columns, and positions."""
        force = np.asarray(force, float)
        N = force.shape[0] - 1
        return cls(degree=N, s=cheb.points(N, length), force=force,
                   curvature=np.asarray(curvature, float),
                   quaternion=_quaternion(np.asarray(frames, float)),
                   positions=np.asarray(positions, float), compression=float("nan"),
                   torque=float("nan"), residual=float("nan"), iterations=0, runtime_s=0.0)

    def at(self, s_new) -> dict:
        """Force, curvature and position interpolated at arc lengths ``s_new`` (spectrally)."""
        L = float(self.s[-1])
        return {name: cheb.evaluate(getattr(self, name), L, np.asarray(s_new, float))
                for name in ("force", "curvature", "positions")}

    def frames(self) -> np.ndarray:
        """The frames Lambda (N + 1, 3, 3), columns the directors, at the Lobatto points."""
        return _rotation(self.quaternion)

    def tangents_at(self, s_new) -> np.ndarray:
        """Unit tangents (n, 3) at arc lengths ``s_new``: the frame's third director from the
        interpolated quaternion, normalised (interpolation leaves it off the unit sphere by
        the truncation error)."""
        q = cheb.evaluate(self.quaternion, float(self.s[-1]), np.asarray(s_new, float))
        q /= np.linalg.norm(q, axis=1, keepdims=True)
        return _rotation(q)[:, :, 2]

    def plane(self) -> tuple[float, float]:
        """(largest distance (m) of the centreline from, angle (degrees) about the chord of)
        its principal plane through the chord, on 4 N + 1 equally spaced points."""
        from ..sim.static3d import _plane
        L = float(self.s[-1])
        return _plane(cheb.evaluate(self.positions, L, np.linspace(0.0, L,
                                                                   4 * self.degree + 1)))


# -------------------------------------------------------------------- quaternion algebra
def _qmul(a, b):
    """Hamilton product of quaternion arrays (..., 4), complex-safe."""
    aw, av = a[..., :1], a[..., 1:]
    bw, bv = b[..., :1], b[..., 1:]
    return np.concatenate([aw * bw - np.sum(av * bv, axis=-1, keepdims=True),
                           aw * bv + bw * av + np.cross(av, bv)], axis=-1)


def _rotation(q):
    """Rotation matrices (..., 3, 3) of quaternions (..., 4) (the quadratic form, complex-safe;
    a rotation for unit q)."""
    w, x, y, z = (q[..., i] for i in range(4))
    return np.stack([
        np.stack([w * w + x * x - y * y - z * z, 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), w * w - x * x + y * y - z * z, 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), w * w - x * x - y * y + z * z], -1),
    ], -2)


def _quaternion(frames: np.ndarray) -> np.ndarray:
    """Unit quaternions (n, 4) of rotation matrices (n, 3, 3), signs kept continuous."""
    out = np.empty((frames.shape[0], 4))
    for i, M in enumerate(frames):
        # Shepperd: the largest of the four diagonal combinations for accuracy
        t = np.array([np.trace(M), M[0, 0], M[1, 1], M[2, 2]])
        j = int(np.argmax(t))
        if j == 0:
            w = 0.5 * np.sqrt(1.0 + t[0])
            q = [w, (M[2, 1] - M[1, 2]) / (4 * w), (M[0, 2] - M[2, 0]) / (4 * w),
                 (M[1, 0] - M[0, 1]) / (4 * w)]
        else:
            a = j - 1
            b, c = (a + 1) % 3, (a + 2) % 3
            v = np.zeros(3)
            v[a] = 0.5 * np.sqrt(1.0 + M[a, a] - M[b, b] - M[c, c])
            v[b] = (M[b, a] + M[a, b]) / (4 * v[a])
            v[c] = (M[c, a] + M[a, c]) / (4 * v[a])
            q = [(M[c, b] - M[b, c]) / (4 * v[a]), *v]
        out[i] = q
        if i and out[i] @ out[i - 1] < 0.0:
            out[i] = -out[i]
    return out


def _as_quaternion(M: np.ndarray) -> np.ndarray:
    return _quaternion(M[None])[0]


# -------------------------------------------------------------------- the problem
class _Collocation:
    """Residual and Jacobian of the collocated 3D statics at degree N (scaled unknowns)."""

    def __init__(self, scene: Scene, N: int):
        rod = scene.rod
        self.scene, self.N, self.L = scene, N, rod.length
        self.E0 = rod.EI1                                     # stiffness scale
        self.B = rod.stiffness / self.E0
        # follower load per length, scaled by E0 / L^3 (the load is -F along the body e3)
        self.load = scene.loads.follower_density * rod.length ** 3 / self.E0
        left, right = end(scene.ends.left, "ends.left"), end(scene.ends.right, "ends.right")
        if not left.clamps:
            raise SceneError("ends.left", f"= {scene.ends.left!r}: the Chebyshev 3D statics "
                                          "needs a clamped left end")
        self.right = right
        self.fixed = [c - 6 for c in right.fixed if c >= 6]            # into (f, k)
        self.values = np.zeros(len(self.fixed))
        if right.free:
            # a tip follower load: f3 = -P at the free end (scaled by E0 / L^2)
            self.values[self.fixed.index(2)] = (-scene.loads.tip_follower * rod.length ** 2
                                                / self.E0)
        self.target = np.array([0.0, 0.0, scene.prestress.end_to_end])
        self.clamp_q = _as_quaternion(clamp_frame(scene.prestress.twist))
        self.s = cheb.points(N, 1.0)
        x1 = 0.5 * (1.0 - np.cos(np.pi * (2 * np.arange(N) + 1) / (2 * N)))
        self.P = cheb.interp_matrix(N, 1.0, x1)                 # Lobatto -> first kind
        self.PD = self.P @ cheb.diff_matrix(N, 1.0)
        self.free_turn = _turns_freely(scene)

    # -- pointwise right-hand side g(u), u (..., 13), complex-safe
    def rhs(self, u):
        f, k, q = u[..., F], u[..., K], u[..., Q]
        Bk = k * self.B
        out = np.empty_like(u)
        out[..., F] = -np.cross(k, f) + self.load * E3
        out[..., K] = (-np.cross(k, Bk) - np.cross(np.broadcast_to(E3, f.shape), f)) / self.B
        zero = np.zeros(k.shape[:-1] + (1,), dtype=u.dtype)
        out[..., Q] = 0.5 * _qmul(q, np.concatenate([zero, k], axis=-1))
        out[..., R] = _rotation(q)[..., :, 2]
        return out

    def boundary(self, u0, uN):
        """The 13 boundary residuals from the end values (..., 13) each, complex-safe."""
        parts = [u0[..., Q] - np.array([1.0, 0.0, 0.0, 0.0]), u0[..., R]]
        parts.append(uN[..., :6][..., self.fixed] - self.values)
        if self.right.held:
            parts.append(uN[..., R] - self.target)
            if self.right.orientation == "all":
                conj = self.clamp_q * np.array([1.0, -1.0, -1.0, -1.0])
                parts.append(_qmul(conj, uN[..., Q])[..., 1:])
            elif self.right.orientation == "axis":
                a2 = _rotation(uN[..., Q])[..., :, 1]
                parts.append(a2[..., [0, 2]])
        return np.concatenate(parts, axis=-1)

    def residual(self, U):
        """U (N + 1, 13) -> residual (13 (N + 1),)."""
        interior = (self.PD @ U - self.P @ self.rhs(U)).T.ravel()
        return np.concatenate([interior, self.boundary(U[0], U[-1])])

    def jacobian(self, U):
        N, n = self.N, self.N + 1
        h = 1e-30
        # dg[i, j] = d g_i / d u_j pointwise: the 13 complex steps in one batched call
        Z = np.broadcast_to(U.astype(complex), (FIELDS,) + U.shape).copy()
        Z[np.arange(FIELDS), :, np.arange(FIELDS)] += 1j * h
        dg = np.transpose(self.rhs(Z).imag / h, (2, 0, 1))
        J = np.empty((FIELDS * N + FIELDS, FIELDS * n))
        # block (i, j) of the interior rows: PD delta_ij - P diag(dg_ij), all at once
        interior = J[:FIELDS * N].reshape(FIELDS, N, FIELDS, n)
        np.multiply(self.P[None, :, None, :], dg[:, None, :, :], out=interior)
        np.negative(interior, out=interior)
        diagonal = np.arange(FIELDS)
        interior[diagonal, :, diagonal, :] += self.PD
        J[FIELDS * N:] = 0.0
        # the end rows: 26 complex steps of the two ends' values, batched likewise
        ends = np.broadcast_to(np.r_[U[0], U[-1]].astype(complex),
                               (2 * FIELDS, 2 * FIELDS)).copy()
        ends[np.arange(2 * FIELDS), np.arange(2 * FIELDS)] += 1j * h
        rows = (self.boundary(ends[:, :FIELDS], ends[:, FIELDS:]).imag / h).T
        r0 = FIELDS * N
        J[r0:, 0::n] = rows[:, :FIELDS]
        J[r0:, N::n] = rows[:, FIELDS:]
        return J

    def turn(self, U):
        """The turn about the chord at U, flattened like the unknowns (field-major)."""
        e3 = np.broadcast_to(E3, U[:, F].shape)
        T = np.zeros_like(U)
        T[:, F] = np.cross(e3, U[:, F])
        T[:, K] = np.cross(e3, U[:, K])
        pure = np.zeros((U.shape[0], 4))
        pure[:, 3] = 1.0
        T[:, Q] = 0.5 * (_qmul(pure, U[:, Q]) - _qmul(U[:, Q], pure))
        T[:, R] = np.cross(e3, U[:, R])
        return T.T.ravel()

    def newton(self, U, *, tol: float = 1e-12, max_iter: int = 30):
        """Newton from U (N + 1, 13); returns (U, iterations, residual)."""
        U = U.copy()
        size, below = U.size, 0
        for it in range(1, max_iter + 1):
            r = self.residual(U)
            J = self.jacobian(U)
            if self.free_turn:
                t = self.turn(U)
                t /= np.linalg.norm(t)
                A = np.zeros((size + 1, size + 1))
                A[:size, :size], A[:size, size], A[size, :size] = J, t, t
                rhs = np.r_[r, 0.0]
            else:
                A, rhs = J, r
            try:
                step = -np.linalg.solve(A, rhs)[:size]
            except np.linalg.LinAlgError:
                raise ConvergenceError("Chebyshev 3D statics: the Newton matrix is singular (a "
                                       "bifurcation point or an indeterminate support)",
                                       time=None, iteration=it,
                                       residual=float(np.max(np.abs(r)))) from None
            U = U + step.reshape(FIELDS, -1).T
            # relative: the scaled unknowns reach 1e3 (the tension of a tightly twisted rod),
            # where an absolute 1e-12 is below their rounding
            scale = max(1.0, float(np.max(np.abs(U))))
            res = float(np.max(np.abs(self.residual(U))))
            if np.max(np.abs(step)) < tol * scale and res < 1e-8 * scale:
                return U, it, res
            # at the residual's rounding level (the derivative matrix amplifies rounding by
            # ~N^2) twice running: done, though the step need not be small along a direction
            # that costs almost nothing (a localised buckle's place along a long rod)
            floor = 1e-14 * scale * self.N ** 2
            below = below + 1 if res <= floor else 0
            if below >= 2:
                return U, it, res
        raise ConvergenceError(f"Chebyshev 3D statics: Newton did not converge at degree "
                               f"{self.N}", time=None, iteration=max_iter,
                               residual=float(np.max(np.abs(self.residual(U)))))

    def result(self, U, its, res, t0) -> ChebyshevRest3D:
        L, E0 = self.L, self.E0
        return ChebyshevRest3D(
            degree=self.N, s=self.s * L, force=U[:, F] * E0 / L ** 2,
            curvature=U[:, K] / L, quaternion=U[:, Q].copy(), positions=U[:, R] * L,
            compression=float(-U[0, 2] * E0 / L ** 2),
            torque=float(self.B[2] * U[0, 5] * E0 / L), residual=res, iterations=int(its),
            runtime_s=time.perf_counter() - t0, degrees=(self.N,), settings={"degree": self.N})


def _turns_freely(scene: Scene) -> bool:
    from ..sim.static3d import turns_freely
    return turns_freely(scene)


# -------------------------------------------------------------------- starts and solves
def _start_from(problem: _Collocation, start) -> np.ndarray:
    """Unknowns (N + 1, 13) at the Lobatto points from a rest state: the simulator's
    `SpatialRest` (nodal, interpolated linearly) or a `ChebyshevRest3D` (spectrally)."""
    L, E0 = problem.L, problem.E0
    s = problem.s * L
    U = np.empty((s.size, FIELDS))
    if isinstance(start, ChebyshevRest3D):
        U[:, F] = cheb.evaluate(start.force, L, s) * L ** 2 / E0
        U[:, K] = cheb.evaluate(start.curvature, L, s) * L
        q = cheb.evaluate(start.quaternion, L, s)
        U[:, Q] = q / np.linalg.norm(q, axis=1, keepdims=True)
        U[:, R] = cheb.evaluate(start.positions, L, s) / L
        return U
    grid = start.s
    for c in range(3):
        U[:, c] = np.interp(s, grid, start.state[:, 6 + c]) * L ** 2 / E0
        U[:, 3 + c] = np.interp(s, grid, start.state[:, 9 + c]) * L
        U[:, 10 + c] = np.interp(s, grid, start.positions[:, c]) / L
    q = _quaternion(start.frames)
    qs = np.stack([np.interp(s, grid, q[:, c]) for c in range(4)], axis=1)
    U[:, Q] = qs / np.linalg.norm(qs, axis=1, keepdims=True)
    return U


def solve_degree(scene: Scene, N: int, start) -> ChebyshevRest3D:
    """The rest state at degree N by Newton from ``start`` (a `SpatialRest` of the simulator
    or a `ChebyshevRest3D`), on the branch of that state.

    Raises
    ------
    ConvergenceError
        Newton failed (iteration, residual).
    """
    t0 = time.perf_counter()
    problem = _Collocation(scene, N)
    U, its, res = problem.newton(_start_from(problem, start))
    return problem.result(U, its, res, t0)


def chebyshev_rest_state(scene: Scene, start=None, *, rtol: float = RTOL,
                         degrees=DEGREES) -> ChebyshevRest3D:
    """The scene's 3D rest state by Chebyshev collocation, converged in the degree.

    Parameters
    ----------
    scene : Scene
        Left end clamped.
    start : SpatialRest or ChebyshevRest3D, optional
        A state on the wanted branch; default the simulator's `spatial_rest_state` on 65 points.
    rtol : float
        Relative agreement of the compression and of the torque (relative to the larger of it
        and the compression times L) at two successive degrees.
    degrees : sequence of int
        Degrees tried in turn, each started from the previous one.

    Returns
    -------
    ChebyshevRest3D
        At the finest degree solved, with ``compression_error`` and ``torque_error`` its
        differences from the previous degree (floored at 1e-13 relative: rounding).

    Raises
    ------
    ConvergenceError
        Newton failed, or the last two degrees still disagree (``partial``: the finest state).
    """
    t0 = time.perf_counter()
    if start is None:
        from ..sim.static3d import spatial_rest_state
        start = spatial_rest_state(scene, 65)
    L = scene.rod.length
    previous, solved = None, []
    for N in degrees:
        try:
            out = solve_degree(scene, N, start if previous is None else previous)
        except ConvergenceError as exc:
            exc.partial = previous
            raise
        solved.append(N)
        if previous is not None:
            dc = abs(out.compression - previous.compression)
            scale = max(abs(out.compression), 1e-300)
            dt = abs(out.torque - previous.torque)
            torque_scale = max(abs(out.torque), abs(out.compression) * L, 1e-300)
            done = dc <= rtol * scale and dt <= rtol * torque_scale
            out = dataclasses.replace(
                out, compression_error=float(max(dc, 1e-13 * scale)),
                torque_error=float(max(dt, 1e-13 * torque_scale)), degrees=tuple(solved),
                runtime_s=time.perf_counter() - t0,
                coarser=dataclasses.replace(previous, coarser=None))
            if done:
                return out
        previous = out
    raise ConvergenceError(f"Chebyshev 3D statics: degrees {solved[-2]} and {solved[-1]} still "
                           f"differ by {out.compression_error:.3g} N in the compression "
                           f"(rtol {rtol:g})", time=None, iteration=out.iterations,
                           residual=out.residual, partial=out)
