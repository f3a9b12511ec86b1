"""Answers converged to a stated tolerance, with their error estimates ("right by default").

A command given no resolution asks this module for its answer: the resolution is chosen here to
meet the tolerance (``numerics.rtol``, else the command's default) and the answer carries an
absolute ``error_estimate`` from a refinement.  A resolution the scene gives explicitly is used
as it is; the estimate then comes from one refinement of it, and ``converged`` says whether it
meets the tolerance.

Rest states (`rest_state`)
    Default: the Chebyshev equilibrium of `rodstab.stability` (spectrally accurate), its degree
    raised through `AUTO_N` until two successive degrees agree to the tolerance; their
    difference is the estimate.  With ``numerics.nodes`` given: the simulator's own rest state
    on that grid (`rodstab.sim.static_state`), whose error is estimated by Richardson against
    twice the nodes (the box scheme is second order: error(n) ~ 4/3 |f(n) - f(2n)|).

Time runs (`checked_simulate`)
    A run and a second one on 3/4 of the nodes with 4/3 of the step; their difference gives the
    errors of the summary numbers, and a disagreement on the motion itself (another cycle, rest
    against beating) is refined once and then reported, never extrapolated.

Onsets (`checked_onset`)
    A time-domain onset located again on half the nodes with twice the step.

The spectral critical loads choose their resolution in `rodstab.stability.bifurcation`
(`at_resolution`); `rodstab.calibration` checks every estimate against independent references.
"""
from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field

import numpy as np

from .files import PlainData

from .scene import Scene
from .sim.discrete import F3, K3
from .sim.static import check_determinate_rest

__all__ = ["RestState", "rest_state", "STATIC_RTOL", "CheckedRun", "checked_simulate",
           "checked_onset", "default_dt", "SIM_RTOL", "check_determinate_rest"]

#: relative accuracy of `rest_state` when the scene gives no ``numerics.rtol``
STATIC_RTOL = 1e-6

#: relative rounding level of a converged Chebyshev equilibrium (the estimate never goes below)
ROUNDING = 1e-13


@dataclass(frozen=True)
class RestState:
    """A planar rest state and how accurately it is known.

    Attributes
    ----------
    compression : float
        N, the internal force along the chord at s = 0, compressive positive (negative: a
        tension, as in a rod twisted past Greenhill's load).
    max_deflection : float
        m, largest distance of the rod from its chord.
    error_estimate : float
        Absolute error estimate of ``compression`` (N).
    deflection_error : float
        Absolute error estimate of ``max_deflection`` (m).
    rtol : float
        The relative tolerance asked.
    method : str
        ``chebyshev`` (degrees ``resolution``) or ``grid`` (simulator nodes ``resolution``).
    resolution : tuple of int
        The two resolutions compared: the value is that of the second.
    s, x, z, theta, f3 : ndarray
        Arc length (m), shape (m), tangent angle and tension f3 (N) on the finer resolution's
        points (equally spaced).
    planar : bool
        The rest state lies in one plane through the chord.  Where the planar state is
        unstable out of its plane the rod rests in 3D instead (`rodstab.sim.static3d`), and the
        numbers are those of that state.
    state : str
        ``planar`` (the planar state, in the (e1, e3) plane), ``turned`` (planar, in another
        plane through the chord: ``plane_angle``) or ``non-planar``.
    plane_angle : float
        Degrees about the chord from the (e1, e3) plane of the state's principal plane.
    non_planarity : float
        m, largest distance of the rod from that plane.
    out_of_plane_growth : float or None
        1/s, the planar state's largest real out-of-plane eigenvalue where it was checked.
    positions : ndarray or None
        m, (n, 3) centreline of a 3D state.
    torque, torque_error : float
        N m, the moment about the chord at the left clamp (GJ k3 there) and its error
        estimate: that of the twist (``prestress.twist``), zero for an untwisted rod.
    note : str
        Why the planar state is reported although it is unstable out of its plane (the rod
        has no rest state: it drifts), else empty.
    runtime_s : float
    """

    compression: float
    max_deflection: float
    error_estimate: float
    deflection_error: float
    rtol: float
    method: str
    resolution: tuple
    s: np.ndarray = field(repr=False)
    x: np.ndarray = field(repr=False)
    z: np.ndarray = field(repr=False)
    theta: np.ndarray = field(repr=False)
    f3: np.ndarray = field(repr=False)
    planar: bool = True
    state: str = "planar"
    plane_angle: float = 0.0
    non_planarity: float = 0.0
    out_of_plane_growth: float | None = None
    positions: np.ndarray | None = field(default=None, repr=False)
    torque: float = 0.0
    torque_error: float = 0.0
    note: str = ""
    runtime_s: float = 0.0

    @property
    def converged(self) -> bool:
        """Whether ``error_estimate`` meets ``rtol`` relative to ``compression`` (absolute
        1e-12 N for a rod under no axial force)."""
        return bool(self.error_estimate <= self.rtol * max(abs(self.compression), 1e-12))

    def to_dict(self) -> dict:
        """The `rodstab static` JSON keys."""
        return {"compression": self.compression, "max_deflection": self.max_deflection,
                "error_estimate": self.error_estimate, "deflection_error": self.deflection_error,
                "rtol": self.rtol, "converged": self.converged, "planar": self.planar,
                "state": self.state, "plane_angle": self.plane_angle,
                "non_planarity": self.non_planarity,
                "out_of_plane_growth": self.out_of_plane_growth,
                "torque": self.torque, "torque_error": self.torque_error,
                **({"note": self.note} if self.note else {}),
                "method": self.method, "resolution": list(self.resolution),
                "runtime_s": self.runtime_s}


def rest_state(scene: Scene, rtol: float | None = None) -> RestState:
    """The scene's planar rest state, converged to ``rtol`` with its error estimate.

    Parameters
    ----------
    scene : Scene
        ``numerics.nodes`` given: the simulator's grid state at that many nodes (Richardson
        estimate against twice as many; for a 3D state, Richardson over grids doubled from it);
        otherwise the Chebyshev equilibrium (planar, or `rodstab.stability.statics3d` for a 3D
        state, started from the simulator's state on 65 points).
    rtol : float, optional
        Relative tolerance on the compression; default ``numerics.rtol``, else `STATIC_RTOL`.

    Returns
    -------
    RestState

    Raises
    ------
    SceneError
        A straight rod held at both ends at full length (`check_determinate_rest`).
    ConvergenceError
        No rest state (past a fold of the static branch, a net moment about a pin), or
        self-contact in it.
    """
    t0 = time.perf_counter()
    rtol = (scene.numerics.rtol or STATIC_RTOL) if rtol is None else rtol
    check_determinate_rest(scene)
    if scene.prestress.twist != 0.0:
        # never planar: the 3D state followed along the twist path (rodstab.sim.static3d)
        _check_twisted_rest_exists(scene)
        out = _spatial_rest(scene, scene.numerics.nodes or SPATIAL_NODES, rtol, None)
        return dataclasses.replace(out, runtime_s=time.perf_counter() - t0)
    growth, planar = _planar_out_of_plane_growth(scene)
    if growth is None or growth <= 0.0:
        if scene.numerics.nodes is not None:
            out = _grid_rest(scene, scene.numerics.nodes, rtol)
        else:
            out = _chebyshev_rest(scene, rtol)
        return dataclasses.replace(out, out_of_plane_growth=growth,
                                   runtime_s=time.perf_counter() - t0)
    from .sim.static3d import NoRestState
    try:
        out = _spatial_rest(scene, scene.numerics.nodes or SPATIAL_NODES, rtol, growth,
                            planar=planar)
    except NoRestState as exc:
        # the planar equilibrium, with the statement that the rod does not rest there
        out = (_grid_rest(scene, scene.numerics.nodes, rtol) if scene.numerics.nodes is not None
               else _chebyshev_rest(scene, rtol))
        out = dataclasses.replace(out, out_of_plane_growth=growth,
                                  note=str(exc).split(" (Newton")[0])
    return dataclasses.replace(out, runtime_s=time.perf_counter() - t0)


def _check_twisted_rest_exists(scene: Scene) -> None:
    """A `NoRestState` when a follower load turns the scene's twisted rod about its chord:
    the Fredholm condition of `rodstab.sim.critical3d` on its unloaded rest state (33 points)."""
    from .sim.critical3d import turned_by_load
    from .sim.static3d import NoRestState
    turned, rest = turned_by_load(scene)
    if turned:
        raise NoRestState("a follower load turns the twisted rod about its chord (its rest "
                          "states form a family turned about it, and the load has a moment "
                          "about the chord): there is no rest state, the rod whirls; "
                          "`rodstab critical` gives the rate", partial=rest)


#: first grid of the 3D rest state when the scene gives no ``numerics.nodes``
SPATIAL_NODES = 64
#: finest grid of its Richardson ladder (beyond it only to make the third level)
SPATIAL_MAX_NODES = 513
#: grid on which the planar state's out-of-plane stability is checked
CHECK_NODES = 65


def _planar_out_of_plane_growth(scene: Scene):
    """(growth, state): the planar state's largest real out-of-plane eigenvalue (1/s) and that
    state on `CHECK_NODES` points, where a 3D rest state can replace it (left end clamped,
    right end held); else (None, None)."""
    from .model import end
    from .sim import static_state
    from .sim.static3d import out_of_plane_growth
    if not end(scene.ends.left).clamps or not end(scene.ends.right).held:
        return None, None
    planar = static_state(scene, CHECK_NODES)
    return out_of_plane_growth(scene, planar.state_vector())[0], planar


def _spatial_rest(scene: Scene, nodes: int, rtol: float, growth, planar=None) -> RestState:
    """The 3D rest state: by Chebyshev collocation (`_chebyshev_spatial_rest`) unless the scene
    gives ``numerics.nodes``, on the simulator grid otherwise (`_grid_spatial_rest`)."""
    if scene.numerics.nodes is not None:
        return _grid_spatial_rest(scene, nodes, rtol, growth, planar)
    from .errors import ConvergenceError
    from .sim.static3d import spatial_rest_state
    # the simulator's state on the first grid puts Newton on the branch the rod settles into
    reuse = planar is not None and planar.s.size == nodes + 1
    start = spatial_rest_state(scene, nodes + 1, planar=planar if reuse else None,
                               growth=growth if reuse else None)
    try:
        return _chebyshev_spatial_rest(scene, start, rtol, growth)
    except ConvergenceError as exc:
        # the grid's Richardson value is converged too, only less accurate: report it, and why
        out = _grid_spatial_rest(scene, nodes, rtol, growth, start=start)
        return dataclasses.replace(out, note=f"the Chebyshev 3D statics failed ({exc}); the "
                                             f"value is the simulator grid's")


def _chebyshev_spatial_rest(scene: Scene, start, rtol: float, growth) -> RestState:
    """The 3D rest state by Chebyshev collocation (`rodstab.stability.statics3d`) from the
    simulator's state ``start``: degrees raised until two agree to ``rtol``; the error
    estimates are their differences."""
    from .sim.static3d import PLANAR_TOL
    from .stability import cheb
    from .stability.statics3d import chebyshev_rest_state
    c = chebyshev_rest_state(scene, start, rtol=rtol)
    L = scene.rod.length
    s = np.linspace(0.0, L, 4 * c.degree + 1)
    pos = cheb.evaluate(c.positions, L, s)
    d3 = c.tangents_at(s)
    theta = np.arctan2(np.hypot(d3[:, 0], d3[:, 1]), d3[:, 2])
    f3 = cheb.evaluate(c.force[:, 2], L, s)
    deflection = _largest_distance_from_chord(c)
    deflection_error = max(abs(deflection - _largest_distance_from_chord(c.coarser)),
                           ROUNDING * L)
    npl, angle = c.plane()
    planar = npl <= PLANAR_TOL * L
    kind = "non-planar" if not planar else ("planar" if min(angle, 180 - angle) < 1e-6
                                            else "turned")
    return RestState(compression=c.compression, max_deflection=deflection,
                     error_estimate=c.compression_error,
                     deflection_error=deflection_error,
                     rtol=rtol, method="chebyshev", resolution=tuple(c.degrees[-2:]), s=s,
                     x=pos[:, 0], z=pos[:, 2], theta=theta, f3=f3, planar=planar, state=kind,
                     plane_angle=angle, non_planarity=npl, out_of_plane_growth=growth,
                     positions=pos, torque=c.torque, torque_error=c.torque_error)


def _largest_distance_from_chord(c) -> float:
    """Largest distance from the chord of a Chebyshev 3D state: the best of a dense sampling,
    polished on the interpolant."""
    from scipy.optimize import minimize_scalar
    from .stability import cheb
    L = float(c.s[-1])
    s = np.linspace(0.0, L, 8 * c.degree + 1)

    def distance(x):
        p = cheb.evaluate(c.positions[:, :2], L, np.atleast_1d(x))
        return np.hypot(p[:, 0], p[:, 1])

    d = distance(s)
    i = int(np.argmax(d))
    lo, hi = s[max(i - 1, 0)], s[min(i + 1, s.size - 1)]
    best = minimize_scalar(lambda x: -distance(x)[0], bounds=(lo, hi), method="bounded",
                           options={"xatol": 1e-12 * L})
    return float(max(d[i], -best.fun))


def _grid_spatial_rest(scene: Scene, nodes: int, rtol: float, growth, planar=None,
                       start=None) -> RestState:
    """The 3D rest state on the simulator grid (box scheme, O(h^2)), Richardson-extrapolated.

    Found on ``nodes`` + 1 points, then refined by Newton (from the interpolated state) on grids
    doubled until two successive extrapolations, (4 f(2n) - f(n)) / 3, agree to ``rtol`` or
    `SPATIAL_MAX_NODES` is reached; the value is the last extrapolation and its error estimate
    the difference from the one before.  The shape is the finest grid's.  ``start``: the state
    on the first grid, if already solved."""
    from .sim.static3d import refine, spatial_rest_state

    GJ = scene.rod.GJ

    def numbers(st):
        # the left clamp's frame is e1, e2, e3: -f3 is the compression (negative: a tension,
        # as in a rod twisted past Greenhill's load), GJ k3 the moment about the chord
        return np.array([-float(st.state[0, F3]),
                         float(np.max(np.hypot(st.positions[:, 0], st.positions[:, 1]))),
                         GJ * float(st.state[0, K3])])

    # the planar state already solved on the first grid (by the stability check) is reused
    reuse = planar is not None and planar.s.size == nodes + 1
    states = [start if start is not None else
              spatial_rest_state(scene, nodes + 1, planar=planar if reuse else None,
                                 growth=growth if reuse else None)]
    values = [numbers(states[0])]
    extrapolated = []
    while True:
        n = 2 * (states[-1].s.size - 1) + 1
        if n > SPATIAL_MAX_NODES and len(extrapolated) >= 2:
            break
        states.append(refine(scene, states[-1], n))
        values.append(numbers(states[-1]))
        extrapolated.append((4 * values[-1] - values[-2]) / 3)
        if len(extrapolated) >= 2:
            err = np.abs(extrapolated[-1] - extrapolated[-2])
            if err[0] <= rtol * abs(extrapolated[-1][0]):
                break
    fine = states[-1]
    planar = fine.planar
    angle = fine.plane_angle
    kind = "non-planar" if not planar else ("planar" if min(angle, 180 - angle) < 1e-6
                                            else "turned")
    pos = fine.positions
    theta = np.arctan2(np.hypot(fine.frames[:, 0, 2], fine.frames[:, 1, 2]), fine.frames[:, 2, 2])
    return RestState(compression=float(extrapolated[-1][0]),
                     max_deflection=float(extrapolated[-1][1]), error_estimate=float(err[0]),
                     deflection_error=float(err[1]), rtol=rtol, method="grid",
                     resolution=tuple(st.s.size for st in states), s=fine.s, x=pos[:, 0],
                     z=pos[:, 2], theta=theta, f3=fine.state[:, 8], planar=planar, state=kind,
                     plane_angle=angle, non_planarity=fine.non_planarity,
                     out_of_plane_growth=growth, positions=pos,
                     torque=float(extrapolated[-1][2]), torque_error=float(err[2]))


def _grid_rest(scene: Scene, nodes: int, rtol: float) -> RestState:
    from .sim import static_state
    fine = static_state(scene, 2 * nodes)
    st = static_state(scene, nodes)
    # box scheme, error ~ C h^2: f(n) - f(2n) = 3/4 of the error of f(n)
    err = 4.0 / 3.0 * abs(st.compression - fine.compression)
    err_d = 4.0 / 3.0 * abs(st.max_deflection - fine.max_deflection)
    return RestState(compression=st.compression, max_deflection=st.max_deflection,
                     error_estimate=err, deflection_error=err_d, rtol=rtol, method="grid",
                     resolution=(2 * nodes, nodes), s=st.s, x=st.x, z=st.z, theta=st.theta,
                     f3=st.f[:, 2])


def _chebyshev_rest(scene: Scene, rtol: float) -> RestState:
    from .sim.contact import closest_approach
    from .stability.base_state import equilibrium, solve_at
    from .stability.bifurcation import AUTO_N
    # one continuation at the lowest degree, then Newton from the resampled state at each next
    # degree until two agree to rtol
    coarse = equilibrium(scene, N=AUTO_N[0])
    for N2 in AUTO_N[1:]:
        fine = solve_at(scene, {}, coarse, N=N2)
        err = abs(fine.compression - coarse.compression)
        if err <= rtol * max(abs(fine.compression), 1e-12):
            break
        coarse = fine
    L = scene.rod.length
    err = max(err, ROUNDING * abs(fine.compression))
    err_d = max(abs(fine.max_deflection - coarse.max_deflection), ROUNDING * L)
    # self-contact in the rest state, checked on a uniform resampling of the shape
    s, (x, z, theta, f3) = _uniform(fine, L, 4 * fine.N)
    positions = np.stack([x, np.zeros_like(x), z], axis=1)
    dist, i, j = closest_approach(positions, scene.rod.diameter, s[1] - s[0])
    if dist < scene.rod.diameter:
        from .errors import SelfContactError
        h = s[1] - s[0]
        raise SelfContactError(time=None, distance=dist, diameter=scene.rod.diameter,
                               s_pair=((i + 0.5) * h, (j + 0.5) * h))
    return RestState(compression=fine.compression, max_deflection=fine.max_deflection,
                     error_estimate=err, deflection_error=err_d, rtol=rtol, method="chebyshev",
                     resolution=(coarse.N, fine.N), s=s, x=x, z=z, theta=theta, f3=f3)


def _uniform(state, L: float, m: int):
    """s and (x, z, theta, f3) of a Chebyshev base state (dimensional) at m + 1 equally spaced
    points."""
    from .stability import cheb
    s = np.linspace(0.0, L, m + 1)
    return s, [cheb.evaluate(v, L, s) for v in (state.x, state.z, state.theta, state.f3)]


# -- time runs ----------------------------------------------------------------------------------

#: relative tolerance of a time run's summary numbers when the scene gives no ``numerics.rtol``
SIM_RTOL = 1e-2

#: simulator grid when the scene gives no ``numerics.nodes``: at L_ee/L = 0.9 and 15 N/m with
#: Stokes drag, 64 nodes or fewer carry the rod onto a slow beating branch that the converged
#: equations do not have; from 96 nodes on the frequency is converged to 1e-3
AUTO_NODES = 128

#: the coarse run of the error estimate has 3/4 of the nodes and 4/3 of the time step: both
#: errors are second order, so the fine run's error is |fine - coarse| / (REFINE**2 - 1)
REFINE = 4.0 / 3.0


def refinement_parts(value: float, coarse_values) -> tuple:
    """Each |value - coarse| over REFINE**2 - 1: the fine value's error from each coarser
    discretisation (one coarser in space, one in time), None where that one gave no value."""
    return tuple(None if v is None else abs(value - v) / (REFINE ** 2 - 1.0)
                 for v in coarse_values)


def refinement_part_from_finer(value: float, finer: float | None) -> float | None:
    """The error of ``value`` from a discretisation REFINE times finer: |value - finer| over
    1 - REFINE**-2 (second order), None without one."""
    return None if finer is None else abs(value - finer) / (1.0 - REFINE ** -2)


def refinement_estimate(value: float, coarse_values) -> float | None:
    """The parts of `refinement_parts` added, or None when one is missing.  They are added,
    not refined together, because a space and a time error of opposite signs cancel in a
    joint refinement (docs/orbits.md, "Limits")."""
    parts = refinement_parts(value, coarse_values)
    return None if None in parts else float(sum(parts))


#: relative difference of frequency (or amplitude) beyond which two resolutions are taken to end
#: on different attractors (another cycle, rest against motion) rather than the same one
ATTRACTOR_GAP = 0.05


def default_dt(scene: Scene) -> float:
    """Time step when the scene gives none: the natural time scale / 1000, rounded down to
    1, 2 or 5 times a power of ten (0.005 s for the paper's rod)."""
    from .model import time_scale
    raw = time_scale(scene) / 1000.0
    decade = 10.0 ** np.floor(np.log10(raw))
    return float(max(m for m in (1.0, 2.0, 5.0) if m * decade <= raw * (1 + 1e-12)) * decade)


@dataclass(frozen=True)
class CheckedRun(PlainData):
    """A time run and its error check against a coarser one (`checked_simulate`).

    Attributes
    ----------
    trajectory : Trajectory
        The run whose numbers are reported (the finer one).
    summary : dict
        `rodstab.analysis.summary` of it, with ``errors`` (absolute estimates of
        ``frequency_hz`` and ``amplitude``), ``steady``, ``motion`` (a label of
        `rodstab.motion.MOTIONS`), ``motion_detail`` (`rodstab.motion.Motion.to_dict`),
        ``converged``, ``rtol``,
        ``same_attractor`` and ``numerics`` (both runs' nodes and dt).
    coarse : Trajectory
        The run of the estimate.
    """

    trajectory: object
    summary: dict
    coarse: object


def checked_simulate(scene: Scene, record, *, rtol: float | None = None, until_steady: int = 0,
                     parallel: bool = False, **options) -> CheckedRun:
    """Run a scene and estimate the error of its summary numbers from a coarser run.

    The run uses ``numerics.nodes`` and ``numerics.dt`` when given, else `AUTO_NODES` and
    `default_dt`.  A second run with 1/`REFINE` of the nodes and `REFINE` times the step gives
    the estimate (Richardson, both errors second order).  When the two end on different
    attractors and rodstab chose the numerics, both are refined once by `REFINE` and compared
    again; a difference that remains is reported (``same_attractor`` False), not extrapolated.

    Parameters
    ----------
    scene : Scene
    record : RecordSpec
    rtol : float, optional
        Relative tolerance of ``frequency_hz`` and ``amplitude`` (default ``numerics.rtol``,
        else `SIM_RTOL`); also the steadiness test of the run's last half.
    until_steady : int
        While the motion is not steady, continue both runs (exactly, from checkpoints) to twice
        their length, at most this many times; ``t_end`` in the summary is the final length (one
        step more than a multiple of ``numerics.t_end`` when this is not 0).
    **options
        Passed to `rodstab.sim.simulate` (``progress``, ``contact``, checkpoints; checkpoints
        cannot be combined with ``until_steady``).  With ``time_rtol`` both runs control their
        local error in time, the coarse one at ``REFINE**3`` times the tolerance: its steps are
        then `REFINE` times longer, and the pair's difference still estimates both errors.
    parallel : bool
        Run the coarse run in a second process beside the fine one (on two cores the pair then
        takes the fine run's wall time); the numbers are the same bit for bit.
    """
    from .analysis import summary as summarise
    from .errors import SceneError
    from .sim import simulate
    rtol = (scene.numerics.rtol or SIM_RTOL) if rtol is None else rtol
    auto = scene.numerics.nodes is None and scene.numerics.dt is None
    nodes = scene.numerics.nodes or AUTO_NODES
    t_end = scene.numerics.t_end
    dt = scene.numerics.dt or (min(default_dt(scene), t_end) if t_end > 0 else default_dt(scene))
    if isinstance(until_steady, bool) or not isinstance(until_steady, int) or until_steady < 0:
        raise SceneError("until_steady", f"must be an integer >= 0, got {until_steady!r}")
    if until_steady and (options.get("checkpoint_every") or options.get("resume_from")):
        raise SceneError("until_steady", "cannot be combined with checkpoints or a resume")
    workdir = _Checkpoints(until_steady > 0 and t_end > 0, t_end)

    def fit(step: float) -> float:
        # a whole number of steps, so that both runs end at t_end
        return t_end / max(1, round(t_end / step)) if t_end > 0 else step

    def arguments(n, step, opts, length):
        # a continued run goes one step past each length: the checkpoint every `t_end` is
        # written only before a run's last step, and it is the state a longer run resumes from
        extra = step if workdir.active else 0.0
        return dict(scene=scene, record=record, nodes=n, dt=step, t_end=length + extra,
                    **{**opts, **workdir.options(n, length)})

    def run(n, step, opts, length=t_end):
        return simulate(**arguments(n, step, opts, length))

    def pair(length=t_end):
        fine_args = arguments(nodes, dt, options, length)
        return _paired(fine_args, arguments(coarse_nodes, coarse_dt, quiet, length), parallel)

    time_rtol = options.get("time_rtol")
    quiet = {k: v for k, v in options.items() if k in ("contact",)}
    if time_rtol is not None:
        quiet["time_rtol"] = min(0.5, time_rtol * REFINE ** 3)
    L = scene.rod.length
    coarse_nodes = max(8, int(round(nodes / REFINE)))
    coarse_dt = fit(dt * nodes / coarse_nodes)
    fine, coarse = pair()
    sf, sc = summarise(fine), summarise(coarse)
    if not _same_attractor(sf, sc, L) and auto:
        finer_nodes = int(round(nodes * REFINE))
        coarse, coarse_nodes, coarse_dt, sc = fine, nodes, dt, sf
        nodes, dt = finer_nodes, fit(dt * nodes / finer_nodes)
        fine = run(nodes, dt, options)
        sf = summarise(fine)
    steady, motion, detail = _steadiness(fine, scene, rtol)
    length, runtime = t_end, fine.runtime_s + coarse.runtime_s
    for _ in range(until_steady if workdir.active else 0):
        if steady:
            break
        length *= 2
        fine, coarse = pair(length)
        sf, sc = summarise(fine), summarise(coarse)
        runtime += fine.runtime_s + coarse.runtime_s
        steady, motion, detail = _steadiness(fine, scene, rtol)
    workdir.close()
    same = _same_attractor(sf, sc, L)
    r = nodes / coarse_nodes
    errors = {}
    for key in ("frequency_hz", "amplitude"):
        if sf[key] is not None and sc[key] is not None:
            errors[key] = abs(sf[key] - sc[key]) / (r ** 2 - 1)
    converged = same and all(e <= rtol * max(abs(sf[k]), 1e-12 * L)
                             for k, e in errors.items())
    sf.update(errors=errors, steady=steady, motion=motion, motion_detail=detail,
              same_attractor=same,
              converged=bool(converged), rtol=rtol,
              numerics={"nodes": nodes, "dt": dt, "coarse_nodes": coarse_nodes,
                        "coarse_dt": float(coarse.settings["dt"]), "chosen_by": "rodstab"
                        if auto else "scene", "time_rtol": fine.settings.get("time_rtol"),
                        "coarse_time_rtol": coarse.settings.get("time_rtol")},
              runtime_s=float(runtime))
    return CheckedRun(trajectory=fine, summary=sf, coarse=coarse)


def _paired(fine_args: dict, coarse_args: dict, parallel: bool):
    """(fine, coarse) trajectories of `rodstab.sim.simulate` with these arguments: the coarse
    run in a forked process beside the fine one when ``parallel``, else one after the other.
    A coarse run that fails in the other process is run again here, to raise its own error
    with its partial trajectory."""
    from .sim import simulate
    if not parallel:
        return simulate(**fine_args), simulate(**coarse_args)
    import concurrent.futures
    import multiprocessing
    with concurrent.futures.ProcessPoolExecutor(
            1, mp_context=multiprocessing.get_context("fork")) as pool:
        future = pool.submit(_simulate_or_fail, coarse_args)
        fine = simulate(**fine_args)
        coarse = future.result()
    return fine, (simulate(**coarse_args) if coarse is None else coarse)


def _simulate_or_fail(arguments: dict):
    """`simulate` in a worker process: its trajectory, or None when it raises (rodstab's
    errors carry attributes that do not survive the trip back)."""
    from .sim import simulate
    try:
        return simulate(**arguments)
    except Exception:  # noqa: BLE001 - re-raised by the caller's own run
        return None


class _Checkpoints:
    """Checkpoint files of the runs of `checked_simulate` that may be continued (one per grid,
    in a temporary folder): each run writes one at every multiple of the first length (and runs
    one step past it), and a longer run of the same grid resumes from the last, bit for bit the
    uninterrupted run."""

    def __init__(self, active: bool, every: float):
        import tempfile
        self.active, self.every = active, every
        self._dir = tempfile.TemporaryDirectory(prefix="rodstab-") if active else None
        self._written: set[int] = set()

    def options(self, nodes: int, length: float) -> dict:
        if not self.active:
            return {}
        from pathlib import Path
        path = Path(self._dir.name) / f"run_{nodes}.npz"
        out = {"checkpoint_every": self.every, "checkpoint_path": path}
        if nodes in self._written and length > self.every:
            out["resume_from"] = path
        self._written.add(nodes)
        return out

    def close(self) -> None:
        if self._dir is not None:
            self._dir.cleanup()


def _same_attractor(a: dict, b: dict, L: float) -> bool:
    """Whether two runs' summaries describe the same motion (both at rest, or frequencies and
    amplitudes within `ATTRACTOR_GAP`)."""
    moving = [s["frequency_hz"] is not None and s["amplitude"] > 1e-6 * L for s in (a, b)]
    if moving[0] != moving[1]:
        return False
    if not moving[0]:
        return True
    return all(abs(a[k] - b[k]) <= ATTRACTOR_GAP * max(abs(a[k]), abs(b[k]))
               for k in ("frequency_hz", "amplitude"))


def _steadiness(traj, scene: Scene, rtol: float) -> tuple[bool, str, dict | None]:
    """(steady, motion, motion_detail) of a run from its last half.

    Steady: the frequency and amplitude of its third and fourth quarters agree to ``rtol`` and
    the classifier sees nothing that a longer run may change.  The motion is
    `rodstab.motion.classify_motion` of the recorded points (``irregular`` when fewer than 16
    samples or no position was kept)."""
    from .analysis import dominant_frequency
    from .motion import classify_motion
    t, rec = traj.t, traj.records
    L = scene.rod.length
    n = t.size
    if "positions" not in rec or n < 32:
        return False, "irregular", None
    twist = rec["state"][:, 0, 11] if "state" in rec and rec["state"].shape[1] else None
    motion = classify_motion(t, rec["positions"], L, twist=twist)
    mid = rec["positions"][:, 0, :]
    q3, q4 = slice(n // 2, 3 * n // 4), slice(3 * n // 4, None)
    amp = [0.5 * float(np.max(np.ptp(mid[q], axis=0))) for q in (q3, q4)]
    if motion.label == "rest":
        # still decaying towards rest is not steady (the motion classifier's `settled`)
        steady = motion.settled and amp[1] <= amp[0] * (1 + rtol) + 1e-12 * L
        return bool(steady), "rest", motion.to_dict()
    freq = [dominant_frequency(t[q], rec["shear_midspan"][q]) if "shear_midspan" in rec else None
            for q in (q3, q4)]
    steady = (None not in freq and abs(freq[1] - freq[0]) <= rtol * freq[1]
              and abs(amp[1] - amp[0]) <= rtol * amp[1] and motion.settled)
    if motion.label in ("whirling", "swirling", "swirl-flip"):
        # the body-frame shear is steady in a whirl: the shape's own statistics decide
        steady = motion.settled and abs(amp[1] - amp[0]) <= rtol * amp[1]
    return bool(steady), motion.label, motion.to_dict()


# -- time-domain onsets --------------------------------------------------------------------------

#: grid of an onset when the scene gives no ``numerics.nodes`` (its check: half of it)
ONSET_NODES = 64


def checked_onset(scene: Scene, param: str | None = None, **options) -> dict:
    """`rodstab.onset.find_onset` with an error estimate: the `rodstab onset` JSON.

    The onset is located on ``numerics.nodes`` (or the ``nodes`` option; default
    `ONSET_NODES`) and again on half the nodes with twice the time step.  ``value`` is the finer
    location; ``error_estimate`` = |v(n) - v(n/2)| + its half bracket.  That bounds the error for
    any convergence order >= 1: the box scheme is second order in h, but the onsets converge
    more slowly on coarse grids (the overdamped filament's Hopf: 78.28, 76.82, 76.27 on 16, 32,
    64 nodes against 76.10, order 1.4), so a second-order Richardson step would understate it.
    The time step is ``numerics.dt``, else `default_dt`.
    """
    from .onset.detect import find_onset
    nodes = options.pop("nodes", None) or scene.numerics.nodes or ONSET_NODES
    if options.get("dt") is None:
        options["dt"] = scene.numerics.dt or default_dt(scene)
    pair = (max(8, nodes // 2), nodes)
    # the check halves the grid and doubles the step (both errors shrink with them)
    coarse = find_onset(scene, param, nodes=pair[0],
                        **{**options, "dt": 2 * options["dt"], "hysteresis": False})
    fine = find_onset(scene, param, nodes=pair[1], **options)
    diff = fine.value - coarse.value
    half = 0.5 * (fine.bracket[1] - fine.bracket[0])
    out = fine.to_dict()
    out.update(error_estimate=abs(diff) + half,
               values_by_nodes={str(pair[0]): coarse.value, str(pair[1]): fine.value},
               runtime_s=coarse.runtime_s + fine.runtime_s)
    if coarse.kind != fine.kind:
        out["warning"] = (f"the two grids disagree on the kind ({coarse.kind} at {pair[0]} "
                          f"nodes, {fine.kind} at {pair[1]})")
    return out
