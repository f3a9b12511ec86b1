"""Running a sweep: expand the spec, skip what the store has, compute the rest, tabulate.

`run_sweep` is the one entry point (the ``rodstab sweep`` command calls it).  Every point is
validated before any is computed; each finished point is written to the store the moment its
result arrives, so a sweep killed at any instant and started again computes only the points
that were missing, and none twice.  Points with the same key (a duplicated axis value) are
computed once.
"""
from __future__ import annotations

import csv
import sys
import time
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from ..errors import RodstabError
from ..scene import scene_from_dict
from .executors import SerialExecutor, make_executor
from .quantities import get_quantity, jsonable
from .spec import Point, SweepSpec, load_spec, spec_from_dict
from .store import Store, point_key


@dataclass(frozen=True)
class Task:
    """One unique point to compute (picklable: it crosses to worker processes and Dask).

    Attributes
    ----------
    key : str
        Store key.
    func : callable
        The quantity's function (module level, pickled by reference).
    scene : dict
        The point's full scene dict (`Scene.to_dict`).
    options : dict
        The quantity's resolved options.
    """

    key: str
    func: Callable
    scene: dict
    options: dict


def run_task(task: Task) -> dict:
    """Compute one point; never raises for the point's own trouble.

    Returns ``{"status": "ok" | "failed" | "error", "result": dict, "runtime_s": float}``:
    ``failed`` when the quantity reports a solver failure (a finished result: kept), ``error``
    when it raised (a bug or a bad input the checks missed: not stored, so a new run retries it).
    """
    t0 = time.perf_counter()
    try:
        result = jsonable(task.func(scene_from_dict(task.scene), dict(task.options)))
        if not isinstance(result, dict):
            raise TypeError(f"a quantity must return a dict, got {type(result).__name__}")
        status = "failed" if result.get("failure") else "ok"
    except RodstabError as exc:
        # a solver that refused the scene: a result of the physics, kept like a failure
        result, status = {"failure": str(exc)}, "failed"
    except Exception as exc:  # noqa: BLE001 - reported per point, the sweep goes on
        last = traceback.extract_tb(exc.__traceback__)[-1]
        result = {"error": f"{type(exc).__name__}: {exc} ({Path(last.filename).name}:{last.lineno})"}
        status = "error"
    return {"status": status, "result": result, "runtime_s": time.perf_counter() - t0}


@dataclass(frozen=True)
class PointResult:
    """The outcome of one sweep point.

    Attributes
    ----------
    index : int
    values : dict
        Swept values (dotted key -> value).
    key : str
        Store key.
    status : str
        ``ok``, ``failed`` (the solver gave up: ``result["failure"]`` says when and why) or
        ``error`` (the computation raised; not stored).
    result : dict
        The quantity's result.
    source : str
        ``computed`` in this run, or ``store``.
    """

    index: int
    values: dict
    key: str
    status: str
    result: dict
    source: str


@dataclass(frozen=True)
class SweepResult:
    """A finished sweep.

    Attributes
    ----------
    spec : SweepSpec
    points : tuple of PointResult
        In the sweep's order.
    computed : int
        Unique points computed by this run.
    from_store : int
        Unique points found in the store.
    runtime_s : float
    executor : str
    workers : int
    store : str
        The store's root.
    """

    spec: SweepSpec
    points: tuple
    computed: int
    from_store: int
    runtime_s: float
    executor: str
    workers: int
    store: str

    @property
    def failed(self) -> int:
        return sum(p.status == "failed" for p in self.points)

    @property
    def errors(self) -> int:
        return sum(p.status == "error" for p in self.points)

    @property
    def plot_column(self) -> str:
        """The column a plot of this sweep shows: the spec's ``plot``, else its quantity's
        primary result."""
        from .quantities import get_quantity
        return self.spec.plot or get_quantity(self.spec.quantity).primary

    def column(self, name: str) -> np.ndarray:
        """A result or swept column over the points (float; NaN where absent or not a number)."""
        out = np.full(len(self.points), np.nan)
        for i, p in enumerate(self.points):
            v = p.values.get(name, p.result.get(name))
            if isinstance(v, (int, float)) and not isinstance(v, bool):
                out[i] = v
        return out

    def table_columns(self) -> list[str]:
        """Columns of the summary table: index, swept keys, status, the quantity's scalars."""
        q = get_quantity(self.spec.quantity)
        scalars: list[str] = [c for c in q.columns]
        for p in self.points:
            for k, v in p.result.items():
                if k not in scalars and (v is None or isinstance(v, (bool, int, float, str))):
                    scalars.append(k)
        return ["index", *self.spec.axis_keys, "status", *scalars, "source", "key"]

    def to_dict(self) -> dict[str, Any]:
        """The ``rodstab sweep --json`` summary (without the outputs)."""
        return {"name": self.spec.name, "quantity": self.spec.quantity,
                "points": len(self.points), "unique": self.computed + self.from_store,
                "computed": self.computed, "from_store": self.from_store,
                "failed": self.failed, "errors": self.errors, "runtime_s": self.runtime_s,
                "executor": self.executor, "workers": self.workers, "store": self.store}


def prepare(spec: SweepSpec) -> tuple[list[Point], list[str], dict[str, Task]]:
    """Validate every point and build its task.

    Returns the points, each point's key (same order) and the unique tasks by key.

    Raises
    ------
    SceneError
        On a bad spec, a bad point (naming the scene key and the point) or a bad option.
    """
    from .. import __version__
    q = get_quantity(spec.quantity)
    points = spec.expand()
    keys, tasks = [], {}
    for p in points:
        scene_dict = p.scene.to_dict()
        options = jsonable(q.resolve(p.scene, spec.options))
        key = point_key(scene_dict, q.name, q.version, options, __version__)
        keys.append(key)
        if key not in tasks:
            tasks[key] = Task(key, q.func, scene_dict, options)
    return points, keys, tasks


class _Progress:
    """One line on stderr for the whole sweep: done / total, from the store, failed, time left."""

    def __init__(self, total: int, from_store: int, stream=None, min_interval: float = 2.0):
        self.total, self.done, self.store, self.failed = total, from_store, from_store, 0
        self.stream = stream or sys.stderr
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.t0 = time.perf_counter()
        self.last = -1e9
        self.min_interval = 0.2 if self.tty else min_interval
        self.show(force=True)

    def update(self, status: str) -> None:
        self.done += 1
        self.failed += status != "ok"
        self.show(force=self.done == self.total)

    def show(self, force: bool = False) -> None:
        now = time.perf_counter()
        if not force and now - self.last < self.min_interval:
            return
        self.last = now
        el = now - self.t0
        new = self.done - self.store
        left = (self.total - self.done) * el / new if new else float("nan")
        eta = f", ~{left:.0f} s left" if np.isfinite(left) and self.done < self.total else ""
        line = (f"sweep: {self.done}/{self.total} points ({self.store} from store, "
                f"{self.failed} failed), {el:.1f} s{eta}")
        end = "\n" if (not self.tty or self.done == self.total) else ""
        print(("\r" if self.tty else "") + line, end=end, file=self.stream, flush=True)


def run_sweep(spec: SweepSpec | str | Path | dict, store: Store | str | Path, *,
              workers: int | None = None, scheduler: str | None = None, executor=None,
              progress: bool | Callable[[int, int], None] = False) -> SweepResult:
    """Compute a sweep, reusing and filling a content-keyed store.

    Parameters
    ----------
    spec : SweepSpec, path or dict
        The sweep (`rodstab.sweep.spec`).
    store : Store or path
        Where finished points are kept.
    workers : int, optional
        Local worker processes (default: the available cores; 1 runs in this process).
    scheduler : str, optional
        Dask scheduler address; the points then run on that cluster.
    executor : optional
        An executor object (`SerialExecutor`, `LocalExecutor`, `DaskExecutor`) overriding
        ``workers`` and ``scheduler``.
    progress : bool or callable
        True prints a progress line on stderr; a callable gets (done, total) after each point.

    Returns
    -------
    SweepResult
    """
    t0 = time.perf_counter()
    if isinstance(spec, (str, Path)):
        spec = load_spec(spec)
    elif isinstance(spec, dict):
        spec = spec_from_dict(spec)
    store = store if isinstance(store, Store) else Store(store)
    points, keys, tasks = prepare(spec)
    records: dict[str, dict] = {}
    for key in tasks:
        rec = store.get(key)
        if rec is not None:
            records[key] = rec
    found = len(records)
    todo = [t for k, t in tasks.items() if k not in records]
    bar = None
    if progress is True:
        bar = _Progress(len(tasks), found)
    own = executor is None
    if todo and executor is None:
        executor = make_executor(workers, scheduler) if len(todo) > 1 else SerialExecutor()
    computed: dict[str, dict] = {}

    def submitted():
        for t in todo:
            store.log("submit", t.key)
            yield t

    try:
        if todo:
            for task, out in executor.imap_unordered(run_task, submitted()):
                if out["status"] != "error":  # errors are not stored: a new run retries them
                    rec = {"status": out["status"], "quantity": spec.quantity,
                           "options": task.options, "scene": task.scene,
                           "result": out["result"], "compute_s": out["runtime_s"]}
                    store.put(task.key, rec)
                    records[task.key] = rec
                store.log(out["status"] if out["status"] != "ok" else "done", task.key)
                computed[task.key] = out
                if bar:
                    bar.update(out["status"])
                elif callable(progress):
                    progress(found + len(computed), len(tasks))
    finally:
        if own and executor is not None:
            executor.close()
    results = []
    for p, key in zip(points, keys):
        if key in records:
            rec = records[key]
            results.append(PointResult(p.index, p.values, key, rec["status"], rec["result"],
                                       "computed" if key in computed else "store"))
        else:
            out = computed[key]
            results.append(PointResult(p.index, p.values, key, out["status"], out["result"],
                                       "computed"))
    name = executor.name if executor is not None else "none (all points in the store)"
    return SweepResult(spec=spec, points=tuple(results), computed=len(computed), from_store=found,
                       runtime_s=time.perf_counter() - t0, executor=name,
                       workers=int(getattr(executor, "workers", 0)), store=str(store.root))


def write_table(result: SweepResult, path: str | Path, columns: Sequence[str] | None = None) -> Path:
    """The summary table of a sweep as CSV (one row per point; empty cells where absent)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    columns = list(columns or result.table_columns())
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(columns)
        for p in result.points:
            row = []
            for c in columns:
                if c == "index":
                    v = p.index
                elif c in ("status", "source", "key"):
                    v = getattr(p, c)
                elif c in p.values:
                    v = p.values[c]
                else:
                    v = p.result.get(c)
                row.append("" if v is None else (repr(v) if isinstance(v, float) else v))
            w.writerow(row)
    return path
