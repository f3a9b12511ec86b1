"""3D rest states on the simulator's own discrete equations.

At rest v = w = 0, the kinematic equations (E3, E4 of `rodstab.sim.discrete`) hold trivially and
what remains is the balance of forces and moments in the body frame, interval by interval:

    f_s + k x f + F e3 = 0,     B k_s + k x B k - f x e3 = 0,

6 N equations for the 6 (N + 1) nodal unknowns (f, k): the follower load is constant in the body
frame, so the shape enters only through the right end.  The last six conditions are the right
end's: its fixed force and curvature components (`rodstab.model.ENDS`) and, for a held end, the
geometric closure of `rodstab.sim.closure` (the reconstructed end reaches its support and, for a
clamp, its frame).  The left end is clamped.

The planar rest state (`rodstab.sim.static.static_state`) is always a solution of the untwisted
rod.  Where the planar state has a real out-of-plane eigenvalue in the right half-plane (the
simulator's pencil, `rodstab.sim.linearize`), the rest state is the one the rod settles into when
let go from the planar one along that mode (`spatial_rest_state`).

A twisted rod (``prestress.twist``: the right clamp turned about the chord) is never planar.
Its rest state is followed from the nearly straight rod along the path on which the twist is
applied with the approach of the ends: at path parameter tau, L_ee / L = 1 - tau (1 - e) and
the clamp has turned tau T turns, from a small tau (the planar state there, barely bent) to
tau = 1 (`twisted_rest_state`).  The turns are counted by that path; the clamp condition sees
them only modulo one.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import ConvergenceError, NothingFound, SceneError
from ..files import PlainData
from ..model import clamp_frame, end
from ..scene import Scene
from .closure import SpatialClamp
from .discrete import FULL
from .integrator import operator_for
from .kinematics import principal_plane, reconstruct
from .static import static_state

__all__ = ["SpatialRest", "NoRestState", "spatial_rest_state", "twisted_rest_state", "refine",
           "follow_load", "out_of_plane_growth", "turns_freely", "OUT_OF_PLANE"]

#: out-of-plane unknowns (v2, w1, w3, f2, k1, k3)
OUT_OF_PLANE = np.array([1, 3, 5, 7, 9, 11])
#: a rest state farther than this (relative to L) from every plane through the chord is
#: non-planar
PLANAR_TOL = 1e-8


class NoRestState(NothingFound):
    """The planar state is unstable out of its plane and the rod does not come to rest (it
    drifts: turns steadily about its chord)."""


@dataclass(frozen=True)
class SpatialRest(PlainData):
    """A rest state of the 3D discrete rod.

    Attributes
    ----------
    s : ndarray, shape (N + 1,)
    state : ndarray, shape (N + 1, 12)
        Nodal [v, w, f, k] (body frame; v = w = 0).
    positions : ndarray, shape (N + 1, 3)
    frames : ndarray, shape (N + 1, 3, 3)
    planar : bool
        The state lies in one plane through the chord.
    non_planarity : float
        Largest distance (m) of a node from the principal plane through the chord.
    plane_angle : float
        Angle (degrees, in [0, 180)) of that plane about the chord, from the (e1, e3) plane:
        90 for a rod that has turned its buckling plane.
    growth : float
        Largest real part (1/s) of the planar state's non-neutral out-of-plane eigenvalues (the
        reason a non-planar state was sought when positive); nan for a twisted rod, whose state
        does not branch from a planar one.
    iterations : int
    residual : float
        Largest scaled residual at the solution.
    runtime_s : float
    settings : dict
    turn : ndarray or None
        For a rod free to turn about its chord: that turn, the null vector of the scaled
        static Jacobian, node by node (N + 1, 6) over (f, k).
    """

    s: np.ndarray
    state: np.ndarray
    positions: np.ndarray
    frames: np.ndarray
    planar: bool
    non_planarity: float
    plane_angle: float
    growth: float
    iterations: int
    residual: float
    runtime_s: float
    settings: dict = field(default_factory=dict)
    turn: np.ndarray | None = field(default=None, repr=False)

    def state_vector(self) -> np.ndarray:
        """Nodal state (N + 1, 12) to start a time run or linearise about."""
        return self.state.copy()


def out_of_plane_growth(scene: Scene, state: np.ndarray) -> tuple[float, np.ndarray]:
    """Largest real out-of-plane eigenvalue (1/s) of a planar rest state (its discrete pencil;
    the neutral turn about the chord left out) and the nodal out-of-plane components (N + 1, 6)
    of its mode: a positive one is a static instability, from which a non-planar rest state
    branches.  -inf when the pencil has no real eigenvalue."""
    growth, mode, _ = _out_of_plane_modes(scene, state)
    return growth, mode


def resolved_band(scene: Scene, nodes: int) -> float:
    """Modulus (1/s) below which the pencil's eigenvalues belong to modes the grid resolves:
    that of the bending mode of N / 4 half-waves.  Above it lie the box scheme's grid modes
    (undamped torsion and axial waves whose real parts come out slightly positive about a 3D
    state, growing with the grid) and the pencil's infinite eigenvalues, which can come out
    real."""
    from ..model import time_scale
    quarter = np.pi * (nodes - 1) / 4
    return (quarter ** 2 if scene.rod.mass_per_length > 0 else quarter ** 4) / time_scale(scene)


def turns_freely(scene: Scene) -> bool:
    """Whether the rod's rest states can turn about the chord at no cost: an isotropic section,
    the left end clamped on the chord and the right one held by a clamp (on the chord) or a
    ball joint.  A hinge holds the turn."""
    rod, right = scene.rod, end(scene.ends.right)
    return (abs(rod.EI1 - rod.EI2) <= 1e-12 * rod.EI2 and right.held
            and (right.clamps or right.pins))


def _out_of_plane_modes(scene: Scene, state: np.ndarray):
    """(growth, its mode, the neutral mode or None) of `out_of_plane_growth`."""
    from .linearize import discrete_modes
    from ..model import time_scale
    lam, vecs = discrete_modes(scene, state, OUT_OF_PLANE)
    tiny = 1e-8 / time_scale(scene)
    zero = np.zeros(lam.size, bool)
    neutral = None
    if turns_freely(scene) and lam.size:
        # the neutral turn: the eigenvalue nearest zero (zero to rounding)
        k0 = int(np.argmin(np.abs(lam)))
        zero[k0] = True
        neutral = np.real(vecs[k0])
    real = ((np.abs(lam.imag) <= np.maximum(tiny, 1e-12 * np.abs(lam))) & ~zero
            & (np.abs(lam) < resolved_band(scene, state.shape[0])))
    if not np.any(real):
        return -np.inf, np.zeros((state.shape[0], 6)), neutral
    k = np.flatnonzero(real)[np.argmax(lam.real[real])]
    return float(lam.real[k]), np.real(vecs[k]), neutral


def spatial_rest_state(scene: Scene, nodes: int | None = None, *, space_weight: float = 0.5,
                       planar=None, growth: float | None = None) -> SpatialRest:
    """The rest state of a scene in 3D: the planar one where it is stable out of its plane,
    else the non-planar one that branches from it; for a twisted rod `twisted_rest_state`.

    Where the planar state has a growing real out-of-plane mode (a static instability), the
    rod is let go from it along that mode: an overdamped copy (no mass, Stokes drag: the rest
    states do not depend on either) is run until its shape stops changing, and Newton on the
    static equations polishes the state it reached.  The state found is thus one the rod
    settles into, stable to small disturbances at least in the overdamped dynamics.

    Parameters
    ----------
    scene : Scene
        Left end clamped.
    nodes : int, optional
        Grid points (default ``scene.numerics.nodes``).
    planar : StaticState, optional
        The planar rest state, if already computed on this grid.
    growth : float, optional
        Its `out_of_plane_growth`, if already computed (with ``planar``).

    Returns
    -------
    SpatialRest

    Raises
    ------
    ConvergenceError
        When Newton fails on the relaxed state, or the rod returns to the planar state it left
        (iteration, residual), the planar state kept in ``partial``.
    """
    t0 = time.perf_counter()
    if not end(scene.ends.left).clamps:
        raise SceneError("ends.left", f"= {scene.ends.left!r}: 3D rest states need a clamped "
                                      "left end")
    nodes = nodes or scene.numerics.grid_nodes
    if scene.prestress.twist != 0.0:
        return twisted_rest_state(scene, nodes, space_weight=space_weight)
    base = planar if planar is not None else static_state(scene, nodes, space_weight=space_weight)
    problem = _Statics(scene, nodes, space_weight)
    y0 = base.state_vector()
    if growth is None or planar is None:
        growth, _ = out_of_plane_growth(scene, y0)
    if growth <= 0.0:
        return problem.result(y0, growth, 0, t0)
    try:
        y, its = problem.newton(_relaxed(scene, y0, nodes, space_weight))
    except ConvergenceError as exc:
        exc.partial = problem.result(y0, growth, 0, t0)
        raise
    out = problem.result(y, growth, its, t0)
    if out.planar and turns_freely(scene):
        raise NoRestState(f"the planar state is unstable out of its plane (growth {growth:.4g} "
                          f"1/s) and the rod, free to turn about its chord, came back to a turned "
                          f"copy of it: no rest state", partial=out)
    if out.planar and min(out.plane_angle, 180.0 - out.plane_angle) < 1e-3:
        raise ConvergenceError(f"3D statics: the planar state is unstable out of its plane "
                               f"(growth {growth:.4g} 1/s) but the relaxed rod returned to it",
                               time=None, iteration=its, residual=out.residual, partial=out)
    return out


#: first step of the twist path's parameter tau, and the smallest before giving up
TWIST_PATH_STEP, TWIST_PATH_MIN_STEP = 1.0 / 16, 1.0 / 4096


def twisted_rest_state(scene: Scene, nodes: int, *, space_weight: float = 0.5) -> SpatialRest:
    """The rest state of a rod whose right clamp is turned by ``prestress.twist`` turns.

    Followed in tau from the barely bent planar state at tau = `TWIST_PATH_STEP` to tau = 1,
    with L_ee / L = 1 - tau (1 - e) and the twist tau T (the twist applied with the approach):
    Newton at each tau from the secant predictor, the step in tau grown after an easy solve and
    halved after a failed one.  A follower load is then applied along `follow_load`.

    Raises
    ------
    ConvergenceError
        When the step falls below `TWIST_PATH_MIN_STEP` (a fold of the twisted branch, or a
        bifurcation on it), with the parameters reached; ``partial`` is the last state found.
    NoRestState
        The loaded branch folds before the scene's load (`follow_load`).
    """
    t0 = time.perf_counter()
    e, T = scene.prestress.end_to_end, scene.prestress.twist
    problem = _Statics(scene, nodes, space_weight)
    # the twist is applied unloaded, then the load (a loaded path folds where the load alone
    # would not yet)
    load = problem.follower
    problem.follower = 0.0

    def at(tau):
        problem.set_path(1.0 - tau * (1.0 - e), tau * T)

    tau = TWIST_PATH_STEP
    start = scene.with_values(**{"prestress.end_to_end": 1.0 - tau * (1.0 - e),
                                 "prestress.twist": 0.0})
    y = static_state(start, nodes, space_weight=space_weight).state_vector()
    at(tau)
    y, total = problem.newton(y)
    previous, step = None, TWIST_PATH_STEP
    while tau < 1.0:
        trial_tau = min(1.0, tau + step)
        guess = y if previous is None else y + (y - previous[1]) * ((trial_tau - tau)
                                                                    / (tau - previous[0]))
        at(trial_tau)
        try:
            trial, its = problem.newton(guess, max_iter=15)
        except ConvergenceError as exc:
            step *= 0.5
            if step < TWIST_PATH_MIN_STEP:
                at(tau)
                raise ConvergenceError(
                    f"3D statics: the twisted rest state could not be followed past "
                    f"{tau * T:.4g} turns at L_ee/L = {1.0 - tau * (1.0 - e):.8g} (a fold or "
                    f"a bifurcation of the twisted branch)", time=None, iteration=exc.iteration,
                    residual=exc.residual,
                    partial=problem.result(y, float("nan"), total, t0)) from None
            continue
        previous, y, tau, total = (tau, y), trial, trial_tau, total + its
        if its <= 4:
            step = min(2.0 * step, 0.25)
    if load != 0.0:
        y, its = follow_load(problem, y, load)
        total += its
    return problem.result(y, float("nan"), total, t0)


#: first and largest step of `follow_load` and the smallest before a fold is declared
#: (dimensionless, F L^3 / EI)
LOAD_STEP, LOAD_MAX_STEP, LOAD_MIN_STEP = 4.0, 32.0, 2e-4


def follow_load(problem: "_Statics", y: np.ndarray, target: float) -> tuple[np.ndarray, int]:
    """Follow a rest state (of ``problem``, at its load zero) to the follower density ``target``
    (N/m): Newton from a secant predictor, the step doubled after easy solves and halved after
    failures.  Returns (state, iterations).

    Raises
    ------
    NoRestState
        The step fell below `LOAD_MIN_STEP`: the branch folds before the target, and past its
        fold the rod has no rest state nearby (it turns about its chord).
    """
    from ..model import load_scale
    scale = load_scale(problem.scene, "follower_density")
    F, step, previous, total = 0.0, min(abs(target), LOAD_STEP * scale), None, 0
    direction = np.sign(target)
    while abs(F) < abs(target):
        trial_F = F + direction * min(step, abs(target - F))
        guess = y if previous is None else y + (y - previous[1]) * ((trial_F - F)
                                                                    / (F - previous[0]))
        problem.follower = trial_F
        try:
            trial, its = problem.newton(guess, max_iter=15)
        except ConvergenceError:
            step *= 0.5
            if step < LOAD_MIN_STEP * scale:
                problem.follower = F
                raise NoRestState(f"the rest state followed along the load ends at a fold near "
                                  f"follower_density = {F:.6g} N/m, short of {target:g}: past "
                                  f"it the rod has no rest state nearby (it turns about its "
                                  f"chord)", partial=problem.result(y, float("nan"), total,
                                                                    time.perf_counter()))
            continue
        previous, y, F, total = (F, y), trial, trial_F, total + its
        if its <= 4:
            step = min(2.0 * step, LOAD_MAX_STEP * scale)
    return y, total


def _relaxed(scene: Scene, y0: np.ndarray, nodes: int, space_weight: float, *,
             chunks: int = 60) -> np.ndarray:
    """The state an overdamped copy of the rod (no mass, Stokes drag: the same rest states)
    reaches from the planar one pushed along its growing out-of-plane mode: runs of 100 steps
    of a fifth of the growth time (an implicit step much longer than it would damp the very
    instability) until the shape stops changing (1e-7 L per run), at most ``chunks`` runs."""
    from .integrator import RecordSpec, simulate
    damped = scene.with_values(**{"rod.mass_per_length": 0.0, "drag.law": "stokes",
                                  "perturbation.amplitude": 0.0})
    growth, damped_mode = out_of_plane_growth(damped, y0)
    kick = np.zeros_like(y0)
    kick[:, OUT_OF_PLANE[3:]] = damped_mode[:, 3:]          # f2, k1, k3 of the mode
    k_max = max(float(np.max(np.abs(kick[:, 9:]))), 1e-300)
    y = y0 + kick * (1e-2 / (k_max * scene.rod.length))
    y[:, :6] = 0.0
    dt = 0.2 / max(growth, 1e-12)
    previous, turning = None, 0
    L = scene.rod.length
    for _ in range(chunks):
        tr = simulate(damped, t_end=100 * dt, dt=dt, nodes=nodes, planar=False, initial=y,
                      space_weight=space_weight,
                      record=RecordSpec(every=10 ** 6, shear_midspan=False, closure=False,
                                        shapes_at=(100 * dt,)))
        y = tr.state
        shape = tr.records["shapes"][-1]
        if previous is not None:
            if np.max(np.abs(shape - previous)) < 1e-7 * L:
                break
            # the same shape turned about the chord: a steady rotation (a whirl), not rest
            same = np.max(np.abs(_invariants(shape) - _invariants(previous))) < 1e-6 * L
            # without a load nothing drives a steady turn: an anisotropic rod turning rigidly
            # is on its way to the plane of its softer axis
            driven = turns_freely(scene) or scene.loads.follower_density != 0.0
            turning = turning + 1 if same and driven else 0
            if turning >= 2:
                raise NoRestState(f"the planar state is unstable out of its plane (growth "
                                  f"{growth:.4g} 1/s overdamped) and the rod turns steadily "
                                  f"about its chord instead: no rest state")
        previous = shape
    return y


def _invariants(positions: np.ndarray) -> np.ndarray:
    """Each node's distance from the chord and height along it (unchanged by a turn about
    the chord)."""
    return np.stack([np.hypot(positions[:, 0], positions[:, 1]), positions[:, 2]])


def _plane(positions: np.ndarray) -> tuple[float, float]:
    """(largest distance from, angle in degrees about the chord of) the principal plane through
    the chord of a centreline (n, 3)."""
    normal, angle = principal_plane(positions[:, :2])
    return float(np.max(np.abs(positions[:, :2] @ normal))), angle


def refine(scene: Scene, rest: SpatialRest, nodes: int, *,
           space_weight: float = 0.5) -> SpatialRest:
    """The same rest state on another grid: the forces and curvatures interpolated onto it,
    then Newton."""
    t0 = time.perf_counter()
    problem = _Statics(scene, nodes, space_weight)
    s = np.linspace(0.0, scene.rod.length, nodes)
    y = np.zeros((nodes, 12))
    for c in range(6, 12):
        y[:, c] = np.interp(s, rest.s, rest.state[:, c])
    if rest.turn is not None:
        # the coarse grid's turn about the chord, interpolated: the border of the Newton steps
        turn = np.stack([np.interp(s, rest.s, rest.turn[:, c]) for c in range(6)], axis=1)
        problem.turn = turn.ravel() / np.linalg.norm(turn)
    y, its = problem.newton(y)
    return problem.result(y, rest.growth, its, t0)


class _Statics:
    """Residual and Jacobian of the discrete 3D statics (unknowns f, k at every node)."""

    def __init__(self, scene: Scene, nodes: int, space_weight: float):
        self.scene, self.nodes = scene, nodes
        self.op = operator_for(scene, nodes, space_weight)
        rod = scene.rod
        L, EI = rod.length, rod.EI2
        self.L = L
        right = end(scene.ends.right)
        self.fixed = [c for c in right.fixed if c >= 6]
        self.values = np.zeros(len(self.fixed))
        if right.free:
            self.values[self.fixed.index(8)] = -scene.loads.tip_follower
        self.clamp = (SpatialClamp(self.op.h, space_weight, right.orientation,
                                   frame=clamp_frame(scene.prestress.twist)) if right.held else None)
        self.target = np.array([0.0, 0.0, scene.prestress.end_to_end * L])
        self.follower = scene.loads.follower_density
        # rest states of a rod that turns freely about its chord form one-parameter families:
        # the Newton matrix is singular along them, and the minimum-norm step leaves the turn
        # where it is
        self.symmetric = turns_freely(scene)
        self.turn = None      # the turn about the chord, a unit vector over the scaled unknowns
        self.last_iterations = 0
        # unknown scales: forces EI / L^2, curvatures 1 / L; rows: forces EI / L^3, moments
        # EI / L^2, the fixed end components as their unknowns, positions L, angles 1
        self.col = np.tile(np.r_[np.full(3, EI / L ** 2), np.full(3, 1 / L)], nodes)
        geo = [] if self.clamp is None else [L] * 3 + [1.0] * (self.clamp.rows - 3)
        fixed_scale = [EI / L ** 2 if c < 9 else 1 / L for c in self.fixed]
        self.row = np.r_[np.tile(np.r_[np.full(3, EI / L ** 3), np.full(3, EI / L ** 2)],
                                 nodes - 1), fixed_scale, geo]

    def set_path(self, end_to_end: float, twist: float) -> None:
        """Hold the right end at L_ee / L = ``end_to_end``, its clamp turned ``twist`` turns."""
        self.target = np.array([0.0, 0.0, end_to_end * self.L])
        self.clamp.frame = clamp_frame(twist)

    def residual(self, y: np.ndarray) -> np.ndarray:
        r = self.op.residual(np.zeros_like(y), y, self.follower)[:, :6].ravel()
        parts = [r, y[-1, self.fixed] - self.values]
        if self.clamp is not None:
            parts.append(self.clamp.residual(y[:, 9:12], np.eye(3), np.zeros(3), self.target))
        return np.concatenate(parts)

    def jacobian(self, y: np.ndarray) -> np.ndarray:
        n, N = self.nodes, self.nodes - 1
        yb = self.op.averages(y)[0]
        blocks = self.op.node_blocks(yb, 0.0, 1.0, FULL)[:, :6, :]      # (N, 6, 24)
        cols = np.r_[6:12, 18:24]
        J = np.zeros((self.row.size, 6 * n))
        for i in range(N):    # N dense blocks (the statics is solved once, not per time step)
            J[6 * i:6 * i + 6, 6 * i:6 * i + 12] = blocks[i][:, cols]
        r0 = 6 * N
        for j, c in enumerate(self.fixed):
            J[r0 + j, 6 * N + (c - 6)] = 1.0
        if self.clamp is not None:
            G = self.clamp.jacobian(y[:, 9:12], np.eye(3), np.zeros(3))   # (rows, 3 n)
            g0 = r0 + len(self.fixed)
            for c in range(3):
                J[g0:, 3 + c::6] = G[:, c::3]
        return J

    def newton(self, y: np.ndarray, *, tol: float = 1e-10,
               max_iter: int = 40) -> tuple[np.ndarray, int]:
        """Newton on (f, k) at the current parameters."""
        y = y.copy()
        y[:, :6] = 0.0
        below = 0
        for it in range(1, max_iter + 1):
            R = self.residual(y) / self.row
            # the residual's rounding level (differences over h of unknowns up to `scale`):
            # reached twice running, done, though the step need not be small along a direction
            # that costs almost nothing (a localised buckle's place along a long rod)
            scale = max(1.0, float(np.max(np.abs(y[:, 6:].ravel() / self.col))))
            below = below + 1 if np.max(np.abs(R)) <= 1e-14 * scale * self.nodes else 0
            if below >= 2:
                self.last_iterations = it
                return y, it
            J = self.jacobian(y) / self.row[:, None] * self.col[None, :]
            try:
                step = -self._solve(J, R)
            except np.linalg.LinAlgError:
                raise ConvergenceError("3D statics: the Newton matrix is singular (a bifurcation "
                                       "point or an indeterminate support)", time=None,
                                       iteration=it, residual=float(np.max(np.abs(R)))) from None
            if np.max(np.abs(step)) < tol and np.max(np.abs(R)) < 1e-6:
                y[:, 6:] += (step * self.col).reshape(-1, 6)
                self.last_iterations = it
                return y, it
            # damped: halve the step while it does not reduce the residual
            norm = np.linalg.norm(R)
            for _ in range(12):
                trial = y.copy()
                trial[:, 6:] += (step * self.col).reshape(-1, 6)
                trial_norm = np.linalg.norm(self.residual(trial) / self.row)
                if np.isfinite(trial_norm) and trial_norm < max(norm, 1e-8):
                    break
                step = 0.5 * step
            y = trial
        raise ConvergenceError("3D statics: Newton did not converge", time=None,
                               iteration=max_iter,
                               residual=float(np.max(np.abs(self.residual(y) / self.row))))

    def _solve(self, A, b):
        if not self.symmetric:
            return np.linalg.solve(A, b)
        # singular along the turn about the chord.  Without a known turn: the minimum-norm step
        # by an SVD, which gives the turn (the last right singular vector).  With it: the
        # bordered system [A n; n' 0], regular, one LU, the step orthogonal to the turn (a
        # generic border instead of n diverged from interpolated starts)
        if self.turn is None:
            U, sv, Vt = np.linalg.svd(A)
            self.turn = Vt[-1]
            keep = sv > 1e-9 * sv[0]
            return Vt[keep].T @ ((U[:, keep].T @ b) / sv[keep])
        n = A.shape[1]
        B = np.zeros((n + 1, n + 1))
        B[:n, :n], B[:n, n], B[n, :n] = A, self.turn, self.turn
        return np.linalg.solve(B, np.r_[b, 0.0])[:n]

    def result(self, y, growth, its, t0) -> SpatialRest:
        kb = self.op.averages(y)[0][:, 9:]
        frames, pos = reconstruct(kb, self.op.h, np.eye(3), np.zeros(3))
        # distance from the principal plane through the chord of the nodes' cross-plane
        # coordinates (the plane through the mid-span node fails for a shape that crosses it)
        npl, angle = _plane(pos)
        res = float(np.max(np.abs(self.residual(y) / self.row)))
        return SpatialRest(s=self.op.s, state=y, positions=pos, frames=frames,
                           planar=npl <= PLANAR_TOL * self.L, non_planarity=npl,
                           plane_angle=angle,
                           growth=float(growth), iterations=int(its), residual=res,
                           runtime_s=time.perf_counter() - t0,
                           settings={"nodes": self.nodes},
                           turn=None if self.turn is None else self.turn.reshape(-1, 6))
