"""Where the points of a sweep run: in process, on the local cores, or on Dask distributed.

Every executor has ``imap_unordered(fn, items)``, which yields ``(item, fn(item))`` as the
results come in, keeping only a small window of tasks in flight (so the store and the progress
line follow the work, and a killed sweep loses only the points that were running).  ``fn`` never
raises for a point's own failure (see `rodstab.sweep.run.run_task`); an executor raises only when
the machinery breaks (a worker process killed, the scheduler gone).

`LocalExecutor` needs only the standard library (`concurrent.futures.ProcessPoolExecutor`);
`DaskExecutor` imports ``dask.distributed`` when it is made (the optional extra ``rodstab[dask]``).
"""
from __future__ import annotations

import os
import threading
import time
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import Callable, Iterable, Iterator

from ..errors import RodstabError


def available_cores() -> int:
    """Cores this process may run on (the affinity mask where the OS has one)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


class SerialExecutor:
    """Runs every point in this process, one after the other."""

    name = "serial"
    workers = 1

    def imap_unordered(self, fn: Callable, items: Iterable) -> Iterator:
        for item in items:
            yield item, fn(item)

    def close(self) -> None:
        pass


def _watch_parent(parent: int) -> None:
    # a worker whose sweep was killed (SIGKILL leaves no chance to shut the pool down) would
    # otherwise sit on an orphaned queue; it notices the new parent and exits
    while True:
        time.sleep(0.5)
        if os.getppid() != parent:
            os._exit(1)


def _worker_init() -> None:
    threading.Thread(target=_watch_parent, args=(os.getppid(),), daemon=True).start()


class LocalExecutor:
    """Runs points in worker processes on this machine's cores.

    Parameters
    ----------
    workers : int, optional
        Number of processes (default: the cores available).
    mp_context : str, optional
        multiprocessing start method; default ``"fork"`` where the OS has it and this process
        runs a single thread (cheap start, the workers inherit the loaded modules and the
        environment, e.g. OPENBLAS_NUM_THREADS), else ``"spawn"`` (forking a threaded process
        can deadlock).
    """

    name = "local"

    def __init__(self, workers: int | None = None, mp_context: str | None = None):
        import multiprocessing
        self.workers = int(workers or available_cores())
        if self.workers < 1:
            raise RodstabError(f"--workers must be >= 1, got {workers}")
        if mp_context is None:
            methods = multiprocessing.get_all_start_methods()
            mp_context = "fork" if "fork" in methods and threading.active_count() == 1 else "spawn"
        self.context = multiprocessing.get_context(mp_context)

    def imap_unordered(self, fn: Callable, items: Iterable) -> Iterator:
        from concurrent.futures.process import BrokenProcessPool
        window = 2 * self.workers
        pool = ProcessPoolExecutor(self.workers, mp_context=self.context,
                                   initializer=_worker_init)
        it = iter(items)
        running: dict = {}
        try:
            for item in it:
                running[pool.submit(fn, item)] = item
                if len(running) >= window:
                    break
            while running:
                done, _ = wait(running, return_when=FIRST_COMPLETED)
                for fut in done:
                    item = running.pop(fut)
                    try:
                        result = fut.result()
                    except BrokenProcessPool:
                        raise RodstabError("a worker process died (killed, or out of memory); the "
                                           "points finished so far are in the store: run the "
                                           "sweep again to compute the rest") from None
                    nxt = next(it, None)
                    if nxt is not None:
                        running[pool.submit(fn, nxt)] = nxt
                    yield item, result
        finally:
            pool.shutdown(wait=True, cancel_futures=True)

    def close(self) -> None:
        pass


class DaskExecutor:
    """Runs points on a Dask distributed cluster.

    Parameters
    ----------
    address : str, optional
        Scheduler address (``tcp://host:8786``); with ``client`` None, a `distributed.Client`
        is opened on it and closed by `close`.
    client : distributed.Client, optional
        An open client to use instead (left open).

    The workers need rodstab importable (the same version: it is part of every point's key).
    Tasks are submitted with ``pure=False`` (Dask must not merge them: the store does the
    deduplication) and retried up to ``retries`` times when a worker is lost.
    """

    name = "dask"

    def __init__(self, address: str | None = None, client=None, retries: int = 2):
        try:
            from distributed import Client
        except ImportError:
            raise RodstabError("--scheduler needs Dask distributed, an optional extra: "
                               "pip install 'rodstab[dask]' (or dask[distributed])") from None
        self._own = client is None
        if client is None:
            if not address:
                raise RodstabError("DaskExecutor needs a scheduler address or a client")
            try:
                client = Client(address, timeout="20s")
            except (OSError, TimeoutError) as exc:
                raise RodstabError(f"cannot reach the Dask scheduler at {address}: {exc}") from None
        self.client = client
        self.retries = retries
        self.workers = max(1, sum(client.nthreads().values()))

    def imap_unordered(self, fn: Callable, items: Iterable) -> Iterator:
        from distributed import as_completed
        window = 2 * self.workers
        it = iter(items)
        running: dict = {}
        for item in it:
            running[self.client.submit(fn, item, pure=False, retries=self.retries)] = item
            if len(running) >= window:
                break
        ac = as_completed(list(running))
        try:
            for fut in ac:
                item = running.pop(fut)
                try:
                    result = fut.result()
                except Exception as exc:  # the machinery, not the point (run_task never raises)
                    raise RodstabError(f"Dask could not run a point: {type(exc).__name__}: "
                                       f"{exc}") from None
                nxt = next(it, None)
                if nxt is not None:
                    f2 = self.client.submit(fn, nxt, pure=False, retries=self.retries)
                    running[f2] = nxt
                    ac.add(f2)
                yield item, result
        finally:
            for fut in running:
                fut.cancel()

    def close(self) -> None:
        if self._own:
            self.client.close()


def make_executor(workers: int | None = None, scheduler: str | None = None):
    """The executor for the command line's options: Dask with a scheduler, else local (serial
    for one worker)."""
    if scheduler:
        return DaskExecutor(scheduler)
    if workers == 1:
        return SerialExecutor()
    return LocalExecutor(workers)
