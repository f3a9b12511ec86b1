"""Time integration of the discrete rod by the generalized-alpha method.

Each step solves the N + 1 nodes' unknowns together by Newton's method on the band matrix of
`rodstab.sim.banded` (analytic Jacobian from `rodstab.sim.discrete`).  The factorisation is kept
across iterations and steps while Newton contracts fast (simplified Newton) and rebuilt when the
contraction rate exceeds ``REFACTOR_RATE``: small-amplitude runs factor a handful of times in all.

The algebraic unknown f (no time derivative in E1-E4) is weighted like the others; the initial
rates ydot_0 and the initial f are made consistent with the initial state by one backward-Euler
sub-step (`Stepper.start`).  A step whose Newton solve fails is retried as two half steps
(`Stepper.advance`); a held right end is held by its reconstructed position
(`rodstab.sim.closure`).
"""
from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from ..drag import DRAG_LAWS, drag_prefactors
from ..errors import ConvergenceError, SceneError, SelfContactError
from ..files import PlainData
from ..galpha import GeneralizedAlpha
from ..model import clamp_frame, end, out_of_plane_ends, time_scale
from ..scene import Scene
from .banded import BandedSystem, SingularJacobian
from .discrete import (F1, FF, FULL, K, K1, K2, K3, PLANAR, V, V1, V2, V3, W, W1, W2,
                       RodOperator, boundary_components)
from .closure import PlanarClamp, SpatialClamp
from .contact import closest_approach
from .kinematics import reconstruct, reconstruct_planar, rotation_exp
from .static import StaticState, check_determinate_rest, static_state
from .timecontrol import StepController

CONTACT_EVERY = 5          # steps between self-contact checks
REFACTOR_RATE = 0.25
MIN_STEP_FRACTION = 1e-6   # smallest sub-step the step size control may take, in units of dt
ROUNDOFF_FLOOR = 100.0     # a Newton stalled within this many tolerances is at its rounding floor

DIFFERENTIAL = np.array([0, 1, 2, 3, 4, 5, 9, 10, 11])  # v, w, k carry a time derivative


@dataclass(frozen=True)
class RecordSpec:
    """What a run keeps (nothing else is stored).

    Attributes
    ----------
    every : int
        Record every ``every``-th step (and the initial state).
    shear_midspan : bool
        In-plane shear force f1 at the node nearest s = L/2 (N), key ``"shear_midspan"``.
    positions_at : sequence of float
        Arc lengths (m) whose positions are kept, key ``"positions"`` of shape (n_t, n_s, 3).
    shapes_at : sequence of float
        Times (s) at which the whole centreline is kept, key ``"shapes"`` (n, N + 1, 3) with the
        times actually hit in ``"shape_times"``.
    energy : bool
        Kinetic and elastic energy (J), keys ``"kinetic"``, ``"elastic"``.
    closure : bool
        |R(L) - R_clamp| / L for a held right end, key ``"closure"``.
    out_of_plane : bool
        Largest |R_2| over the rod (m), key ``"out_of_plane"``.
    state_at : sequence of float
        Arc lengths (m) whose whole nodal state [v, w, f, k] (body frame) is kept, key
        ``"state"`` of shape (n_t, n_s, 12).
    """

    every: int = 1
    shear_midspan: bool = True
    positions_at: Sequence[float] = ()
    shapes_at: Sequence[float] = ()
    energy: bool = False
    closure: bool = True
    out_of_plane: bool = False
    state_at: Sequence[float] = ()


@dataclass(frozen=True)
class Trajectory(PlainData):
    """Result of a time run.

    Attributes
    ----------
    t : ndarray, shape (n_t,)
        Recorded times (s).
    records : dict of str -> ndarray
        Quantities chosen by the `RecordSpec`, first axis n_t (except shapes).
    state : ndarray, shape (N + 1, 12)
        Final nodal state [v, w, f, k] (body frame).
    stats : dict
        ``steps``, ``newton_iterations``, ``factorizations``, ``max_residual``.
    runtime_s : float
        Wall time of the run.
    settings : dict
        Numerics actually used (nodes, dt, rho_inf, space_weight, planar, t_end).
    s : ndarray, shape (N + 1,)
        Node arc lengths.
    """

    t: np.ndarray
    records: dict
    state: np.ndarray
    stats: dict
    runtime_s: float
    settings: dict
    s: np.ndarray
    failure: str | None = None

    @property
    def newton_iterations_mean(self) -> float:
        return self.stats["newton_iterations"] / max(self.stats["steps"], 1)


def operator_for(scene: Scene, nodes: int, space_weight: float = 0.5) -> RodOperator:
    """The discrete operator of a scene on ``nodes`` grid points."""
    rod = scene.rod
    return RodOperator(length=rod.length, nodes=nodes, mass=rod.mass_per_length,
                       inertia=rod.rotary_inertia if rod.mass_per_length > 0 else np.zeros(3),
                       stiffness=rod.stiffness, follower_density=scene.loads.follower_density,
                       drag=DRAG_LAWS[scene.drag.law],
                       drag_coeffs=drag_prefactors(scene.drag, rod.diameter),
                       space_weight=space_weight)


def _scales(scene: Scene, op: RodOperator):
    """Characteristic magnitudes of the 12 unknowns and the 12 equations."""
    L, EI = scene.rod.length, scene.rod.EI2
    T = time_scale(scene)
    col = np.repeat([L / T, 1 / T, EI / L ** 2, 1 / L], 3)
    row = np.repeat([EI / L ** 3, EI / L ** 2, 1 / T, 1 / (T * L)], 3)
    return col, row, T


class _BackwardEuler:
    """Coefficients that turn the step into backward Euler (the self-starting first sub-step)."""

    alpha_m = alpha_f = gamma = 1.0


class Stepper:
    """The time-step solver: one generalized-alpha step of the discrete rod, solved by Newton
    on all nodes at once (band matrix, factorisation kept while Newton contracts).

    `simulate` drives one; the periodic orbits (`rodstab.orbit`) use its step and its exact
    tangent as their period map.

    Parameters
    ----------
    scene : Scene
    nodes : int
        Grid nodes.
    dt : float
        Time step (s).
    rho_inf : float
        Spectral radius of the generalized-alpha scheme at infinite frequency.
    planar : bool, optional
        Solve the six in-plane unknowns only (default: ``scene.is_planar``).
    space_weight : float
        Where in each interval the box scheme evaluates its equations (0.5: the midpoint).
    tip_load, follower_load : callable of t, optional
        Time-dependent loads replacing the scene's (N and N/m).
    end_speed : callable of t, optional
        Speed at which the right end moves towards the left (m/s), for pre-stress in time.
    """

    def __init__(self, scene: Scene, nodes: int, dt: float, *, rho_inf: float = 0.5,
                 planar: bool | None = None, space_weight: float = 0.5, tip_load=None,
                 follower_load=None, end_speed=None):
        planar = scene.is_planar if planar is None else planar
        if scene.prestress.twist != 0.0 and (planar or end_speed is not None):
            raise SceneError("prestress.twist", f"= {scene.prestress.twist:g}: a twisted rod "
                                                "moves in 3D and its clamp is turned before the "
                                                "run (planar runs and an end approach in time "
                                                "are not allowed)")
        self.scene = scene
        self.op = operator_for(scene, nodes, space_weight)
        self.ga = GeneralizedAlpha.from_rho_inf(rho_inf)
        self.dt = dt
        self.planar = planar
        self.comps = PLANAR if planar else FULL
        self.nc = self.comps.size
        self.nodes = nodes
        lk, rk = scene.ends.left, scene.ends.right
        self.left_end = end(lk)
        lcols3, rcols3 = boundary_components(lk, planar), boundary_components(rk, planar)
        pos = {c: j for j, c in enumerate(self.comps)}
        self.pos = pos
        self.lcols3, self.rcols3 = lcols3, rcols3
        self.system = BandedSystem(nodes, self.nc, [pos[c] for c in lcols3], [pos[c] for c in rcols3])
        col, row, self.T = _scales(scene, self.op)
        c = col[self.comps]
        r = row[self.comps]
        nb = self.nc // 2
        self.col_scale = np.tile(c, nodes)
        bc = np.concatenate([col[lcols3], col[rcols3]])
        self.row_scale = np.concatenate([1 / bc[:nb], np.tile(1 / r, nodes - 1), 1 / bc[nb:]])
        self.tip_load = tip_load or (lambda t: scene.loads.tip_follower)
        self.follower_load = follower_load or (lambda t: scene.loads.follower_density)
        self.end_speed = end_speed
        self.factors = None
        self.control = None      # a StepController when the time step is controlled
        self.stats = {"steps": 0, "solves": 0, "newton_iterations": 0, "factorizations": 0,
                      "max_residual": 0.0, "halvings": 0}
        # left-end frame and position, carried in time when the left end is not clamped
        self.theta0, self.frame0, self.r0 = 0.0, np.eye(3), np.zeros(3)
        self.left_rate = np.zeros(3)
        self.travel = 0.0
        L = scene.rod.length
        self.z_clamp = scene.prestress.end_to_end * L
        # geometric holding of the right end (see rodstab.sim.closure)
        self.clamp = None
        left_end, right_end = self.left_end, end(rk)
        if left_end.held and right_end.held:
            if planar:
                self.clamp = PlanarClamp(self.op.h, space_weight, right_end.in_plane_end.clamps)
            else:
                self.clamp = SpatialClamp(self.op.h, space_weight, right_end.orientation,
                                          frame=clamp_frame(scene.prestress.twist))
            self.geo_local = np.flatnonzero(rcols3 < 6)          # replaced rows within right BCs
            self.geo_rows = self.system.n - nb + self.geo_local   # global row indices
            self.geo_cols = self.system.n - self.nc + np.array([pos[c] for c in rcols3[self.geo_local]])
            self.geo_scale = np.array(([1.0] if self.clamp.rows == 3 else []) + [1 / L, 1 / L]
                                      if planar else [1 / L] * 3 + [1.0] * (self.clamp.rows - 3))

    # -- boundary values ---------------------------------------------------------------------
    def bc_values(self, t: float):
        """Values of the boundary components at time t (left, right), 3D component order."""
        def values(kind, cols, right):
            out = np.zeros(cols.size)
            if right and end(kind).free:
                out[cols == 8] = -self.tip_load(t)
            if right and end(kind).held and self.end_speed is not None:
                out[cols == 2] = -self.end_speed(t)
            return out
        return (values(self.scene.ends.left, self.lcols3, False),
                values(self.scene.ends.right, self.rcols3, True))

    def set_left_angle(self, theta0: float):
        """Start with the left frame turned by theta0 about e2 (a3 = (sin, 0, cos))."""
        c, s = np.cos(theta0), np.sin(theta0)
        self.theta0 = theta0
        self.frame0 = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])

    # The left end's frame turns at the rate w(0) (a pinned or free left end).  Its rotation is
    # integrated by the same generalized-alpha rule as the other differential unknowns, with the
    # rate estimate phi_dot carried like ydot:
    #   phi_dot_{n+a_m} = w0_{n+a_f},  dphi = dt ((1 - gamma) phi_dot_n + gamma phi_dot_{n+1}),
    # so that the shape reconstructed from it stays consistent with the curvature's evolution.
    def _left_increment(self, y0, y1, ga, dt):
        """Rotation vector dphi (body frame) of the left frame over the step, and phi_dot_{n+1}."""
        w_f = y0[0, W] + ga.alpha_f * (y1[0, W] - y0[0, W])
        rate1 = self.left_rate + (w_f - self.left_rate) / ga.alpha_m
        return dt * ((1 - ga.gamma) * self.left_rate + ga.gamma * rate1), rate1

    def _left_gain(self, ga, dt):
        """d dphi / d w0_{n+1}."""
        return dt * ga.gamma * ga.alpha_f / ga.alpha_m

    def _left_theta(self, y0, y1, dt, ga=None):
        if self.left_end.clamps:
            return self.theta0
        return self.theta0 + self._left_increment(y0, y1, ga or self.ga, dt)[0][1]

    def _left_frame(self, y0, y1, dt, ga=None):
        if self.left_end.clamps:
            return self.frame0
        dphi = self._left_increment(y0, y1, ga or self.ga, dt)[0]
        return self.frame0 @ rotation_exp(dphi[None])[0]

    def _geo_residual(self, y0, y1, dt, t1, ga):
        target = self.z_clamp - self._travel_at(t1, dt)
        if self.planar:
            return self.clamp.residual(y1[:, K2], self._left_theta(y0, y1, dt, ga), target)
        return self.clamp.residual(y1[:, K], self._left_frame(y0, y1, dt, ga), self.r0,
                                   np.array([0.0, 0.0, target]))

    def _travel_at(self, t1, dt):
        if self.end_speed is None:
            return 0.0
        return self.travel + 0.5 * dt * (self.end_speed(t1 - dt) + self.end_speed(t1))

    # -- the step ----------------------------------------------------------------------------
    def residual(self, y1, y0, yd0, t0, ga, dt):
        """(scaled residual, the rates at y1, the interval values y_bar at t + alpha_f dt or
        None): the planar residual is made from nodal values directly, and `refactor` then
        makes y_bar itself."""
        op = self.op
        step = y1 - y0
        yd1 = step * (1.0 / (ga.gamma * dt)) - ((1 - ga.gamma) / ga.gamma) * yd0
        yf = y0 + ga.alpha_f * step
        # yd0 + alpha_m (yd1 - yd0), in two products
        ydm = step * (ga.alpha_m / (ga.gamma * dt)) + (1.0 - ga.alpha_m / ga.gamma) * yd0
        F = self.follower_load(t0 + ga.alpha_f * dt)
        if self.planar:
            r = op.planar_nodal_residual(ydm, yf, F)
            yb = None                  # the Jacobian's interval values, made when needed
        else:
            yb, yp = op.averages(yf)
            r = op.interval_residual(op.averages(ydm)[0], yb, yp, F)[:, self.comps]
        left, right = self.bc_values(t0 + dt)
        bl = y1[0, self.lcols3] - left
        br = y1[-1, self.rcols3] - right
        if self.clamp is not None:
            br[self.geo_local] = self._geo_residual(y0, y1, dt, t0 + dt, ga)
        res = np.concatenate([bl, r.ravel(), br]) * self.row_scale
        if self.clamp is not None:
            res[self.geo_rows] = br[self.geo_local] * self.geo_scale
        return res, yd1, yb

    def refactor(self, yb, y1, y0, ga, dt):
        if yb is None:
            yb = self.op.averages(y0 + ga.alpha_f * (y1 - y0))[0]
        blocks = self.op.node_blocks(yb, ga.alpha_m / (ga.gamma * dt), ga.alpha_f, self.comps)
        ab = self.system.assemble(blocks, self.row_scale, self.col_scale)
        lu = self.system.factor(ab)
        self.stats["factorizations"] += 1
        wood = None
        if self.clamp is not None:
            D = self._geo_jacobian(y0, y1, dt, ga)
            D[np.arange(D.shape[0]), self.geo_cols] -= 1.0     # remove A's unit rows
            P = np.zeros((self.system.n, D.shape[0]))
            P[self.geo_rows, np.arange(D.shape[0])] = 1.0
            Z = self.system.solve(lu, P)
            S = np.eye(D.shape[0]) + D @ Z
            wood = (D, Z, np.linalg.inv(S))
        self.factors = (lu, wood)

    def _geo_jacobian(self, y0, y1, dt, ga):
        """Scaled dense rows of the geometric conditions, shape (rows, n)."""
        n = self.system.n
        D = np.zeros((self.clamp.rows, n))
        turning = not self.left_end.clamps
        if self.planar:
            dk, d0 = self.clamp.jacobian(y1[:, K2], self._left_theta(y0, y1, dt, ga))
            D[:, self.pos[10]::self.nc] = dk
            if turning:
                D[:, self.pos[4]] = self._left_gain(ga, dt) * d0
        else:
            frame0 = self._left_frame(y0, y1, dt, ga)
            dk, d_turn = self.clamp.jacobian(y1[:, K], frame0, self.r0, with_turn=True)
            for j in range(3):  # the three curvature components
                D[:, self.pos[9 + j]::self.nc] = dk[:, j::3]
            if turning:
                # a change of w0 turns the whole rod about its left end by frame0 (gain dw0)
                D[:, [self.pos[3], self.pos[4], self.pos[5]]] = (self._left_gain(ga, dt)
                                                                 * d_turn @ frame0)
        return self.geo_scale[:, None] * D * self.col_scale[None, :]

    def solve(self, rhs):
        lu, wood = self.factors
        x = self.system.solve(lu, rhs)
        if wood is not None:
            D, Z, Sinv = wood
            x = x - Z @ (Sinv @ (D @ x))
        return x

    def step(self, y0, yd0, t0, tol, max_iter, ga=None, dt=None):
        """One step from (y0, yd0) at t0; returns (y1, yd1).

        Newton starts from the constant-rate predictor y0 + dt ydot0; when that diverges (steps
        far beyond the resolved periods, where the rates say little about the next state) it
        starts again from y0 itself with a fresh Jacobian.
        """
        try:
            return self._newton(y0, yd0, t0, tol, max_iter, ga or self.ga, dt or self.dt, True)
        except ConvergenceError:
            self.factors = None
            return self._newton(y0, yd0, t0, tol, max_iter, ga or self.ga, dt or self.dt, False)

    def _newton(self, y0, yd0, t0, tol, max_iter, ga, dt, extrapolate):
        """Simplified Newton: the factorisation is reused while the residual falls by
        ``1 / REFACTOR_RATE`` per iteration, and rebuilt at the current iterate when it does not
        (so a step far from the last factorisation becomes full Newton)."""
        y1 = y0 + dt * yd0 if extrapolate else y0.copy()
        res, yd1, yb = self.residual(y1, y0, yd0, t0, ga, dt)
        norm = np.max(np.abs(res))
        fresh = False            # the factorisation is of the current iterate
        if self.factors is None or ga is not self.ga or dt != self.dt:
            self._refactor_or_fail(yb, y1, y0, ga, dt, t0, 0, norm)
            fresh = True
        it = 0
        rises = 0
        while norm > tol:
            it += 1
            if it > max_iter:
                raise ConvergenceError("Newton did not converge", time=t0 + dt,
                                       iteration=it - 1, residual=float(norm))
            dx = self.solve(-res)
            y1 = y1.copy()
            y1[:, self.comps] += (dx * self.col_scale).reshape(self.nodes, self.nc)
            res, yd1, yb = self.residual(y1, y0, yd0, t0, ga, dt)
            new = np.max(np.abs(res))
            if not np.isfinite(new):
                raise ConvergenceError("state became non-finite", time=t0 + dt,
                                       iteration=it, residual=float("inf"))
            slow = new > REFACTOR_RATE * norm
            if slow and fresh and new < ROUNDOFF_FLOOR * tol:
                # a full Newton step that stalls within a hundred tolerances has reached the
                # rounding floor of the scaled residual (differences of O(1) forces over h)
                norm = min(norm, new)
                break
            if slow and fresh and new > norm:
                rises += 1
                if rises >= 3:
                    raise ConvergenceError("Newton diverged", time=t0 + dt, iteration=it,
                                           residual=float(new))
            fresh = False
            if slow:
                self._refactor_or_fail(yb, y1, y0, ga, dt, t0, it, new)
                fresh = True
            norm = new
        if ga is not self.ga or dt != self.dt:
            self.factors = None
        self.stats["solves"] += 1          # accepted steps are counted by `accept`
        self.stats["newton_iterations"] += it
        self.stats["max_residual"] = max(self.stats["max_residual"], float(norm))
        return y1, yd1

    def advance(self, y0, yd0, t0, dt, tol, max_iter, max_halvings):
        """Advance by dt and accept; a step whose Newton solve fails is retried as two half
        steps, down to dt / 2^max_halvings (the violent snap past a fold needs a few)."""
        try:
            y1, yd1 = self.step(y0, yd0, t0, tol, max_iter, dt=dt)
        except ConvergenceError:
            if max_halvings <= 0:
                raise
            self.factors = None
            self.stats["halvings"] += 1
            y_mid, yd_mid = self.advance(y0, yd0, t0, 0.5 * dt, tol, max_iter, max_halvings - 1)
            y1, yd1 = self.advance(y_mid, yd_mid, t0 + 0.5 * dt, 0.5 * dt, tol, max_iter,
                                   max_halvings - 1)
            self.factors = None
            return y1, yd1
        self.accept(y0, y1, dt, t0 + dt)
        return y1, yd1

    def advance_controlled(self, y0, yd0, t0, interval, tol, max_iter):
        """Advance by ``interval`` in sub-steps that ``self.control`` (a `StepController`) keeps
        within its local error tolerance; accepts each sub-step as it goes.  The rates are
        shifted to each new sub-step length (see `rodstab.sim.timecontrol`)."""
        control, t, t1 = self.control, t0, t0 + interval
        y, yd_ref, h_ref, left_ref = y0, yd0, self.dt, self.left_rate
        while t1 - t > 1e-9 * interval:
            h = (t1 - t) / control.substeps(t1 - t)
            if h < MIN_STEP_FRACTION * interval:
                raise ConvergenceError(f"step size control: the step fell below "
                                       f"{MIN_STEP_FRACTION:g} of dt", time=t)
            self.dt = h                  # sub-steps of one length share the factorisation
            yd = control.shifted_rates(yd_ref, h_ref, h)
            # the left frame's rate (w at s = 0, whose derivative is the rate of w there)
            self.left_rate = left_ref + control.shift * (h - h_ref) * yd_ref[0, W]
            try:
                y1, yd1 = self.step(y, yd, t, tol, max_iter, dt=h)
            except ConvergenceError:
                self.factors = None
                control.reject(h, None)
                continue
            err = control.error(y1, yd, yd1, h)
            if err is not None and err > 1.0:
                control.reject(h, err)
                continue
            control.accept(yd, h, err)
            self.accept(y, y1, h, t + h)
            y, yd_ref, h_ref, left_ref, t = y1, yd1, h, self.left_rate, t + h
        self.left_rate = left_ref
        return y, yd_ref

    def _refactor_or_fail(self, yb, y1, y0, ga, dt, t0, it, norm):
        try:
            self.refactor(yb, y1, y0, ga, dt)
        except SingularJacobian as exc:
            raise ConvergenceError(str(exc), time=t0 + dt, iteration=it,
                                   residual=float(norm)) from None

    def accept(self, y0, y1, dt, t1):
        """Carry the left-end frame and the right end's travel to the new step (and count it:
        ``stats["steps"]`` are accepted steps, ``stats["solves"]`` every Newton solve)."""
        self.stats["steps"] += 1
        if not self.left_end.clamps:
            w = 0.5 * (y0[0, W] + y1[0, W])
            half = self.frame0 @ rotation_exp((0.5 * dt * w)[None])[0]
            if self.left_end.free:
                self.r0 = self.r0 + dt * half @ (0.5 * (y0[0, V] + y1[0, V]))
            dphi, rate1 = self._left_increment(y0, y1, self.ga, dt)
            self.theta0 = self.theta0 + dphi[1]
            self.frame0 = self.frame0 @ rotation_exp(dphi[None])[0]
            self.left_rate = rate1
        self.travel = self._travel_at(t1, dt)

    def start(self, y0, tol, max_iter, substep: float = 1e-2):
        """Initial rates and internal force consistent with y0's v, w, k.

        One backward-Euler sub-step of length tau = ``substep`` dt (self-starting: it needs no
        rates) gives ydot_0 ~ (y(tau) - y0) / tau and f_0 ~ f(tau), both to O(tau); the run then
        starts from y0 itself.  (The interval equations alone leave the node-to-node mode of the
        curvature rates undetermined when both ends are held, so the rates are not obtained from
        a linear solve at t = 0.)
        """
        tau = substep * self.dt
        saved = (self.theta0, self.frame0.copy(), self.r0.copy(), self.travel)
        y1, _ = self.step(y0, np.zeros_like(y0), 0.0, tol, max_iter, ga=_BackwardEuler, dt=tau)
        self.theta0, self.frame0, self.r0, self.travel = saved
        self.left_rate = np.array(y0[0, W], float)      # phi_dot at t = 0 is w(0)
        yd0 = np.zeros_like(y0)
        yd0[:, DIFFERENTIAL] = (y1[:, DIFFERENTIAL] - y0[:, DIFFERENTIAL]) / tau
        y = y0.copy()
        y[:, FF] = y1[:, FF]
        return y, yd0


def _reference_speed(scene: Scene) -> float:
    """Rate (1/s) that turns a disturbance amplitude into a velocity: the lowest clamped-clamped
    bending frequency of the straight rod, or EI / (c_n L^4) without inertia."""
    rod = scene.rod
    L = rod.length
    if rod.mass_per_length > 0:
        return 4.730040745 ** 2 * np.sqrt(rod.EI2 / (rod.mass_per_length * L ** 4))
    return rod.EI2 / (max(drag_prefactors(scene.drag, rod.diameter)[0], 1e-300) * L ** 4)


def _perturbed_initial_state(scene: Scene, base: StaticState, nodes: int, planar_only: bool):
    """Initial nodal state: the base state plus the scene's disturbance (see `Perturbation`)."""
    pert = scene.perturbation
    y0 = base.state_vector()
    L = scene.rod.length
    if pert.amplitude == 0.0:
        return y0
    if pert.plane in ("in", "both") and (not end(scene.ends.left).clamps
                                         or scene.prestress.twist != 0.0):
        # a pinned (or free) end turns freely under follower loads: no static shape holds the
        # disturbance, so give it as a bending velocity field instead (see `Perturbation`); so
        # too for a twisted rod, whose disturbed shape would need the 3D statics
        s = base.s
        w2 = _reference_speed(scene) * pert.amplitude * (np.pi / L) * np.cos(np.pi * s / L)
        h = s[1] - s[0]
        y0[:, W2] += w2
        y0[:, V1] += np.concatenate([[0.0], h * np.cumsum(0.5 * (w2[:-1] + w2[1:]))])
    elif pert.plane in ("in", "both"):
        shape = lambda s: np.sin(np.pi * s / L) + 0.5 * np.sin(2 * np.pi * s / L)
        p0 = 1e-3 * scene.rod.EI2 / L ** 3
        trial = static_state(scene, nodes, normal_load=lambda s: p0 * shape(s))
        d0 = np.max(np.hypot(trial.x - base.x, trial.z - base.z))
        p = p0 * pert.amplitude / d0
        pert_state = static_state(scene, nodes, normal_load=lambda s: p * shape(s))
        y0 = pert_state.state_vector()
    if pert.plane in ("out", "both"):
        s = base.s
        speed = pert.amplitude * _reference_speed(scene)
        if all(e.pins for e in out_of_plane_ends(scene)):
            w1 = -speed * (np.pi / L) * np.cos(np.pi * s / L)
        else:
            w1 = -speed * (np.pi / L) * np.sin(2 * np.pi * s / L)
        h = s[1] - s[0]
        v2 = np.concatenate([[0.0], -h * np.cumsum(0.5 * (w1[:-1] + w1[1:]))])
        y0[:, W1] = w1
        y0[:, V2] = v2
    return y0


def simulate(scene: Scene, *, t_end: float | None = None, dt: float | None = None,
             nodes: int | None = None, rho_inf: float | None = None,
             record: RecordSpec = RecordSpec(), initial: np.ndarray | None = None,
             base: StaticState | None = None, planar: bool | None = None,
             tip_load: Callable[[float], float] | None = None,
             follower_load: Callable[[float], float] | None = None,
             end_speed: Callable[[float], float] | None = None,
             space_weight: float = 0.5, progress: bool | Callable[[float], None] = False,
             checkpoint_every: float | None = None, checkpoint_path=None,
             resume_from=None, contact: str = "stop", max_halvings: int = 4,
             time_rtol: float | None = None) -> Trajectory:
    """Integrate a scene in time.

    Parameters
    ----------
    scene : Scene
        What is simulated; its ``numerics`` give the defaults of the numerical options.
    t_end, dt, nodes, rho_inf : optional
        Override ``scene.numerics``.
    record : RecordSpec
        What to keep.
    initial : ndarray, shape (N + 1, 12), optional
        Initial nodal state [v, w, f, k]; default: the static state plus the scene's perturbation.
        Its v, w, k must satisfy the constraint E3; f and the rates are made consistent.
    base : StaticState, optional
        Reference rest state (for the default initial state); computed when not given.
    planar : bool, optional
        Solve only the in-plane unknowns; default: the scene's perturbation is in-plane.
    tip_load, follower_load : callable, optional
        Time-dependent tip load P(t) (N) and follower density F(t) (N/m) replacing the scene's.
    end_speed : callable, optional
        Speed V(t) (m/s) at which the held right end moves toward s = 0 along e3 (pre-stress the
        paper's way).
    space_weight : float
        Interval weight a_s of the box scheme.
    progress : bool or callable
        True prints a progress line on stderr; a callable receives the fraction done.
    checkpoint_every : float, optional
        Write a checkpoint (`rodstab.sim.checkpoint`) to ``checkpoint_path`` every
        ``checkpoint_every`` seconds of simulated time (rounded to whole steps); each one
        replaces the previous, atomically.
    checkpoint_path : str or Path, optional
        Checkpoint file (NPZ); required with ``checkpoint_every``.
    max_halvings : int
        A step whose Newton solve fails is retried as two half steps, at most this many times
        in a row (so down to dt / 2^max_halvings); records stay on the dt grid.  The count is in
        ``stats["halvings"]``; 0 turns this off.
    contact : {"stop", "ignore"}
        Every ``CONTACT_EVERY`` steps the centreline is checked for self-contact (two
        non-neighbouring segments closer than the diameter); "stop" raises `SelfContactError`
        (a `ConvergenceError`, with the trajectory so far), "ignore" lets the rod pass through
        itself as the contact-free model does.
    resume_from : str or Path, optional
        Resume from this checkpoint instead of starting at t = 0.  The inputs must be those of
        the run that wrote it (checked by fingerprint; ``t_end`` may grow); the result is then
        bit for bit that of the uninterrupted run with the same ``checkpoint_every``.
    time_rtol : float, optional
        Control the local error in time to this relative tolerance
        (`rodstab.sim.timecontrol`): dt is then the output step and the largest step, and each
        output interval is cut into as many equal sub-steps as the error estimate asks for.
        The controller's counts are in ``stats["time_control"]``.  Default: fixed steps of dt.

    Returns
    -------
    Trajectory
        On a Newton failure a `ConvergenceError` is raised whose ``partial`` is the trajectory
        computed until then.
    """
    num = scene.numerics
    t_end = num.t_end if t_end is None else t_end
    dt = num.time_step if dt is None else dt
    nodes = nodes or num.grid_nodes
    rho_inf = num.rho_inf if rho_inf is None else rho_inf
    if planar is None:
        planar = scene.is_planar
    if contact not in ("stop", "ignore"):
        raise SceneError("contact", f"must be stop or ignore, got {contact!r}")
    if scene.rod.mass_per_length == 0 and not scene.drag.model.acts:
        raise SceneError("rod.mass_per_length", "= 0 (overdamped) needs drag.law stokes or morrison")
    if scene.rod.mass_per_length == 0 and not planar:
        _require_held_spin(scene)
    t_wall = time.perf_counter()
    loads = dict(tip_load=tip_load, follower_load=follower_load, end_speed=end_speed)
    stepper = Stepper(scene, nodes, dt, rho_inf=rho_inf, planar=planar, space_weight=space_weight,
                      **loads)
    if time_rtol is not None:
        stepper.control = step_controller(scene, stepper, time_rtol)
    ck = _Checkpointing.of(scene, dt, checkpoint_every, checkpoint_path, resume_from,
                           dict(nodes=nodes, dt=dt, rho_inf=rho_inf, planar=planar,
                                space_weight=space_weight, record=record, initial=initial,
                                callables=loads, time_rtol=time_rtol))
    if ck.resumed is not None:
        start = ck.resumed.initial_state
    else:
        initial, start = _initial_state(scene, stepper, initial, base, nodes, planar,
                                        space_weight)
    n_steps = int(round(t_end / dt))
    recorder = _Recorder(scene, stepper, record, n_steps, dt)

    def settings(t_reached: float) -> dict:
        # the same keys whether the run finished or stopped early
        out = dict(nodes=nodes, dt=dt, rho_inf=rho_inf, t_end=t_reached,
                   space_weight=space_weight, planar=bool(planar),
                   newton_tol=num.newton_tol, initial_state=start, time_rtol=time_rtol)
        if ck.steps:
            out["checkpoint_every_steps"] = ck.steps
        if ck.resumed is not None:
            out["resumed_from_step"] = ck.resumed.step
        return out

    def partial(t_reached: float, failure: str | None = None) -> Trajectory:
        return recorder.result(y, stepper, time.perf_counter() - t_wall, settings(t_reached),
                               failure=failure)

    if ck.resumed is not None:
        y, yd, first = ck.restore(stepper, recorder, n_steps, t_end)
    else:
        y, yd = stepper.start(np.asarray(initial, float), num.newton_tol, num.newton_max_iter)
        recorder.add(0, 0.0, y)
        first = 0
    tol, max_iter = num.newton_tol, num.newton_max_iter
    report = _progress_printer(progress)
    for n in range(first, n_steps):
        t0, t1 = n * dt, (n + 1) * dt
        try:
            if stepper.control is None:
                y, yd = stepper.advance(y, yd, t0, dt, tol, max_iter, max_halvings)
            else:
                y, yd = stepper.advance_controlled(y, yd, t0, dt, tol, max_iter)
        except ConvergenceError as exc:
            exc.partial = partial(t0, failure=str(exc))
            raise
        if contact == "stop" and (n + 1) % CONTACT_EVERY == 0:
            hit = _self_contact(scene, stepper, recorder, y, t1)
            if hit is not None:
                recorder.add(n + 1, t1, y, force=True)
                hit.partial = partial(t1)
                raise hit
        recorder.add(n + 1, t1, y)
        if ck.due(n + 1, n_steps):
            ck.save(stepper, recorder, n + 1, t1, y, yd, start)
        if report and (n + 1) % max(1, n_steps // 20) == 0:
            report((n + 1) / n_steps)
    return recorder.result(y, stepper, time.perf_counter() - t_wall, settings(n_steps * dt))


def step_controller(scene: Scene, stepper: Stepper, rtol: float) -> StepController:
    """The controller of the local error in time for a stepper (see `rodstab.sim.timecontrol`).

    Its norm holds the curvatures, and the velocities when the rod has mass.  The angular
    velocities are left out: their own inertia (rho I, with I ~ d^2 A / 16) is negligible, so
    w is set by the compatibility k_t = w_s + k x w almost algebraically, its error follows the
    curvature's, and its rate carries the scheme's parasitic root (on the paper's rod it made the
    estimate 10x larger than the curvature's)."""
    if isinstance(rtol, bool) or not isinstance(rtol, (int, float)) or not 0.0 < rtol < 1.0:
        raise SceneError("time_rtol", f"must be a number in (0, 1), got {rtol!r}")
    dynamic = [K1, K2, K3] + ([V1, V2, V3] if scene.rod.mass_per_length > 0 else [])
    columns = np.array([c for c in stepper.comps if c in dynamic])
    scale = _scales(scene, stepper.op)[0][columns]
    return StepController(float(rtol), stepper.ga, columns, scale)


def _initial_state(scene: Scene, stepper: Stepper, initial, base, nodes: int, planar: bool,
                   space_weight: float):
    """The initial nodal state and how it was made: the one given, or a rest state (the one
    given, else the scene's under its loads, else the unloaded one past a fold) plus the
    scene's perturbation."""
    if initial is not None:
        return initial, "given"
    if scene.prestress.twist != 0.0 and base is None:
        return _twisted_initial_state(scene, nodes, planar, space_weight)
    base_scene = scene
    if base is None:
        check_determinate_rest(scene)
        try:
            base = static_state(scene, nodes, space_weight=space_weight)
            start = "static state under the scene's loads"
        except ConvergenceError:
            # past a fold there is no loaded rest state: start as the paper does, from the
            # unloaded pre-stressed rod, with the loads applied at t = 0
            base_scene = scene.with_values(**{"loads.follower_density": 0.0,
                                              "loads.tip_follower": 0.0})
            base = static_state(base_scene, nodes, space_weight=space_weight)
            start = "unloaded static state (no rest state under the full load), loads from t = 0"
    else:
        start = "given"
    initial = _perturbed_initial_state(base_scene, base, nodes, planar)
    # a pinned left end of a buckled rod is turned: the shape hangs from that angle
    stepper.set_left_angle(float(base.theta[0]))
    return initial, start


def _require_held_spin(scene: Scene) -> None:
    """An overdamped 3D rod needs an end that holds its turn about its own axis: the drag acts
    on the centreline's velocity only, so with no mass and both ends free to spin (a ball
    joint, a free end) nothing resists a rigid spin about the axis and each step is singular."""
    left, right = end(scene.ends.left, "ends.left"), end(scene.ends.right, "ends.right")
    if not any(e.held and e.orientation in ("all", "axis") for e in (left, right)):
        raise SceneError("rod.mass_per_length",
                         f"= 0 in a 3D run with ends {scene.ends.left}-{scene.ends.right}: no "
                         f"end holds the rod's spin about its axis and, without mass, nothing "
                         f"resists it; give the rod a mass, clamp or hinge an end, or run it "
                         f"planar")


def _twisted_initial_state(scene: Scene, nodes: int, planar: bool, space_weight: float):
    """(initial state, how it was made) of a twisted rod: its rest state under the scene's
    loads, or, where the load turns it about its chord and it has none (`turned_by_load`), the
    unloaded one, with the loads applied at t = 0."""
    from .critical3d import turned_by_load
    from .static3d import NoRestState, refine, twisted_rest_state
    turned, unloaded_rest = turned_by_load(scene)
    if turned:
        # the check has just solved the unloaded state on its grid: refined, not followed again
        scene = scene.with_values(**{"loads.follower_density": 0.0})
        start = "unloaded twisted rest state (no rest state under the load), loads from t = 0"
        base = refine(scene, unloaded_rest, nodes, space_weight=space_weight)
    else:
        start = ("twisted rest state under the scene's loads (the twist applied with the "
                 "approach, then the loads)")
        try:
            base = twisted_rest_state(scene, nodes, space_weight=space_weight)
        except NoRestState:
            # past the fold of the loaded branch: the unloaded state, the loads from t = 0
            scene = scene.with_values(**{"loads.follower_density": 0.0})
            start = ("unloaded twisted rest state (the loaded branch folds short of the load), "
                     "loads from t = 0")
            base = twisted_rest_state(scene, nodes, space_weight=space_weight)
    return _perturbed_initial_state(scene, base, nodes, planar), start


def _self_contact(scene: Scene, stepper: Stepper, recorder, y, t: float):
    """A `SelfContactError` when two non-neighbouring segments are closer than the diameter."""
    d = scene.rod.diameter
    dist, i, j = closest_approach(recorder._positions(y), d, stepper.op.h, within=d)
    if dist >= d:
        return None
    h = stepper.op.h
    return SelfContactError(time=t, distance=dist, s_pair=((i + 0.5) * h, (j + 0.5) * h),
                            diameter=d)


@dataclass
class _Checkpointing:
    """A run's checkpoints (`rodstab.sim.checkpoint`): the interval in steps, the file, the
    fingerprint of the run's inputs, the checkpoint resumed from."""

    steps: int | None = None
    path: object = None
    fingerprint: str | None = None
    resumed: object = None
    resume_from: object = None

    @classmethod
    def of(cls, scene, dt, every, path, resume_from, inputs) -> "_Checkpointing":
        if every is None and resume_from is None:
            return cls()
        from . import checkpoint as ck
        steps = None
        if every is not None:
            steps = ck.interval_steps(every, dt)
            if path is None:
                raise SceneError("checkpoint_path", "is needed with checkpoint_every")
        fingerprint = ck.run_fingerprint(scene, **inputs)
        resumed = ck.load_checkpoint(resume_from) if resume_from is not None else None
        return cls(steps, path, fingerprint, resumed, resume_from)

    def restore(self, stepper, recorder, n_steps: int, t_end: float):
        from . import checkpoint as ck
        if self.resumed.step > n_steps:
            raise SceneError("t_end", f"= {t_end:g} s ends before the checkpoint at "
                                      f"t = {self.resumed.t:g} s")
        ck.restore(self.resumed, stepper, recorder, self.fingerprint, self.resume_from)
        return np.array(self.resumed.y), np.array(self.resumed.ydot), self.resumed.step

    def due(self, step: int, n_steps: int) -> bool:
        return bool(self.steps) and step % self.steps == 0 and step < n_steps

    def save(self, stepper, recorder, step, t, y, yd, start) -> None:
        from . import checkpoint as ck
        ck.save_checkpoint(self.path, ck.capture(stepper, recorder, step, t, y, yd, start,
                                                 self.fingerprint))
        # no factorisation is saved: drop it here too, so that the next step is the same
        # arithmetic whether this run goes on or a resumed one starts from the file
        stepper.factors = None


def _progress_printer(progress):
    if callable(progress):
        return progress
    if progress:
        return lambda frac: print(f"\rsimulate: {100 * frac:5.1f} %", end="\n" if frac >= 1 else "",
                                  file=sys.stderr, flush=True)
    return None


class _Recorder:
    """Keeps only what the `RecordSpec` asks for."""

    def __init__(self, scene, stepper, spec: RecordSpec, n_steps, dt):
        self.scene, self.spec, self.stepper = scene, spec, stepper
        op = stepper.op
        self.h = op.h
        self.s = op.s
        self.mid = int(np.argmin(np.abs(op.s - 0.5 * op.length)))
        self.t: list = []
        self.data: dict[str, list] = {}
        self.shape_times = sorted(spec.shapes_at)
        self.shape_steps = {int(round(t / dt)) for t in self.shape_times}
        self.pos_idx = [int(np.argmin(np.abs(op.s - s))) for s in spec.positions_at]
        self.state_idx = [int(np.argmin(np.abs(op.s - s))) for s in spec.state_at]
        self.planar = stepper.comps.size == 6
        self.clamp = np.array([0.0, 0.0, scene.prestress.end_to_end * scene.rod.length])
        self.held_right = end(scene.ends.right).held

    def _positions(self, y):
        st = self.stepper
        kb = st.op.averages(y)[0][:, K]
        if self.planar:
            return reconstruct_planar(kb[:, 1], self.h, st.theta0, st.r0, st.op.space_weight)[1]
        return reconstruct(kb, self.h, st.frame0, st.r0)[1]

    def add(self, n, t, y, force=False):
        """Record step n at time t (``force``: record it whatever ``every`` says, with its
        shape: the last state before a stop)."""
        spec = self.spec
        keep_shape = force or n in self.shape_steps
        if n % spec.every and not keep_shape:
            return
        need_pos = spec.closure or spec.positions_at or keep_shape or spec.out_of_plane
        pos = self._positions(y) if need_pos else None
        if keep_shape:
            self.data.setdefault("shapes", []).append(pos)
            self.data.setdefault("shape_times", []).append(t)
        if n % spec.every and not force:
            return
        self.t.append(t)
        d = self.data
        if spec.shear_midspan:
            d.setdefault("shear_midspan", []).append(y[self.mid, F1])
        if spec.positions_at:
            d.setdefault("positions", []).append(pos[self.pos_idx])
        if spec.state_at:
            d.setdefault("state", []).append(y[self.state_idx])
        if spec.closure:
            if self.held_right:
                target = self.clamp.copy()
                target[2] -= self.stepper.travel
                d.setdefault("closure", []).append(np.linalg.norm(pos[-1] - target)
                                                   / self.scene.rod.length)
            else:
                d.setdefault("closure", []).append(0.0)
        if spec.out_of_plane:
            d.setdefault("out_of_plane", []).append(np.max(np.abs(pos[:, 1])))
        if spec.energy:
            op = self.stepper.op
            yb = op.averages(y)[0]
            kin = 0.5 * self.h * np.sum(op.mass * np.sum(yb[:, V] ** 2, 1)
                                        + np.sum(op.inertia * yb[:, W] ** 2, 1))
            ela = 0.5 * self.h * np.sum(op.stiffness * yb[:, K] ** 2)
            d.setdefault("kinetic", []).append(kin)
            d.setdefault("elastic", []).append(ela)

    def result(self, y, stepper, runtime, settings, failure=None):
        records = {k: np.asarray(v) for k, v in self.data.items()}
        stats = dict(stepper.stats)
        if stepper.control is not None:
            stats["time_control"] = dict(stepper.control.stats)
        return Trajectory(t=np.asarray(self.t), records=records, state=y.copy(), stats=stats,
                          runtime_s=runtime, settings=settings, s=self.s.copy(), failure=failure)
