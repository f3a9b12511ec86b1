"""Planar static states by the simulator's own discrete equations.

With the time derivatives dropped, E1-E2 of `rodstab.sim.discrete` reduce, in the plane, to three
balance equations for (f1, f3, k2); E3-E4 hold trivially at rest.  The clamped and pinned
conditions act on position and angle, which the body-frame unknowns do not carry, so the static
solve adds the reconstruction of the shape on the same grid and with the same interval weighting:

    theta_s = k2_bar,   x_s = sin(theta_bar),   z_s = cos(theta_bar),

a3 = (sin theta, 0, cos theta).  The unknowns per node are u = [f1, f3, k2, theta, x, z].  The
result is an exact rest state of the dynamic discrete equations (their residual vanishes to the
Newton tolerance), so a time run started from it stays there.

The buckled branch is reached by natural-parameter continuation from the straight rod: the end
is brought in from L_ee/L = 0.999 along the first buckling mode, then the loads are raised, each
in steps that halve when Newton fails.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import ConvergenceError, SceneError, SelfContactError
from ..files import PlainData
from ..model import ends_of, in_plane_ends
from ..scene import Scene, require_determinate
from .banded import BandedSystem, SingularJacobian
from .contact import closest_approach

F1, F3, K2, TH, X, Z = range(6)



def _fixed_columns(cond) -> list[int]:
    """The unknowns an end condition (as the plane sees it) fixes: position (x, z) where it is
    held, else the force (f1, f3); the angle where it clamps, else the curvature (no moment)."""
    cols = [X, Z] if cond.held else [F1, F3]
    return [TH] + cols if cond.clamps else cols + [K2]


# First buckling mode of the straight rod (tangent angle shape, compression in units EI/L^2)
# for the supports that can be pre-stressed, by whether (left, right) clamp; only the starting
# guess of the continuation.
_FIRST_MODE = {
    (True, True): (lambda x: np.sin(2 * np.pi * x), 4 * np.pi ** 2),
    (False, False): (lambda x: np.cos(np.pi * x), np.pi ** 2),
    (True, False): (lambda x: np.sin(4.4934 * x), 20.19),
    (False, True): (lambda x: np.sin(4.4934 * (1 - x)), 20.19),
}


@dataclass(frozen=True)
class StaticState(PlainData):
    """A planar rest state on the simulator grid.

    Attributes
    ----------
    s : ndarray, shape (N + 1,)
        Node arc lengths (m).
    f, kappa : ndarray, shape (N + 1, 3)
        Body-frame internal force (N) and curvature (1/m).
    theta, x, z : ndarray, shape (N + 1,)
        Tangent angle (rad) and position (m) in the (e1, e3) plane.
    compression : float
        Magnitude of the internal force along the chord (e3) at s = 0 (N).
    max_deflection : float
        Largest transverse distance |x| from the chord line (m).
    iterations : int
        Newton iterations over the whole continuation.
    residual : float
        Final scaled residual (max norm).
    runtime_s : float
        Wall time of the solve.
    """

    s: np.ndarray
    f: np.ndarray
    kappa: np.ndarray
    theta: np.ndarray
    x: np.ndarray
    z: np.ndarray
    compression: float
    max_deflection: float
    iterations: int
    residual: float
    runtime_s: float
    settings: dict = field(default_factory=dict)

    def state_vector(self) -> np.ndarray:
        """The 12-component nodal state of the dynamic solver (v = w = 0), shape (N + 1, 12)."""
        y = np.zeros((self.s.size, 12))
        y[:, 6:9] = self.f
        y[:, 9:12] = self.kappa
        return y


class _PlanarStatics:
    """Residual, Jacobian and Newton solve of the planar static equations."""

    def __init__(self, scene: Scene, nodes: int, space_weight: float = 0.5):
        rod = scene.rod
        self.scene = scene
        self.L = rod.length
        self.EI = rod.EI2
        self.N = nodes - 1
        self.h = self.L / self.N
        self.a = space_weight
        self.s = np.linspace(0.0, self.L, nodes)
        self.s_bar = (1 - self.a) * self.s[:-1] + self.a * self.s[1:]
        # the planar problem sees a hinge (free to turn in the plane) as a pin
        left, right = self.ends = in_plane_ends(scene)
        # A pin with a free far end: every load follows the rod, so a rigid turn about the pin is
        # again an equilibrium and the angle there is a free gauge.  Fix it (theta_0 = 0) in place
        # of the pin's moment condition, which an equilibrium then satisfies by itself (checked
        # after the solve: the net moment of the loads about the pin must vanish).
        self.gauge = left.pins and right.free
        left_cols = [TH, X, Z] if self.gauge else _fixed_columns(left)
        self.system = BandedSystem(nodes, 6, left_cols, _fixed_columns(right))
        L, EI = self.L, self.EI
        col = np.array([EI / L ** 2, EI / L ** 2, 1 / L, 1.0, L, L])
        row = np.array([EI / L ** 3, EI / L ** 3, EI / L ** 2, 1 / L, 1.0, 1.0])
        self.col_scale = np.tile(col, nodes)
        nb = 3
        bc_row = np.concatenate([col[self.system.left_cols], col[self.system.right_cols]])
        self.row_scale = np.concatenate([1 / bc_row[:nb], np.tile(1 / row, self.N), 1 / bc_row[nb:]])

    def bc_values(self, end_to_end: float, tip: float) -> tuple[np.ndarray, np.ndarray]:
        """The values of the fixed unknowns at each end: the held position (the right end at
        the chord's length), the tip load on a free right end, zero for the rest."""
        def values(cols, z_end, tip_end):
            given = {Z: z_end, F3: -tip_end}
            return np.array([given.get(c, 0.0) for c in cols], float)
        return (values(self.system.left_cols, 0.0, 0.0),
                values(self.system.right_cols, end_to_end * self.L, tip))

    def residual(self, u, F, tip, end_to_end, normal_load):
        a, h = self.a, self.h
        ub = (1 - a) * u[:-1] + a * u[1:]
        up = (u[1:] - u[:-1]) / h
        r = np.empty((self.N, 6))
        r[:, 0] = -(up[:, F1] + ub[:, K2] * ub[:, F3]) - normal_load
        r[:, 1] = -(up[:, F3] - ub[:, K2] * ub[:, F1]) + F
        r[:, 2] = -self.EI * up[:, K2] - ub[:, F1]
        r[:, 3] = up[:, TH] - ub[:, K2]
        r[:, 4] = up[:, X] - np.sin(ub[:, TH])
        r[:, 5] = up[:, Z] - np.cos(ub[:, TH])
        left, right = self.bc_values(end_to_end, tip)
        bl = u[0, self.system.left_cols] - left
        br = u[-1, self.system.right_cols] - right
        return np.concatenate([bl, r.ravel(), br])

    def blocks(self, u):
        a, h = self.a, self.h
        ub = (1 - a) * u[:-1] + a * u[1:]
        n = self.N
        Jb = np.zeros((n, 6, 6))
        Jp = np.zeros((6, 6))
        Jb[:, 0, K2] = -ub[:, F3]
        Jb[:, 0, F3] = -ub[:, K2]
        Jb[:, 1, K2] = ub[:, F1]
        Jb[:, 1, F1] = ub[:, K2]
        Jb[:, 2, F1] = -1.0
        Jb[:, 3, K2] = -1.0
        Jb[:, 4, TH] = -np.cos(ub[:, TH])
        Jb[:, 5, TH] = np.sin(ub[:, TH])
        Jp[0, F1] = Jp[1, F3] = -1.0
        Jp[2, K2] = -self.EI
        Jp[3, TH] = Jp[4, X] = Jp[5, Z] = 1.0
        left = (1 - a) * Jb - Jp / h
        right = a * Jb + Jp / h
        return np.concatenate([left, right], axis=2)

    def newton(self, u, F, tip, end_to_end, normal_load, tol, max_iter):
        """Newton's method; returns (u, iterations, residual) or raises ConvergenceError."""
        res = self.residual(u, F, tip, end_to_end, normal_load) * self.row_scale
        norm = np.max(np.abs(res))
        for it in range(1, max_iter + 1):
            ab = self.system.assemble(self.blocks(u), self.row_scale, self.col_scale)
            try:
                du = self.system.solve(self.system.factor(ab), -res)
            except SingularJacobian as exc:
                raise ConvergenceError(f"static solve: {exc}", time=None, iteration=it,
                                       residual=norm) from None
            u = u + (du * self.col_scale).reshape(u.shape)
            res = self.residual(u, F, tip, end_to_end, normal_load) * self.row_scale
            norm = np.max(np.abs(res))
            if not np.isfinite(norm):
                break
            if norm < tol and np.max(np.abs(du)) < 1e3 * tol:
                return u, it, norm
        raise ConvergenceError("static solve did not converge", time=None, iteration=max_iter,
                               residual=float(norm))

    def straight(self, F, tip):
        u = np.zeros((self.N + 1, 6))
        u[:, F3] = -F * (self.L - self.s) - tip if self.ends[1].free else 0.0
        u[:, Z] = self.s
        return u

    def first_mode_guess(self, end_to_end):
        if not all(e.held for e in self.ends):
            raise SceneError("prestress.end_to_end", f"< 1 needs both ends held (clamped, pinned "
                                                     f"or hinged), got {self.scene.ends.left}-"
                                                     f"{self.scene.ends.right}")
        shape, p = _FIRST_MODE[tuple(e.clamps for e in self.ends)]
        xi = self.s / self.L
        phi = shape(xi)
        mean_sq = np.trapezoid(phi ** 2, xi)
        amp = np.sqrt(2 * (1 - end_to_end) / mean_sq)
        u = np.zeros((self.N + 1, 6))
        u[:, TH] = amp * phi
        u[:, K2] = np.gradient(u[:, TH], self.s)
        u[:, F3] = -p * self.EI / self.L ** 2
        u[:, F1] = -self.EI * np.gradient(u[:, K2], self.s)
        th_bar = 0.5 * (u[1:, TH] + u[:-1, TH])
        u[1:, X] = np.cumsum(self.h * np.sin(th_bar))
        u[1:, Z] = np.cumsum(self.h * np.cos(th_bar))
        return u


def _march(solver, u, values, make_args, tol, max_iter, label):
    """Natural-parameter continuation over a monotone list of target values, halving on failure."""
    total = 0
    current = values[0]
    u, it, res = solver.newton(u, *make_args(current), tol, max_iter)
    total += it
    for target in values[1:]:
        step = target - current
        while abs(target - current) > 1e-15 * max(1.0, abs(target)):
            trial = current + step if abs(step) < abs(target - current) else target
            try:
                u_new, it, res = solver.newton(u, *make_args(trial), tol, max_iter)
            except ConvergenceError as exc:
                step /= 2
                if abs(step) < 1e-6 * max(abs(target), 1e-12):
                    hint = (" of the full load: past a fold of the static branch there is no "
                            "nearby rest state (`rodstab critical` locates the fold)"
                            if label == "loads" else "")
                    raise ConvergenceError(f"static continuation in {label} stalled at "
                                           f"{current:.6g}{hint}", time=None,
                                           iteration=exc.iteration, residual=exc.residual) from None
                continue
            u, current = u_new, trial
            total += it
    return u, total, res


def check_determinate_rest(scene: Scene) -> None:
    """Refuse a straight rod held at both ends at full length: it cannot move sideways and its
    tension is indeterminate (`rodstab.scene.require_determinate`)."""
    require_determinate(scene, ", and it cannot move sideways")


def static_state(scene: Scene, nodes: int | None = None, *, normal_load=None,
                 space_weight: float = 0.5) -> StaticState:
    """The planar rest state of a scene on the simulator grid.

    Parameters
    ----------
    scene : Scene
        Rod, ends, prestress (L_ee/L) and loads; drag does not act at rest.
    nodes : int, optional
        Grid points; default ``scene.numerics.nodes``.
    normal_load : callable, optional
        Extra transverse load per length along a1, p(s) in N/m (used to build perturbations).
    space_weight : float
        Interval weight a_s of the box scheme (1/2: second order).

    Returns
    -------
    StaticState
    """
    t0 = time.perf_counter()
    nodes = nodes or scene.numerics.grid_nodes
    solver = _PlanarStatics(scene, nodes, space_weight)
    tol, max_iter = scene.numerics.newton_tol, scene.numerics.newton_max_iter
    F_target, P_target = scene.loads.follower_density, scene.loads.tip_follower
    r_target = scene.prestress.end_to_end
    p_bar = np.zeros(solver.N) if normal_load is None else normal_load(solver.s_bar)
    total = 0
    if r_target < 1.0:
        r0 = max(r_target, 0.999)
        u = solver.first_mode_guess(r0)
        n_steps = max(1, int(np.ceil((r0 - r_target) / 0.02)))
        rs = list(np.linspace(r0, r_target, n_steps + 1))
        u, it, res = _march(solver, u, rs, lambda r: (0.0, 0.0, r, 0.0 * p_bar), tol, max_iter,
                            "prestress.end_to_end")
        total += it
    elif all(e.held for e in ends_of(scene)) and (F_target or normal_load is not None):
        raise SceneError("prestress.end_to_end",
                         "= 1 with both ends held leaves the tension of the inextensible straight "
                         "rod undetermined; use end_to_end < 1 or free one end")
    else:
        u = solver.straight(0.0, 0.0)
    # raise the loads together (a fraction c of each), then the perturbation load
    # a straight base state is exact for any follower load; a buckled one is followed in steps
    n_load = 1 if r_target == 1.0 else 8
    cs = list(np.linspace(0.0, 1.0, n_load + 1))
    u, it, res = _march(solver, u, cs, lambda c: (c * F_target, c * P_target, r_target, 0.0 * p_bar),
                        tol, max_iter, "loads")
    total += it
    if normal_load is not None:
        u, it, res = solver.newton(u, F_target, P_target, r_target, p_bar, tol, max_iter)
        total += it
    if solver.gauge and abs(u[0, K2]) > 1e-8 * max(np.max(np.abs(u[:, K2])), 1 / solver.L):
        raise ConvergenceError("no rest state: the loads have a net moment about the pin "
                               f"(bending moment {solver.EI * u[0, K2]:.3e} N m at s = 0)",
                               time=None, iteration=total, residual=float(res))
    positions = np.stack([u[:, X], np.zeros(nodes), u[:, Z]], axis=1)
    dist, i, j = closest_approach(positions, scene.rod.diameter, solver.h)
    if dist < scene.rod.diameter:
        raise SelfContactError(time=None, distance=dist, diameter=scene.rod.diameter,
                               s_pair=((i + 0.5) * solver.h, (j + 0.5) * solver.h))
    f = np.zeros((nodes, 3))
    kappa = np.zeros((nodes, 3))
    f[:, 0], f[:, 2], kappa[:, 1] = u[:, F1], u[:, F3], u[:, K2]
    th0 = u[0, TH]
    compression = abs(-u[0, F1] * np.sin(th0) + u[0, F3] * np.cos(th0))
    return StaticState(s=solver.s, f=f, kappa=kappa, theta=u[:, TH].copy(), x=u[:, X].copy(),
                       z=u[:, Z].copy(), compression=float(compression),
                       max_deflection=float(np.max(np.abs(u[:, X]))), iterations=total,
                       residual=float(res), runtime_s=time.perf_counter() - t0,
                       settings={"nodes": nodes, "space_weight": space_weight, "newton_tol": tol})


def static_branch_end(scene: Scene, nodes: int, lo: float, hi: float, bisections: int,
                      param: str = "follower_density") -> float:
    """Load at which the simulator's own static branch ends (the discrete fold), by bisection.

    ``lo`` must have a rest state and ``hi`` none (the static continuation fails there); the
    midpoint of the final bracket is returned, in the units of ``loads.<param>``.
    """
    for _ in range(bisections):
        mid = 0.5 * (lo + hi)
        try:
            static_state(scene.with_values(**{f"loads.{param}": mid}), nodes)
            lo = mid
        except ConvergenceError:
            hi = mid
    return 0.5 * (lo + hi)
