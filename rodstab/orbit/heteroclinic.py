"""Connections between turned copies of a rest state: where a branch of swings ends.

Above its drift load the planar rest state of a rod held at both ends on its chord is a saddle
of the 3D equations: one real exponent lambda > 0 drives the rod out of its plane and round the
chord, its turned copies form a circle of rest states (the turn is neutral), and everything
else decays.  A motion that leaves the rest state along its unstable mode swings about the
chord and comes back near a turned copy of it, at an azimuth a.  It then leaves that copy
along the copy's unstable mode, one way (turning on, towards the swirl) or the other (turning
back, towards the swing): the sign of the unstable coordinate it arrives with.  Where that
coordinate is zero, the motion lands on the copy's stable manifold: a connection from the rest
state to its copy turned by a, and, with its reflection, a heteroclinic cycle of infinite
period, the limit of the swing's branch past its folds.

The splitting function is that coordinate, u = (psi^H B d) / (psi^H B v), with d the state at
the closest approach turned back by a minus the rest state, v and psi the right and left
unstable eigenvectors of the simulator's discrete 3D pencil (lambda B v = A v) about the rest
state: bi-orthogonality removes the neutral turn and the decaying modes exactly.  u is
continuous in the load and changes sign at the connection; Brent's method locates it.  The
motion itself is the simulator's 3D time run at the given numerics, so the load found is the
connection of that discretisation, and `connection_ladder` refines it until it converges.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg
import scipy.optimize

from ..errors import ConvergenceError, NothingFound
from ..files import PlainData
from ..model import load
from ..scene import Scene

#: a motion has left the rest state once its largest node distance from every turned copy
#: exceeds this fraction of the rest state's deflection; its closest approach to a copy
#: afterwards is where the splitting is measured
LEFT = 0.1
#: time past ln(LEFT / eps) / lambda given to the departure, the swing and the approach (the
#: start's distance from the rest state is below eps: 7e-3 eps of the deflection on 24 nodes)
TRANSIT_TIME = 8.0


@dataclass(frozen=True)
class Splitting(PlainData):
    """One motion from the rest state along its unstable mode (`splitting`).

    Attributes
    ----------
    load : float
        The load (N/m or N).
    value : float
        The unstable coordinate at the closest approach to a turned copy, in units of the
        start's: > 0 the rod turns on past the copy (towards the swirl), < 0 it turns back.
    turn : float
        Azimuth of that copy (rad).
    distance : float
        Largest node distance from it then, as a fraction of the rest state's deflection.
    time : float
        Time of the closest approach (s).
    exponent : float
        The rest state's unstable exponent lambda (1/s).
    """

    load: float
    value: float
    turn: float
    distance: float
    time: float
    exponent: float


@dataclass(frozen=True)
class Connection(PlainData):
    """A located connection from the rest state to a turned copy (`locate_connection`).

    Attributes
    ----------
    param : str
    load : float
        Where the splitting function vanishes.
    turn, time, exponent : float
        Of the motion at that load (`Splitting`).
    nodes : int
    dt : float
    evaluations : list of Splitting
        Every motion run, in order.
    runtime_s : float
    """

    param: str
    load: float
    turn: float
    time: float
    exponent: float
    nodes: int
    dt: float
    evaluations: list = field(repr=False)
    runtime_s: float


def unstable_mode(scene: Scene, nodes: int):
    """The planar rest state on the simulator grid and its one unstable out-of-plane mode.

    Returns
    -------
    rest : StaticState
    y : ndarray, shape (nodes, 12)
        Its nodal state.
    v, psi_B : ndarray
        The right eigenvector as a nodal array (nodes, 12), and psi^H B (the left eigenvector
        through B) on the out-of-plane unknowns node by node, scaled so that psi^H B v = 1.
    lam : float
    """
    from ..sim.linearize import discrete_pencil
    from ..sim.static import static_state
    from ..sim.static3d import OUT_OF_PLANE, resolved_band
    from .spatial import require_turning_scene
    require_turning_scene(scene)
    rest = static_state(scene, nodes=nodes)
    y = rest.state_vector()
    A, B = discrete_pencil(scene, y, OUT_OF_PLANE)
    with np.errstate(all="ignore"):
        lam, vl, vr = scipy.linalg.eig(A, B, left=True, right=True)
    finite = np.isfinite(lam) & (np.abs(lam) < resolved_band(scene, nodes))
    real = finite & (np.abs(lam.imag) <= 1e-9 * np.maximum(np.abs(lam), 1.0))
    growing = np.flatnonzero(real & (lam.real > 1e-6))
    if growing.size != 1:
        raise NothingFound(f"the planar rest state at {_loads(scene)} has {growing.size} growing "
                           "real out-of-plane modes; a connection needs exactly one (a saddle "
                           "above the drift load)")
    k = int(growing[0])
    vec = np.real(vr[:, k])
    vec = vec / vec[np.argmax(np.abs(vec))]
    v = np.zeros_like(y)
    v[:, OUT_OF_PLANE] = vec.reshape(nodes, OUT_OF_PLANE.size)
    # either sign of v will do: its copy turned by a pushes the turn the same way as v
    # pushed it at the start, so u > 0 means turning on in the sense of the swing just made
    psi_B = np.conj(vl[:, k]) @ B
    psi_B = np.real(psi_B / (psi_B @ v[:, OUT_OF_PLANE].ravel()))
    return rest, y, v, psi_B, float(lam[k].real)


def _loads(scene: Scene) -> str:
    return (f"follower_density = {scene.loads.follower_density:g}, "
            f"tip_follower = {scene.loads.tip_follower:g}")


def splitting(scene: Scene, nodes: int = 24, dt: float = 0.01, *, eps: float = 1e-5,
              t_end: float | None = None) -> Splitting:
    """Run the rod from its rest state along the unstable mode and measure, at its closest
    approach to a turned copy of the rest state, the unstable coordinate it arrives with.

    Parameters
    ----------
    scene : Scene
        Both ends held on the chord, an isotropic section, the load above the drift load.
    nodes, dt : int, float
        The simulator's numerics.
    eps : float
        The start's amplitude along the mode (largest unknown 1).
    t_end : float, optional
        Length of the run (s); default ln(`LEFT` / eps) / lambda plus `TRANSIT_TIME`.

    Raises
    ------
    NothingFound
        When the rest state is not a saddle with one growing mode, or the run does not leave
        it and come back near a turned copy.
    """
    from ..sim.static3d import OUT_OF_PLANE
    from .period_map import turned
    (rest, y, _, psi_B, lam), run, dist, turn = _run_from_rest(scene, nodes, dt, eps, t_end,
                                                               states=True)
    j = _closest_approach(dist)
    if j is None:
        raise NothingFound(f"at {_loads(scene)} the run of {run.t[-1]:.3g} s from the rest "
                           "state does not leave it and come back near a turned copy of it (a "
                           "longer t_end may find it)")
    d = turned(run.records["state"][j], -turn[j]) - y
    u = float(psi_B @ d[:, OUT_OF_PLANE].ravel()) / eps
    return Splitting(load=_the_load(scene), value=u, turn=float(np.unwrap(turn)[j]),
                     distance=float(dist[j]), time=float(run.t[j]), exponent=lam)


def motion_from_rest(scene: Scene, nodes: int = 24, dt: float = 0.01, *, eps: float = 1e-5,
                     t_end: float | None = None) -> dict:
    """The run of `splitting` as time series: ``t`` (s), ``distance`` from the nearest turned
    copy of the rest state (fraction of its deflection) and that copy's ``azimuth`` (rad,
    continuous), with the ``exponent`` lambda (1/s)."""
    mode, run, dist, turn = _run_from_rest(scene, nodes, dt, eps, t_end, states=False)
    return {"t": run.t, "distance": dist, "azimuth": np.unwrap(turn), "exponent": mode[-1]}


def _run_from_rest(scene: Scene, nodes: int, dt: float, eps: float, t_end: float | None,
                   states: bool):
    """`unstable_mode`, the 3D run from y + eps v (with every node's state when ``states``),
    and its distance from the turned rest state and that copy's azimuth at each step."""
    from ..sim import RecordSpec
    from ..sim.integrator import simulate
    mode = unstable_mode(scene, nodes)
    rest, y, v, _, lam = mode
    s = tuple(np.linspace(0.0, scene.rod.length, nodes))
    if t_end is None:
        t_end = np.log(LEFT / eps) / lam + TRANSIT_TIME
    try:
        run = simulate(scene, nodes=nodes, dt=dt, t_end=float(t_end), planar=False,
                       initial=y + eps * v,
                       record=RecordSpec(positions_at=s, state_at=s if states else (),
                                         shear_midspan=False, closure=False))
    except ConvergenceError as exc:
        raise ConvergenceError(f"the run from the rest state failed ({exc})", time=exc.time,
                               iteration=exc.iteration, residual=exc.residual) from None
    dist, turn = turned_rest_distance(run.records["positions"], rest)
    return mode, run, dist, turn


def _the_load(scene: Scene) -> float:
    from .spatial import scene_load_param
    return float(getattr(scene.loads, scene_load_param(scene)))


def turned_rest_distance(positions: np.ndarray, rest) -> tuple[np.ndarray, np.ndarray]:
    """How far centrelines are from the planar rest state turned about the chord.

    Parameters
    ----------
    positions : ndarray, shape (n_t, nodes, 3)
    rest : StaticState
        The planar rest state (in the (e1, e3) plane) on the same grid.

    Returns
    -------
    gap : ndarray, shape (n_t,)
        Largest node distance from the rest state turned to the azimuth that fits each
        centreline best (least squares in the nodes' e1, e2 components), as a fraction of the
        rest state's deflection.
    azimuth : ndarray, shape (n_t,)
        That azimuth (rad, in (-pi, pi]).
    """
    x = rest.x
    phi = np.arctan2(positions[:, :, 1] @ x, positions[:, :, 0] @ x)
    copy = np.stack([np.outer(np.cos(phi), x), np.outer(np.sin(phi), x),
                     np.broadcast_to(rest.z, (phi.size, x.size))], axis=-1)
    gap = np.max(np.linalg.norm(positions - copy, axis=2), axis=1)
    return gap / rest.max_deflection, phi


def _closest_approach(dist: np.ndarray) -> int | None:
    """Index of the smallest distance after the motion has first left the rest state (beyond
    `LEFT`) and before it leaves the copy again; None when it never comes back."""
    gone = np.flatnonzero(dist > LEFT)
    if gone.size == 0:
        return None
    after = np.arange(gone[0], dist.size)
    back = after[dist[after] < 0.5 * LEFT]
    if back.size == 0:
        return None
    again = after[(after > back[0]) & (dist[after] > LEFT)]
    stop = again[0] if again.size else dist.size
    window = np.arange(back[0], stop)
    j = int(window[np.argmin(dist[window])])
    return j if j < dist.size - 1 else None


def locate_connection(scene: Scene, param: str, bracket: tuple[float, float], *,
                      nodes: int = 24, dt: float = 0.01, eps: float = 1e-5,
                      xtol: float = 1e-8, known: tuple = (), progress=None) -> Connection:
    """The load at which the motion from the rest state along its unstable mode lands on a
    turned copy's stable manifold (the splitting function's zero), by Brent's method.

    Parameters
    ----------
    scene : Scene
    param : {"follower_density", "tip_follower"}
    bracket : (float, float)
        Loads where the splitting has opposite signs.
    nodes, dt : int, float
    eps : float
        The start's amplitude along the mode (`splitting`).
    xtol : float
        Absolute tolerance on the load.
    known : sequence of Splitting
        Splittings already run at these numerics (not run again at their loads).
    progress : callable, optional

    Raises
    ------
    NothingFound
        When the splitting does not change sign over the bracket (the message gives both).
    """
    t_wall = time.perf_counter()
    load(param)
    evaluations: list[Splitting] = []
    done = {sp.load: sp for sp in known}

    def g(value: float) -> float:
        if float(value) in done:
            evaluations.append(done[float(value)])
            return done[float(value)].value
        sp = splitting(scene.with_values(**{f"loads.{param}": float(value)}), nodes, dt,
                       eps=eps)
        evaluations.append(sp)
        if progress:
            progress(f"connection: {param} = {value:.10g}, splitting {sp.value:+.4e}, copy at "
                     f"{sp.turn:.4f} rad, {sp.distance:.2e} of the deflection")
        return sp.value

    lo, hi = (float(b) for b in bracket)
    g_lo, g_hi = g(lo), g(hi)
    if g_lo * g_hi > 0:
        raise NothingFound(f"the splitting has the same sign at {param} = {lo:g} ({g_lo:+.3e}) "
                           f"and {hi:g} ({g_hi:+.3e}): no connection bracketed")
    root = scipy.optimize.brentq(g, lo, hi, xtol=xtol, rtol=4 * np.finfo(float).eps)
    at = min(evaluations, key=lambda e: abs(e.load - root))
    return Connection(param=param, load=float(root), turn=at.turn, time=at.time,
                      exponent=at.exponent, nodes=nodes, dt=dt, evaluations=evaluations,
                      runtime_s=time.perf_counter() - t_wall)


@dataclass(frozen=True)
class ConnectionLadder(PlainData):
    """A connection refined by 4/3 in nodes and steps until it converges (`connection_ladder`).

    Attributes
    ----------
    fine : Connection
        The finest level, whose load is reported.
    levels : list of (nodes, dt, load)
        Coarsest first.
    error_estimate : float
        The geometric tail of the ladder's last change (`rodstab.orbit.cycle.refinement_ladder`;
        3 times it when the changes do not yet shrink like a convergent sequence).
    asymptotic, converged : bool
    rtol : float
    check_failure : str or None
    runtime_s : float
    """

    fine: Connection
    levels: list
    error_estimate: float
    asymptotic: bool
    converged: bool
    rtol: float
    check_failure: str | None
    runtime_s: float


def connection_ladder(scene: Scene, param: str, bracket: tuple[float, float], *,
                      nodes: int = 24, dt: float = 0.01, rtol: float = 1e-4,
                      progress=None) -> ConnectionLadder:
    """`locate_connection` at (nodes, dt), then at 4/3 of the nodes and 3/4 of the step, and
    so on, until successive loads converge like a second-order sequence and the tail meets
    rtol (relative to the load).  Each level's bracket is found from the level before: the
    splitting's sign at that level's load says on which side the new one lies."""
    from .cycle import refinement_ladder
    t_wall = time.perf_counter()
    first = locate_connection(scene, param, bracket, nodes=nodes, dt=dt, progress=progress)
    lo = first.evaluations[0]
    below = np.sign(lo.value) if lo.load < first.load else -np.sign(lo.value)

    def refine(c: Connection, factor: float) -> Connection:
        n = int(round(c.nodes * factor))
        return _located_near(scene, param, c.load, n, c.dt / factor, below, progress)

    levels, tail, asymptotic, failure = refinement_ladder(first, refine, lambda c: c.load, rtol)
    if len(levels) == 1:
        estimate, converged = float("nan"), False
    else:
        estimate = abs(levels[-1].load - levels[-2].load) * tail
        converged = asymptotic and failure is None and estimate <= rtol * abs(levels[-1].load)
    return ConnectionLadder(fine=levels[-1], levels=[(c.nodes, c.dt, c.load) for c in levels],
                            error_estimate=estimate, asymptotic=asymptotic, converged=converged,
                            rtol=rtol, check_failure=failure,
                            runtime_s=time.perf_counter() - t_wall)


def _located_near(scene: Scene, param: str, guess: float, nodes: int, dt: float, below: float,
                  progress, width: float = 0.01, expansions: int = 8) -> Connection:
    """`locate_connection` on another grid from a guess: the splitting's sign there (``below``
    is its sign under the connection) gives the side, and steps of doubling width find the
    bracket."""
    at = lambda p: splitting(scene.with_values(**{f"loads.{param}": float(p)}), nodes, dt)
    start = at(guess)
    direction = 1.0 if np.sign(start.value) == below else -1.0
    step, last = width * abs(guess), start
    for _ in range(expansions):
        other = at(last.load + direction * step)
        if np.sign(other.value) != np.sign(start.value):
            return locate_connection(scene, param, tuple(sorted((last.load, other.load))),
                                     nodes=nodes, dt=dt, known=(last, other),
                                     progress=progress)
        last, step = other, 2.0 * step
    raise NothingFound(f"no sign change of the splitting on {nodes} nodes between "
                       f"{param} = {guess:g} (the coarser connection) and {last.load:g}")
