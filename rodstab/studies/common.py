"""Helpers shared by the studies: claims, CSV tables, cached beating runs, steady-state windows."""
from __future__ import annotations

import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np

from ..analysis import dominant_frequency
from ..errors import ConvergenceError
from ..scene import Scene, load_scene
from ..sim import RecordSpec, simulate

SCENES = Path(__file__).resolve().parent.parent / "scenes"


@dataclass(frozen=True)
class Claim:
    """One claim of the paper and how rodstab's numbers bear on it.

    ``paper`` is the number (or statement) the paper gives, ``time_domain`` and ``spectral`` are
    rodstab's numbers from each solver (as text with units; "-" where a solver does not apply),
    ``verdict`` one of ``confirmed``, ``refuted``, ``partly``, ``not checked``.
    """

    claim: str
    paper: str
    time_domain: str
    spectral: str
    verdict: str
    note: str = ""

    def as_dict(self) -> dict:
        return asdict(self)


def where(rows, **match) -> list:
    """The rows (dicts or objects) whose fields equal every ``name=value`` given, in order:
    ``where(runs, drag="stokes", end_to_end=0.9)``."""
    def field(row, name):
        return row[name] if isinstance(row, dict) else getattr(row, name)
    return [r for r in rows if all(field(r, k) == v for k, v in match.items())]


def paper_scene(end_to_end: float = 0.9, F: float = 15.0, drag: str = "stokes") -> Scene:
    """The paper's rod (Table 1), clamped-clamped, at a slack, load and drag law."""
    return load_scene(SCENES / "prestressed_stokes.toml").with_values(
        **{"prestress.end_to_end": float(end_to_end), "loads.follower_density": float(F),
           "drag.law": drag})


@dataclass(frozen=True)
class BeatingRun:
    """A long run of the paper's rod at one load, slack and drag, and its steady part.

    ``t, shear`` mid-span shear force f1(L/2) (N) every ``record_dt``; ``x`` positions of
    ``n_s`` points along s (n_t, n_s, 3); ``shapes`` the centreline every 0.02 s over the last
    ``shape_span`` s; ``steady_from`` the time after which the run is steady (None: never);
    ``frequency_hz`` the beating frequency, the fundamental of the shape cycle (`beat_modes`:
    the leading POD time coefficient of the transverse displacement over the steady part;
    None when not steady); ``shear_hz`` the dominant frequency of the mid-span shear force over
    the steady part, which past the Stokes second limit is a harmonic, not the fundamental.
    """

    end_to_end: float
    F: float
    drag: str
    nodes: int
    dt: float
    t_end: float
    t: np.ndarray
    shear: np.ndarray
    s_points: np.ndarray
    x: np.ndarray
    shape_times: np.ndarray
    shapes: np.ndarray
    steady_from: float | None
    frequency_hz: float | None
    shear_hz: float | None
    amplitude: float
    runtime_s: float
    newton_mean: float
    failure: str | None


def steady_window(t: np.ndarray, sig: np.ndarray, *, window: float = 8.0, ftol: float = 0.01,
                  atol: float = 0.03):
    """Start of the steady part of a signal, and its frequency (Hz).

    Criterion: split the record into consecutive windows of ``window`` s; the run is steady from
    the first window from which on every window's dominant frequency is within ``ftol``
    (relative) of the last window's and its RMS within ``atol``.  Returns (t_start, f) or
    (None, None) when the last two windows already disagree (still in transient, or not periodic).
    """
    dt = t[1] - t[0]
    n = int(round(window / dt))
    if n < 16 or t.size < 2 * n:
        return None, None
    starts = list(range(0, t.size - n + 1, n))
    fs, rms = [], []
    for i in starts:
        seg = sig[i:i + n]
        fs.append(dominant_frequency(t[i:i + n], seg))
        rms.append(np.std(seg))
    f_last, r_last = fs[-1], rms[-1]
    if f_last is None or r_last <= 0:
        return None, None
    ok = [f is not None and abs(f - f_last) <= ftol * f_last and abs(r - r_last) <= atol * r_last
          for f, r in zip(fs, rms)]
    if not ok[-2]:
        return None, None
    k = len(ok) - 1
    while k > 0 and ok[k - 1]:
        k -= 1
    t0 = t[starts[k]]
    i0 = starts[k]
    return float(t0), dominant_frequency(t[i0:], sig[i0:])


def sign_changes(v: np.ndarray, tol: float = 0.05) -> int:
    """Interior sign changes of a shape sampled along s, ignoring samples below ``tol`` of its
    largest magnitude (the clamped ends and round-off are not nodes)."""
    v = np.asarray(v, float)[1:-1]
    m = np.abs(v).max() if v.size else 0.0
    if m == 0.0:
        return 0
    keep = v[np.abs(v) > tol * m]
    return int(np.sum(np.diff(np.sign(keep)) != 0))


def beat_modes(run, n_modes: int = 3) -> dict:
    """Fundamental frequency and POD content of a beating run's transverse displacement.

    Over the steady part (the second half when the run is not steady) the transverse
    displacements x1(s_j, t) about their time mean are decomposed by SVD; returns
    ``frequency_hz`` (dominant frequency of the leading POD time coefficient), ``energy``
    (fraction of the fluctuation energy in each of the first ``n_modes`` POD modes),
    ``mode_numbers`` (interior sign changes + 1 of each), ``dominant_mode``, ``nodes_median``
    (median number of sign changes of x1 itself over the recorded instants) and ``samples_per_period``
    (record rate over the fundamental: aliasing guard, must be well above 2).
    """
    t = run.t
    i0 = t.size // 2 if run.steady_from is None else int(np.searchsorted(t, run.steady_from))
    X = run.x[i0:, :, 0]
    if X.shape[0] < 16:
        return {"frequency_hz": None, "energy": [], "mode_numbers": [], "dominant_mode": None,
                "nodes_median": None, "samples_per_period": None}
    D = X - X.mean(axis=0)
    U, S, Vt = np.linalg.svd(D, full_matrices=False)
    energy = S ** 2 / max(float(np.sum(S ** 2)), 1e-300)
    f = dominant_frequency(t[i0:], U[:, 0])
    numbers = [sign_changes(Vt[k]) + 1 for k in range(min(n_modes, Vt.shape[0]))]
    inst = [sign_changes(x) for x in X]
    return {"frequency_hz": f, "energy": [float(e) for e in energy[:n_modes]],
            "mode_numbers": numbers, "dominant_mode": numbers[0],
            "nodes_median": float(np.median(inst)),
            "samples_per_period": (1.0 / (f * (t[1] - t[0]))) if f else None}


def _beating_run(end_to_end: float, F: float, drag: str, nodes: int, dt: float, t_end: float,
                shape_span: float = 3.0, n_s: int = 33) -> BeatingRun:
    """Run (once per process; cached) the paper's rod from its unloaded pre-stressed state with
    the load applied at t = 0, as the paper does."""
    sc = paper_scene(end_to_end, F, drag)
    L = sc.rod.length
    s_points = np.linspace(0.0, L, n_s)
    shape_times = tuple(np.round(np.arange(t_end - shape_span, t_end + 1e-9, 0.02), 10))
    every = max(1, int(round(0.02 / dt)))
    spec = RecordSpec(every=every, positions_at=tuple(s_points), shapes_at=shape_times,
                      closure=False)
    t0 = time.perf_counter()
    failure = None
    # a large load applied at t = 0 can need a finer step for the first violent transient:
    # on a Newton failure the run is repeated at dt/2, then dt/4 (the step used is recorded)
    for attempt in range(3):
        try:
            traj = simulate(sc, t_end=t_end, dt=dt, nodes=nodes,
                            record=replace(spec, every=max(1, int(round(0.02 / dt)))))
            failure = None
            break
        except ConvergenceError as exc:
            if exc.partial is None:
                raise
            traj, failure = exc.partial, f"dt = {dt:g}: {exc}"
            dt = 0.5 * dt
    t, shear = traj.t, traj.records["shear_midspan"]
    t_s, f = steady_window(t, shear) if failure is None else (None, None)
    xs = traj.records["positions"]
    amp = 0.0
    if t_s is not None:
        i0 = int(np.searchsorted(t, t_s))
        amp = 0.5 * float(np.ptp(xs[i0:, n_s // 2, 0]))
    rec = traj.records
    from types import SimpleNamespace
    f_beat = (beat_modes(SimpleNamespace(t=t, x=xs, steady_from=t_s))["frequency_hz"]
              if t_s is not None else None)
    return BeatingRun(end_to_end=end_to_end, F=F, drag=drag, nodes=nodes, dt=traj.settings['dt'], t_end=t_end,
                      t=t, shear=shear, s_points=s_points, x=xs,
                      shape_times=np.asarray(rec.get("shape_times", [])),
                      shapes=np.asarray(rec.get("shapes", np.zeros((0, nodes, 3)))),
                      steady_from=t_s, frequency_hz=f_beat, shear_hz=f,
                      amplitude=amp,
                      runtime_s=time.perf_counter() - t0,
                      newton_mean=traj.newton_iterations_mean, failure=failure)


class RunCache:
    """Beating runs computed once and shared by the studies that ask for the same cases (the
    shapes, harmonics and frequency studies): `rodstab reproduce` passes one to each study of
    that group."""

    def __init__(self):
        self._runs: dict[tuple, BeatingRun] = {}

    def __len__(self) -> int:
        return len(self._runs)

    def beating_runs(self, cases, workers: int = 2) -> list[BeatingRun]:
        """`BeatingRun` for each (end_to_end, F, drag, nodes, dt, t_end) case, each computed
        once, ``workers`` at a time."""
        cases = [tuple(c) for c in cases]
        todo = [c for c in dict.fromkeys(cases) if c not in self._runs]
        for c, r in zip(todo, run_many(_beating_run, todo, workers)):
            self._runs[c] = r
        return [self._runs[c] for c in cases]


def beating_runs(cases, workers: int = 2, cache: RunCache | None = None) -> list[BeatingRun]:
    """`BeatingRun` for each case, from ``cache`` (computed there when missing), or from a cache
    of this call alone."""
    return (cache if cache is not None else RunCache()).beating_runs(cases, workers)


def simulate_or_partial(scene: Scene, **options):
    """(trajectory, failure): `rodstab.sim.simulate` of a study's run, and on a solver failure
    the trajectory computed until then with the failure's message (a study reports a failed
    run beside the others instead of stopping)."""
    from ..errors import ConvergenceError
    from ..sim import simulate
    try:
        return simulate(scene, **options), None
    except ConvergenceError as exc:
        return exc.partial, str(exc)


def run_many(fn, args_list, workers: int = 2):
    """Map ``fn`` over argument tuples with up to ``workers`` processes (order kept)."""
    if workers <= 1 or len(args_list) <= 1:
        return [fn(*a) for a in args_list]
    from concurrent.futures import ProcessPoolExecutor
    with ProcessPoolExecutor(min(workers, len(args_list))) as pool:
        return list(pool.map(fn, *zip(*args_list)))


def fmt(x, digits: int = 4) -> str:
    if x is None or (isinstance(x, float) and not np.isfinite(x)):
        return "-"
    return f"{x:.{digits}g}"


def script_main(name: str, argv=None) -> dict:
    """The ``__main__`` of a study script: ``python studies/<name>.py [--quick] [--out DIR]``.

    Runs the registered study ``name`` (the same as ``rodstab reproduce --only name``, without
    results.md) and prints its claims, outputs and run time as JSON.
    """
    import argparse
    import importlib
    import json

    module = importlib.import_module(f"rodstab.studies.{name}")
    doc = (module.__doc__ or name).strip().splitlines()[0]
    p = argparse.ArgumentParser(prog=f"studies/{name}.py", description=doc)
    p.add_argument("--quick", action="store_true", help="reduced resolution (as CI runs it)")
    p.add_argument("--out", default=f"studies_out/{name}", help="output folder")
    args = p.parse_args(argv)
    result = module.run(args.quick, Path(args.out))
    print(json.dumps({"claims": result["claims"], "outputs": result["outputs"],
                      "runtime_s": result["runtime_s"]}, indent=1, default=str))
    return result
