"""Checkpoints of a time run: write the stepper's state at an interval, resume from the last one.

A checkpoint is one NPZ file holding everything the time loop of `rodstab.sim.simulate` carries
from one step to the next: the nodal state y and its rate ydot, the step index, the left-end
angle, frame and position, the right end's travel, the solver statistics, and what the
`RecordSpec` has recorded so far.  It holds no factorisation: the run that writes checkpoints
drops its Jacobian factorisation right after each one, so the step after a checkpoint starts
from a fresh factorisation whether the run went on or was resumed -- and a resumed run repeats
the uninterrupted run's arithmetic exactly (bit for bit).  The price is one extra factorisation
per checkpoint, and a run with checkpoints differs from one without by no more than the Newton
tolerance (the simplified-Newton iterates differ, not the converged solution).

A fingerprint of every input that changes the trajectory (the scene without ``numerics.t_end``,
grid, time step, dissipation, record selection, given initial state) is stored with the state,
and resuming refuses a checkpoint whose fingerprint differs.  ``t_end`` is left out so that a
finished run can be extended.  Time-dependent loads passed as callables cannot be compared; only
whether one was given (and its qualified name) enters the fingerprint.

Files are written atomically (a temporary file in the same folder, then `os.replace`): a run
killed while writing leaves the previous checkpoint intact.
"""
from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..errors import RodstabError, SceneError
from ..files import atomic_write_bytes, content_hash

CHECKPOINT_VERSION = 2


# -- the checkpoint ------------------------------------------------------------------------------
@dataclass(frozen=True)
class Checkpoint:
    """The state a time run carries between steps, after step ``step``.

    Attributes
    ----------
    step : int
        Number of steps done; the run resumes with step ``step + 1`` from t = step * dt.
    t : float
        Simulated time of the state (s).
    y, ydot : ndarray, shape (N + 1, 12)
        Nodal state [v, w, f, k] (body frame) and its time rate (generalized-alpha's
        acceleration-like variable).
    theta0 : float
        In-plane angle of the left end (rad).
    frame0 : ndarray, shape (3, 3)
        Left-end body frame (columns a1, a2, a3 in the inertial basis).
    left_rate : ndarray, shape (3,)
        Generalized-alpha rate estimate of the left frame's rotation (body frame).
    r0 : ndarray, shape (3,)
        Left-end position (m).
    travel : float
        Distance the held right end has moved toward s = 0 (m).
    stats : dict
        Solver statistics so far (``steps``, ``newton_iterations``, ``factorizations``,
        ``max_residual``).
    recorded_t : ndarray, shape (n_t,)
        Times recorded so far.
    records : dict of str -> ndarray
        What the `RecordSpec` recorded so far, first axis n_t (shapes: number of shapes).
    initial_state : str
        How the run was started (``Trajectory.settings["initial_state"]``).
    fingerprint : str
        Content hash of the inputs that change the trajectory (see `run_fingerprint`).
    control : dict or None
        The step size controller's state (its proposed step, the current sub-step, the last
        accepted step and its counts) when the run controls its time step.
    control_rates : ndarray or None
        The rates at the start of the last accepted sub-step (the controller's history).
    """

    step: int
    t: float
    y: np.ndarray
    ydot: np.ndarray
    theta0: float
    frame0: np.ndarray
    r0: np.ndarray
    left_rate: np.ndarray
    travel: float
    stats: dict
    recorded_t: np.ndarray
    records: dict
    initial_state: str
    fingerprint: str
    control: dict | None = None
    control_rates: np.ndarray | None = None


def run_fingerprint(scene, *, nodes: int, dt: float, rho_inf: float, planar: bool,
                    space_weight: float, record, initial: np.ndarray | None,
                    callables: Mapping[str, Any], time_rtol: float | None = None) -> str:
    """Content hash of what makes a trajectory (all but ``t_end``, so that a run can be extended).

    Parameters
    ----------
    scene : Scene
    nodes, dt, rho_inf, planar, space_weight
        The numerics actually used.
    record : RecordSpec
    initial : ndarray or None
        An initial state given by the caller.
    callables : mapping of str -> callable or None
        Time-dependent loads; only their presence and qualified name are hashed.
    """
    data = scene.to_dict()
    data["numerics"] = {k: v for k, v in data["numerics"].items() if k != "t_end"}
    return content_hash({
        "version": CHECKPOINT_VERSION, "scene": data, "nodes": nodes, "dt": dt,
        "rho_inf": rho_inf, "planar": bool(planar), "space_weight": space_weight,
        "time_rtol": time_rtol,
        "record": dataclasses.asdict(record),
        "initial": None if initial is None else np.asarray(initial, float),
        "callables": {k: (None if f is None else getattr(f, "__qualname__", type(f).__name__))
                      for k, f in sorted(callables.items())},
    })


def interval_steps(every: float, dt: float) -> int:
    """Number of steps between checkpoints for an interval of ``every`` seconds of simulated time."""
    if isinstance(every, bool) or not isinstance(every, (int, float)) or not math.isfinite(every) \
            or every <= 0:
        raise SceneError("checkpoint_every", f"must be a positive number of seconds of simulated "
                                             f"time, got {every!r}")
    return max(1, int(round(every / dt)))


def save_checkpoint(path: str | Path, ck: Checkpoint) -> Path:
    """Write a checkpoint as one NPZ file, atomically (the previous file survives a crash)."""
    import io
    meta = {"version": CHECKPOINT_VERSION, "step": ck.step, "t": ck.t, "theta0": ck.theta0,
            "travel": ck.travel, "stats": ck.stats, "initial_state": ck.initial_state,
            "fingerprint": ck.fingerprint, "records": sorted(ck.records), "control": ck.control}
    arrays = {"y": ck.y, "ydot": ck.ydot, "frame0": ck.frame0, "r0": ck.r0,
              "left_rate": ck.left_rate,
              "recorded_t": ck.recorded_t, "meta": np.array(json.dumps(meta))}
    arrays.update({f"rec_{k}": v for k, v in ck.records.items()})
    if ck.control_rates is not None:
        arrays["control_rates"] = ck.control_rates
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    return atomic_write_bytes(path, buf.getvalue())


def load_checkpoint(path: str | Path) -> Checkpoint:
    """Read a checkpoint written by `save_checkpoint`.

    Raises
    ------
    RodstabError
        When the file is missing, unreadable or of another checkpoint version.
    """
    path = Path(path)
    try:
        with np.load(path, allow_pickle=False) as z:
            data = {k: z[k] for k in z.files}
    except (OSError, ValueError) as exc:
        raise RodstabError(f"checkpoint {path}: cannot read it ({exc})") from None
    try:
        meta = json.loads(str(data["meta"]))
    except (KeyError, ValueError):
        raise RodstabError(f"checkpoint {path}: not a rodstab checkpoint") from None
    if meta.get("version") != CHECKPOINT_VERSION:
        raise RodstabError(f"checkpoint {path}: version {meta.get('version')}, this rodstab "
                           f"reads version {CHECKPOINT_VERSION}")
    return Checkpoint(step=int(meta["step"]), t=float(meta["t"]), y=data["y"], ydot=data["ydot"],
                      theta0=float(meta["theta0"]), frame0=data["frame0"], r0=data["r0"],
                      left_rate=data["left_rate"],
                      travel=float(meta["travel"]), stats=dict(meta["stats"]),
                      recorded_t=data["recorded_t"],
                      records={k: data[f"rec_{k}"] for k in meta["records"]},
                      initial_state=str(meta["initial_state"]), fingerprint=meta["fingerprint"],
                      control=meta.get("control"), control_rates=data.get("control_rates"))


# -- glue used by the time loop --------------------------------------------------------------------
def capture(stepper, recorder, step: int, t: float, y, yd, initial_state: str,
            fingerprint: str) -> Checkpoint:
    """A checkpoint of a running `Stepper` / `_Recorder` pair after ``step`` steps."""
    records = {k: np.asarray(v) for k, v in recorder.data.items()}
    control, rates = None, None
    ctl = stepper.control
    if ctl is not None:
        control = dict(step=ctl.step, substep=stepper.dt, stats=dict(ctl.stats),
                       last_step=None if ctl.history is None else ctl.history[1])
        rates = None if ctl.history is None else np.array(ctl.history[0])
    return Checkpoint(step=step, t=t, y=np.array(y), ydot=np.array(yd),
                      theta0=float(stepper.theta0), frame0=np.array(stepper.frame0),
                      left_rate=np.array(stepper.left_rate),
                      r0=np.array(stepper.r0), travel=float(stepper.travel),
                      stats=dict(stepper.stats), recorded_t=np.asarray(recorder.t, float),
                      records=records, initial_state=initial_state, fingerprint=fingerprint,
                      control=control, control_rates=rates)


def restore(ck: Checkpoint, stepper, recorder, fingerprint: str, path) -> None:
    """Put a checkpoint's state back into a fresh `Stepper` / `_Recorder` pair."""
    if ck.fingerprint != fingerprint:
        raise RodstabError(f"checkpoint {path} was written by a run with other inputs (scene, "
                           f"nodes, dt, rho_inf, record selection or initial state differ); "
                           f"it cannot be resumed with these")
    stepper.theta0 = ck.theta0
    stepper.frame0 = np.array(ck.frame0)
    stepper.left_rate = np.array(ck.left_rate)
    stepper.r0 = np.array(ck.r0)
    stepper.travel = ck.travel
    stepper.stats = {k: (float(v) if k == "max_residual" else int(v)) for k, v in ck.stats.items()}
    stepper.factors = None
    if stepper.control is not None and ck.control is not None:
        ctl, saved = stepper.control, ck.control
        ctl.step, stepper.dt = saved["step"], saved["substep"]
        ctl.stats = dict(saved["stats"])
        ctl.history = None if saved["last_step"] is None else (np.array(ck.control_rates),
                                                               saved["last_step"])
    recorder.t = [float(t) for t in ck.recorded_t]
    # rows of the saved arrays: np.asarray of these lists rebuilds the very same arrays
    recorder.data = {k: list(v) for k, v in ck.records.items()}
