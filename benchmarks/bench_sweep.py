"""Benchmark: a 200-point sweep of short time runs, serial against local parallel, and the Dask
path's overhead per task.

The sweep is the paper's rod over follower load (20 values, 2-21 N/m) x pre-stress (L_ee/L =
0.9 ... 0.5) x drag law (Stokes, Morrison), each point a 3 s time run on 16 nodes, dt = 0.01 s
(0.1-0.6 s of computing each).  Printed: wall times, the speed-up of 2 local worker processes and
its efficiency (speed-up / 2), whether the parallel results equal the serial ones bit for bit, the
store's cost per point (a no-op quantity run serially), and the per-task overhead of a Dask
LocalCluster (2 workers x 1 thread on loopback) and of the local process pool on no-op tasks.

Run:  OPENBLAS_NUM_THREADS=1 python benchmarks/bench_sweep.py [--quick] [--workers 2]
(about 2 minutes on 2 cores; --quick: 40 points).
"""
from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from rodstab.sweep import LocalExecutor, SerialExecutor, run_sweep  # noqa: E402


def spec(n_loads: int = 20, n_slack: int = 5) -> dict:
    return {"name": "bench", "quantity": "summary", "base": "prestressed_stokes",
            "scene": {"numerics": {"nodes": 16, "t_end": 3.0, "dt": 0.01}},
            "axes": {"loads.follower_density": {"start": 2.0, "stop": 2.0 + (n_loads - 1),
                                                "num": n_loads},
                     "prestress.end_to_end": {"start": 0.9, "stop": 0.5, "num": n_slack},
                     "drag.law": ["stokes", "morrison"]}}


def noop(scene, options):
    """A quantity that does no work: what remains is the machinery's cost per point."""
    return {"value": scene.loads.follower_density}


def noop_spec(n: int) -> dict:
    return {"name": "noop", "quantity": f"{__name__}:noop",
            "axes": {"loads.follower_density": {"start": 0.0, "stop": float(n - 1), "num": n}}}


def _same(a, b) -> int:
    return sum({k: v for k, v in p.result.items() if k != "runtime_s"}
               == {k: v for k, v in q.result.items() if k != "runtime_s"}
               for p, q in zip(a.points, b.points))


def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="40 points instead of 200")
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    sp = spec(4, 5) if args.quick else spec()
    tmp = Path(tempfile.mkdtemp(prefix="bench_sweep_"))
    print(f"rodstab sweep benchmark: {'40' if args.quick else '200'} points, nodes 16, dt 0.01 s, "
          f"t_end 3 s; store under {tmp}")
    # the machine may be shared: the load says how far the timings can be trusted
    print(f"load average at start: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")

    serial, t_s = timed(lambda: run_sweep(sp, tmp / "serial", executor=SerialExecutor()))
    n = len(serial.points)
    per = np.array([p.result["runtime_s"] for p in serial.points])
    print(f"serial          : {t_s:7.2f} s  ({n} points, simulate {per.mean():.3f} s mean, "
          f"{per.min():.3f}-{per.max():.3f} s; {serial.failed} failed)")
    par, t_p = timed(lambda: run_sweep(sp, tmp / "local", executor=LocalExecutor(args.workers)))
    speedup = t_s / t_p
    print(f"local x{args.workers}        : {t_p:7.2f} s  speed-up {speedup:.2f}, efficiency "
          f"{speedup / args.workers:.0%}; results equal to serial bit for bit: "
          f"{_same(serial, par)}/{n}")
    again, t_r = timed(lambda: run_sweep(sp, tmp / "local", executor=LocalExecutor(args.workers)))
    print(f"load average now: {os.getloadavg()[0]:.2f}")
    print(f"rerun (store)   : {t_r:7.3f} s  ({again.from_store} from the store, "
          f"{again.computed} computed)")

    m = 200
    _, t_noop = timed(lambda: run_sweep(noop_spec(m), tmp / "noop_serial",
                                        executor=SerialExecutor()))
    print(f"no-op serial    : {1e3 * t_noop / m:7.2f} ms per point (spec expansion, key, store "
          f"write with fsync, log)")
    _, t_noop_l = timed(lambda: run_sweep(noop_spec(m), tmp / "noop_local",
                                          executor=LocalExecutor(args.workers)))
    print(f"no-op local x{args.workers}  : {1e3 * t_noop_l / m:7.2f} ms per point wall (pool start "
          f"included)")
    try:
        import distributed
    except ImportError:
        print("dask            : not installed (pip install 'rodstab[dask]'); skipped")
        return
    import logging
    logging.getLogger("distributed").setLevel(logging.ERROR)
    t0 = time.perf_counter()
    with distributed.LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=False,
                                  protocol="tcp", host="127.0.0.1", scheduler_port=0,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        t_up = time.perf_counter() - t0
        from rodstab.sweep import DaskExecutor
        ex = DaskExecutor(client=client)
        _, t_noop_d = timed(lambda: run_sweep(noop_spec(m), tmp / "noop_dask", executor=ex))
        over = (t_noop_d - t_noop) / m
        print(f"no-op dask x{args.workers}   : {1e3 * t_noop_d / m:7.2f} ms per point wall; "
              f"overhead over serial {1e3 * over:.2f} ms per task (cluster start {t_up:.2f} s)")
        # raw round trip of one tiny task, no store
        t0 = time.perf_counter()
        for _ in range(50):
            client.submit(len, [0], pure=False).result()
        print(f"dask round trip : {1e3 * (time.perf_counter() - t0) / 50:7.2f} ms per "
              f"submit+result (one at a time)")
    sub = spec(4, 5)   # 40 real points (a subset of the serial sweep: their results are stored)
    ref = run_sweep(sub, tmp / "serial")
    with distributed.LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=False,
                                  protocol="tcp", host="127.0.0.1", scheduler_port=0,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        from rodstab.sweep import DaskExecutor
        dres, t_d = timed(lambda: run_sweep(sub, tmp / "dask_threads",
                                            executor=DaskExecutor(client=client)))
        print(f"dask threads x{args.workers}: {t_d:7.2f} s for {len(dres.points)} real points "
              f"(one interpreter: the GIL serialises the Python parts); equal to serial: "
              f"{_same(ref, dres)}/{len(dres.points)}")
    t0 = time.perf_counter()
    with distributed.LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                                  protocol="tcp", host="127.0.0.1", scheduler_port=0,
                                  dashboard_address=None,
                                  env={"OPENBLAS_NUM_THREADS": "1"}) as cluster, \
            distributed.Client(cluster) as client:
        t_up = time.perf_counter() - t0
        t0 = time.perf_counter()
        for _ in range(50):
            client.submit(len, [0], pure=False).result()
        rt = (time.perf_counter() - t0) / 50
        dres, t_d = timed(lambda: run_sweep(sub, tmp / "dask_procs",
                                            executor=DaskExecutor(client=client)))
        _, t_l = timed(lambda: run_sweep(sub, tmp / "local_sub",
                                         executor=LocalExecutor(args.workers)))
        print(f"dask procs x{args.workers}  : {t_d:7.2f} s for {len(dres.points)} real points "
              f"vs local x{args.workers} {t_l:.2f} s (cluster start {t_up:.1f} s, round trip "
              f"{1e3 * rt:.1f} ms); equal to serial: {_same(ref, dres)}/{len(dres.points)}")

if __name__ == "__main__":
    main()
