"""The simulator's step map over one period, and its exact tangent.

A periodic orbit of the discrete rod is a fixed point of P(x, T): the generalized-alpha step of
`rodstab.sim.integrator` applied N times with the step dt = T / N.  Its state x is the nodal
unknowns y and the rates ydot of the differential unknowns (v, w, k): the method carries both, so
both belong to the map.  Every component is scaled by the solver's own unknown scales (rates
times the scene's time scale), so that x is O(1).

The tangent of one step follows from differentiating the step's residual
R(y1; y0, yd0, dt) = 0 (`Stepper.residual`)::

    yd1 = (y1 - y0) / (gamma dt) - (1 - gamma) / gamma yd0
    R   = r(avg(yd0 + alpha_m (yd1 - yd0)), avg and diff of y0 + alpha_f (y1 - y0))

so that, with A the Newton matrix at the converged y1 (factored afresh: the simplified Newton of a
time run keeps an older one),

    A dy1 = -(dR/dy0 dy0 + dR/dyd0 dyd0 + dR/ddt ddt).

The interval Jacobians are linear in the two weights the step gives them: ``node_blocks(yb, c_d,
c_y) = c_d B_d + c_y B_y(yb)``, so B_d (constant) and B_y (per step) give every derivative above.
The boundary rows and the held end's closure rows depend on y1 only, since the orbit's left end is
clamped (a turning left end would add its frame to the state).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ConvergenceError, SceneError
from ..model import end, load
from ..scene import Scene
from ..sim.discrete import K2
from ..sim.integrator import DIFFERENTIAL, Stepper
from ..sim.kinematics import reconstruct_planar

#: components of the out-of-plane family at a planar state (v2, w1, w3, f2, k1, k3)
OUT_OF_PLANE = np.array([1, 3, 5, 7, 9, 11])


def mid_span_amplitude(shapes: np.ndarray) -> float:
    """Half the peak-to-peak e1 excursion of the node nearest mid-span over shapes
    (n, N + 1, 3), in m: the amplitude `rodstab.analysis.summary` reports for a time run."""
    return 0.5 * float(np.ptp(shapes[:, shapes.shape[1] // 2, 0]))


def require_orbit_scene(scene: Scene) -> None:
    """Reject scenes whose period map this module does not build, naming the key."""
    if not end(scene.ends.left).clamps:
        raise SceneError("ends.left", f"= {scene.ends.left!r}: periodic orbits need a clamped "
                                      "left end (a turning end's frame is not part of their "
                                      "state yet); allowed: clamped")
    if scene.loads.follower_density == 0.0 and scene.loads.tip_follower == 0.0:
        raise SceneError("loads", "no follower load: a rod without one has no beating cycle")


#: the body-frame triples of a nodal state (v, w, f, k): the columns a turn about the chord mixes
TRIPLES = (0, 3, 6, 9)


def turned(a: np.ndarray, angle: float) -> np.ndarray:
    """Nodal unknowns or rates (..., 12) of the rod turned about the chord by ``angle``, each
    section turned back about its tangent so that the clamps stay still: every body-frame triple
    u goes to R_e3(angle) u, and the centreline turns by +angle about e3."""
    c, s = np.cos(angle), np.sin(angle)
    out = np.array(a, float, copy=True)
    for j in TRIPLES:
        out[..., j] = c * a[..., j] - s * a[..., j + 1]
        out[..., j + 1] = s * a[..., j] + c * a[..., j + 1]
    return out


class ChordTurn:
    """The turn about the chord as it acts on a 3D `PeriodMap`'s scaled state.

    It maps cycles to cycles when both ends lie on the e3 axis and the section is isotropic (the
    equations are then unchanged by it); `shooting.shoot` takes it to converge cycles that come
    back turned and to remove the family of turned copies.
    """

    def __init__(self, pmap: "PeriodMap"):
        op = pmap.stepper.op
        if pmap.nc != 12:
            raise ValueError("a turn about the chord acts on the 3D map's state")
        if op.stiffness[0] != op.stiffness[1] or op.inertia[0] != op.inertia[1]:
            raise SceneError("rod.I2", "a rod whose section is not isotropic has no turn "
                                       "about its chord; allowed: I2 = I1")
        self.pmap = pmap

    def apply(self, x: np.ndarray, angle: float) -> np.ndarray:
        """The scaled state x turned by ``angle`` (rad)."""
        y, yd = self.pmap.unpack(x)
        return self.pmap.pack(turned(y, angle), turned(yd, angle))

    def generator(self, x: np.ndarray) -> np.ndarray:
        """d/d angle of `apply` at angle 0: the turn's direction at x (linear in x)."""
        y, yd = self.pmap.unpack(x)
        return self.pmap.pack(_generator(y), _generator(yd))


#: the polar triples (velocity, internal force) and the axial ones (angular velocity,
#: curvature) of a nodal state: a reflection flips them differently
POLAR, AXIAL = (0, 6), (3, 9)


def mirrored(a: np.ndarray, azimuth: float) -> np.ndarray:
    """Nodal unknowns or rates (..., 12) of the rod reflected in the plane through the chord at
    ``azimuth`` (rad; the centreline's azimuth a goes to 2 azimuth - a).

    In the plane at azimuth 0 (e2 -> -e2), with the frame (d1, -d2, d3) of the reflected
    sections kept right-handed, a polar vector's body components go to (u1, -u2, u3) and an axial
    vector's to (-u1, u2, -u3); the clamps' frames (d1 = e1, d2 = e2) stay still.  Another plane
    is that one turned (`turned`).
    """
    out = turned(np.array(a, float), -azimuth)
    for j in POLAR:
        out[..., j + 1] *= -1.0
    for j in AXIAL:
        out[..., j] *= -1.0
        out[..., j + 2] *= -1.0
    return turned(out, azimuth)


class ChordMirror:
    """The reflection in a plane through the chord as it acts on a 3D `PeriodMap`'s state.

    Like the turn (`ChordTurn`), it maps the rod's motions to motions when both ends lie on the
    chord and the section is isotropic.  A swing about the chord is its own reflection half a
    period later, S P(x, T/2) = x (S the reflection): shot on half the period in that form
    (`shooting.shoot` with ``symmetry``), it loses the turned copies and the drift (the turn's
    multiplier is -1 for the half-period map), and a mode that breaks the reflection, whose
    multiplier nears +1 at a symmetry-breaking bifurcation, nears -1 there instead.
    """

    def __init__(self, pmap: "PeriodMap", azimuth: float):
        ChordTurn(pmap)            # the same conditions, checked once
        self.pmap, self.azimuth = pmap, float(azimuth)

    def apply(self, x: np.ndarray) -> np.ndarray:
        y, yd = self.pmap.unpack(x)
        return self.pmap.pack(mirrored(y, self.azimuth), mirrored(yd, self.azimuth))


def _generator(a: np.ndarray) -> np.ndarray:
    out = np.zeros_like(a)
    for j in TRIPLES:
        out[..., j] = -a[..., j + 1]
        out[..., j + 1] = a[..., j]
    return out


@dataclass
class _StepLinearisation:
    """What the tangent of one step needs: the factored Newton matrix at the converged state,
    B_y at the alpha_f point and the increment y1 - y0 (for the derivative in dt)."""

    factors: tuple
    blocks_y: np.ndarray
    increment: np.ndarray


def _apply_blocks(blocks: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Interval rows of a block-bidiagonal operator applied to nodal vectors.

    blocks (N, nc, 2 nc); d (k, N + 1, nc) -> (k, N, nc).
    """
    pairs = np.concatenate([d[:, :-1], d[:, 1:]], axis=2)
    return np.einsum("nij,knj->kni", blocks, pairs)


class PeriodMap:
    """N generalized-alpha steps of one scene's rod, the state they act on, and their tangent.

    Parameters
    ----------
    scene : Scene
        The rod; its loads are held constant (an autonomous system).
    nodes : int
        Grid points of the simulator.
    steps : int
        Steps per period N (the step is T / N).
    planar : bool
        Solve the in-plane unknowns only.
    """

    def __init__(self, scene: Scene, nodes: int, steps: int, planar: bool = True):
        require_orbit_scene(scene)
        num = scene.numerics
        self.scene, self.nodes, self.steps = scene, nodes, int(steps)
        self.stepper = Stepper(scene, nodes, 1.0, rho_inf=num.rho_inf, planar=planar)
        st = self.stepper
        self.comps = st.comps
        self.nc = st.nc
        col = st.col_scale[:self.nc]
        self.rate_pos = np.flatnonzero(np.isin(self.comps, DIFFERENTIAL))
        self.y_scale = col
        self.rate_scale = col[self.rate_pos] / st.T
        self.size = nodes * (self.nc + self.rate_pos.size)
        self.tol, self.max_iter = num.newton_tol, num.newton_max_iter
        ga = st.ga
        self._blocks_d = None      # B_d: the rates' blocks, the same at every state
        self._ga = ga
        self.linearisation: list[_StepLinearisation] = []
        self.path: list[np.ndarray] = []
        self.param, self.value = None, None

    # -- the continuation parameter ------------------------------------------------------------
    def set_param(self, name: str, value: float) -> None:
        """Hold the load ``name`` (``follower_density`` N/m, or ``tip_follower`` N) at value."""
        st = self.stepper
        if load(name).distributed:
            st.follower_load = lambda t: value
        else:
            if not end(self.scene.ends.right).free:
                raise SceneError("param", f"{name} needs a free right end")
            st.tip_load = lambda t: value
        self.param, self.value = name, float(value)
        st.factors = None

    def _param_rows(self) -> np.ndarray:
        """dR/dp of one step, scaled (the load enters linearly and does not depend on the
        state: +1 in each interval's E1_3 row, or in the free end's f3 row)."""
        st = self.stepper
        out = np.zeros(st.system.n)
        nb = self.nc // 2
        if load(self.param).distributed:
            row = int(np.flatnonzero(self.comps == 2)[0])
            out[nb + row:st.system.n - nb:self.nc] = 1.0
        else:
            out[st.system.n - nb + int(np.flatnonzero(st.rcols3 == 8)[0])] = 1.0
        return out * st.row_scale

    # -- state vectors -----------------------------------------------------------------------
    def pack(self, y: np.ndarray, yd: np.ndarray) -> np.ndarray:
        """Scaled state vector from nodal y and ydot of shape (N + 1, 12)."""
        ys = y[:, self.comps] / self.y_scale
        rs = yd[:, self.comps[self.rate_pos]] / self.rate_scale
        return np.concatenate([ys.ravel(), rs.ravel()])

    def unpack(self, x: np.ndarray):
        """Nodal y and ydot (N + 1, 12) of a scaled state vector."""
        n, nc = self.nodes, self.nc
        y = np.zeros((n, 12))
        yd = np.zeros((n, 12))
        y[:, self.comps] = x[:n * nc].reshape(n, nc) * self.y_scale
        yd[:, self.comps[self.rate_pos]] = x[n * nc:].reshape(n, -1) * self.rate_scale
        return y, yd

    def _split(self, X: np.ndarray):
        """Columns (k, size) of scaled tangent vectors -> (k, N + 1, nc) dy and drates."""
        n, nc = self.nodes, self.nc
        k = X.shape[0]
        dy = X[:, :n * nc].reshape(k, n, nc) * self.y_scale
        dyd = np.zeros((k, n, nc))
        dyd[:, :, self.rate_pos] = X[:, n * nc:].reshape(k, n, -1) * self.rate_scale
        return dy, dyd

    def _join(self, dy: np.ndarray, dyd: np.ndarray) -> np.ndarray:
        k = dy.shape[0]
        return np.concatenate([(dy / self.y_scale).reshape(k, -1),
                               (dyd[:, :, self.rate_pos] / self.rate_scale).reshape(k, -1)], 1)

    # -- the map -----------------------------------------------------------------------------
    def _set_step(self, period: float) -> float:
        dt = period / self.steps
        if dt != self.stepper.dt:
            self.stepper.dt = dt
            self.stepper.factors = None
        return dt

    def start(self, y: np.ndarray, period: float) -> np.ndarray:
        """Scaled state from nodal unknowns y alone: rates and f made consistent by the
        simulator's self-starting sub-step at the step of this period."""
        self._set_step(period)
        y, yd = self.stepper.start(np.asarray(y, float), self.tol, self.max_iter)
        return self.pack(y, yd)

    def advance(self, x: np.ndarray, period: float, *, linearise: bool = False,
                keep_path: bool = False) -> np.ndarray:
        """P(x, T): the state after one period.  ``linearise`` keeps what `tangent` needs;
        ``keep_path`` keeps the nodal y of each step (for shapes and records)."""
        dt = self._set_step(period)
        st = self.stepper
        y, yd = self.unpack(x)
        if linearise:
            self.linearisation = []
        if keep_path:
            self.path = [y.copy()]
        for n in range(self.steps):
            t0 = n * dt
            try:
                y1, yd1 = st.step(y, yd, t0, self.tol, self.max_iter)
            except ConvergenceError as exc:
                what = str(exc).rsplit(" (", 1)[0]
                raise ConvergenceError(f"the period map failed at step {n + 1} of "
                                       f"{self.steps} ({what})", time=t0 + dt,
                                       iteration=exc.iteration, residual=exc.residual) from None
            if linearise:
                self.linearisation.append(self.linearise_step(y, y1, dt))
            y, yd = y1, yd1
            if keep_path:
                self.path.append(y.copy())
        return self.pack(y, yd)

    def walk(self, x: np.ndarray, dt: float, steps: int) -> list[np.ndarray]:
        """Scaled states after each of ``steps`` steps of length dt from x (x itself first)."""
        self._set_step(dt * self.steps)
        y, yd = self.unpack(x)
        out = [np.asarray(x, float)]
        for n in range(steps):
            y, yd = self.stepper.step(y, yd, n * dt, self.tol, self.max_iter)
            out.append(self.pack(y, yd))
        return out

    def linearise_along(self, path: list, period: float) -> None:
        """Linearise along given nodal states y_0 .. y_N (e.g. a planar orbit's, for the 3D
        tangent of its out-of-plane family) instead of along a run of this map."""
        if len(path) != self.steps + 1:
            raise ValueError(f"path has {len(path)} states, the map needs {self.steps + 1}")
        dt = self._set_step(period)
        self.linearisation = [self.linearise_step(path[n], path[n + 1], dt)
                              for n in range(self.steps)]

    def centrelines(self, path) -> np.ndarray:
        """Centrelines (len(path), N + 1, 3) of planar nodal states, from their curvature."""
        op, st = self.stepper.op, self.stepper
        return np.asarray([reconstruct_planar(op.averages(y)[0][:, K2], op.h, st.theta0, st.r0,
                                              op.space_weight)[1] for y in path])

    def subspace(self, components) -> np.ndarray:
        """Indices of the scaled state vector that hold the given 3D components (0-11)."""
        n, nc = self.nodes, self.nc
        in_y = np.flatnonzero(np.isin(self.comps, components))
        in_rate = np.flatnonzero(np.isin(self.comps[self.rate_pos], components))
        idx_y = (np.arange(n)[:, None] * nc + in_y[None]).ravel()
        idx_r = n * nc + (np.arange(n)[:, None] * self.rate_pos.size + in_rate[None]).ravel()
        return np.concatenate([idx_y, idx_r])

    def linearise_step(self, y0: np.ndarray, y1: np.ndarray, dt: float) -> _StepLinearisation:
        """Factor the Newton matrix at a converged step y0 -> y1 (also used by the next
        step's simplified Newton)."""
        st, ga = self.stepper, self._ga
        yb = st.op.averages(y0 + ga.alpha_f * (y1 - y0))[0]
        st.refactor(yb, y1, y0, ga, dt)
        blocks_y = st.op.node_blocks(yb, 0.0, 1.0, self.comps)
        if self._blocks_d is None:
            self._blocks_d = st.op.node_blocks(yb, 1.0, 0.0, self.comps)
        return _StepLinearisation(st.factors, blocks_y, (y1 - y0)[:, self.comps])

    def tangent(self, X: np.ndarray, dperiod: np.ndarray | None = None,
                dparam: np.ndarray | None = None) -> np.ndarray:
        """dP/dx X + dP/dT dT + dP/dp dp along the last `advance(..., linearise=True)`.

        Parameters
        ----------
        X : ndarray, shape (k, size) or (size,)
            Scaled state perturbations.
        dperiod : ndarray, shape (k,), optional
            Period perturbations (s).
        dparam : ndarray, shape (k,), optional
            Perturbations of the parameter set by `set_param`.
        """
        if not self.linearisation:
            raise RuntimeError("tangent needs advance(..., linearise=True) first")
        single = X.ndim == 1
        X = np.atleast_2d(X)
        k = X.shape[0]
        ddt = np.zeros(k) if dperiod is None else np.asarray(dperiod, float) / self.steps
        st, ga = self.stepper, self._ga
        dt = st.dt
        a1 = ga.alpha_m / (ga.gamma * dt)
        c_rate = 1.0 - ga.alpha_m / ga.gamma
        nb = self.nc // 2
        dy, dyd = self._split(X)
        param_rows = None
        if dparam is not None and np.any(dparam):
            if self.param is None:
                raise RuntimeError("tangent in a parameter needs set_param first")
            param_rows = self._param_rows()[None] * np.asarray(dparam, float)[:, None]
        for lin in self.linearisation:
            dinc = lin.increment[None] * ddt[:, None, None] / dt ** 2    # -(d yd1/d dt) gamma
            through_rates = -a1 * dy + c_rate * dyd - (ga.alpha_m / ga.gamma) * dinc
            rows = (_apply_blocks(self._blocks_d, through_rates)
                    + _apply_blocks(lin.blocks_y, (1.0 - ga.alpha_f) * dy))
            rhs = np.zeros((k, st.system.n))
            rhs[:, nb:st.system.n - nb] = rows.reshape(k, -1)
            rhs *= st.row_scale
            if param_rows is not None:
                rhs += param_rows
            st.factors = lin.factors
            sol = st.solve(-rhs.T).T
            dy1 = sol.reshape(k, self.nodes, self.nc) * self.y_scale
            dyd = (dy1 - dy) / (ga.gamma * dt) - (1 - ga.gamma) / ga.gamma * dyd - dinc / ga.gamma
            dy = dy1
        out = self._join(dy, dyd)
        return out[0] if single else out
