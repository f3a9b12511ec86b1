"""Accuracy against run time of rodstab.stability's critical loads, over the Chebyshev degree N.

Cases (issue 3): Beck's column (tip follower, undamped: flutter), Leipholz's column (uniform
follower, undamped: flutter), the overdamped clamped-free filament (m = 0, Stokes: Hopf) - all
against the mpmath values of `rodstab.reference` - and the paper's rod clamped-clamped at
L_ee/L = 0.9 with Stokes drag (fold), against the fold system re-solved at N = 80.  For each N
the critical load is located at N itself (``N_refine = N``: no refinement solve), so the time is
that of one search.  Then the default call (automatic N, refinement at N + 16 for the error
estimate) and the 20-point F_cr(L_ee/L) boundary (0.5 ... 0.98, continuation of the fold).

    python benchmarks/bench_stability.py [--quick] [--out DIR]

``--out`` writes ``stability_convergence.png`` (error against N) and ``stability_bench.json``.
Times are wall clock (time.perf_counter) and process CPU time (time.process_time), one thread
(OPENBLAS_NUM_THREADS=1); on a shared machine the CPU time is the steadier figure.
Run time of the full script: about 30 s.
"""
from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from rodstab import reference as ref  # noqa: E402
from rodstab.scene import load_scene, scene_from_dict  # noqa: E402
from rodstab.stability import base_state as bs  # noqa: E402
from rodstab.stability import bifurcation as bf  # noqa: E402
from rodstab.stability import linear  # noqa: E402

EB_ROD = {"length": 1.0, "mass_per_length": 1.0, "bending_stiffness": 1.0, "diameter": 1e-8}
CANTILEVER = {"left": "clamped", "right": "free"}


def _cc_reference(sc) -> float:
    """Fold load of the clamped-clamped scene at N = 80 (fold system from just below)."""
    cp = bf.critical_load(sc, N=48, N_refine=48)
    sc0 = sc.with_values(**{"loads.follower_density": 0.0})
    below = bs.equilibrium(sc.with_values(**{"loads.follower_density": 0.999 * cp.value}), N=80)
    x0 = np.linalg.svd(linear.operators(sc0, below).K)[2][-1]
    out = bf._fold_system(sc0, "follower_density", 80, below.params, below.u, x0,
                          0.999 * cp.dimensionless)
    return float(out["p"] * bs.load_scale(sc, "follower_density"))


def cases():
    beck = scene_from_dict({"rod": EB_ROD, "ends": CANTILEVER, "loads": {"tip_follower": 1.0}})
    leip = scene_from_dict({"rod": EB_ROD, "ends": CANTILEVER, "loads": {"follower_density": 1.0}})
    fil = scene_from_dict({"rod": {"length": 1.0, "mass_per_length": 0.0, "bending_stiffness": 1.0},
                           "ends": CANTILEVER, "loads": {"follower_density": 1.0},
                           "drag": {"law": "stokes"}})
    cc = scene_from_dict({"prestress": {"end_to_end": 0.9}, "drag": {"law": "stokes"}})
    return {
        "Beck (flutter)": (beck, lambda: ref.beck_critical_load()[0], (10, 12, 14, 16, 20, 24, 32)),
        "Leipholz (flutter)": (leip, lambda: ref.leipholz_critical_load()[0],
                               (12, 14, 16, 20, 24, 32)),
        "overdamped filament (Hopf)": (fil, lambda: ref.overdamped_follower_filament()[0],
                                       (12, 14, 16, 20, 24, 32)),
        "clamped-clamped 0.9, Stokes (fold)": (cc, lambda: _cc_reference(cc),
                                               (16, 20, 24, 28, 32, 40, 48)),
    }


def _timed(fn):
    w, c = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - w, time.process_time() - c


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer N, no boundary")
    ap.add_argument("--out", help="folder for the convergence plot and the JSON record")
    args = ap.parse_args(argv)
    record = {"cases": {}, "settings": {"OPENBLAS_NUM_THREADS": os.environ["OPENBLAS_NUM_THREADS"]}}
    series = {}
    for name, (sc, reference, Ns) in cases().items():
        value_ref = reference()
        if args.quick:
            Ns = Ns[::2]
        rows = []
        print(f"\n{name}: reference {value_ref:.15g}")
        print(f"{'N':>4} {'rel. error':>11} {'wall s':>8} {'cpu s':>8}")
        for N in Ns:
            try:
                cp, wall, cpu = _timed(lambda: bf.critical_load(sc, N=N, N_refine=N))
                err = abs(cp.value / value_ref - 1)
            except Exception as exc:  # an unresolved N: report it, it is part of the curve
                print(f"{N:>4} {'failed':>11} ({type(exc).__name__})")
                continue
            rows.append({"N": N, "rel_error": err, "wall_s": wall, "cpu_s": cpu, "kind": cp.kind})
            print(f"{N:>4} {err:11.2e} {wall:8.3f} {cpu:8.3f}")
        cp, wall, cpu = _timed(lambda: bf.critical_load(sc))
        err = abs(cp.value / value_ref - 1)
        print(f"default (auto N = {cp.N_coarse}, refined at {cp.N}): rel. error {err:.2e}, "
              f"estimate {cp.error_estimate / cp.value:.1e}, {wall:.3f} s wall, {cpu:.3f} s cpu")
        record["cases"][name] = {"reference": value_ref, "by_N": rows,
                                 "default": {"N": cp.N_coarse, "rel_error": err,
                                             "rel_estimate": cp.error_estimate / cp.value,
                                             "wall_s": wall, "cpu_s": cpu, "kind": cp.kind}}
        series[name] = ([r["N"] for r in rows], [r["rel_error"] for r in rows])
    if not args.quick:
        values = np.linspace(0.5, 0.98, 20)
        for scene_name in ("prestressed_stokes", "prestressed_morrison"):
            sc = load_scene(Path(bf.__file__).parents[1] / "scenes" / f"{scene_name}.toml")
            b, wall, cpu = _timed(lambda: bf.boundary(sc, values=values[::-1]))
            print(f"\n20-point boundary F_cr(L_ee/L), {scene_name}: {wall:.2f} s wall, {cpu:.2f} s "
                  f"cpu; {b.method.count('continued')} continued, max rel. error estimate "
                  f"{np.max(b.error_estimate / b.value):.1e}, kinds {sorted(set(b.kind))}")
            record[f"boundary_{scene_name}"] = {"wall_s": wall, "cpu_s": cpu,
                                                "values": list(values[::-1]),
                                                "F_cr": list(b.value), "kind": list(b.kind)}
    if args.out:
        from rodstab.plots.stability import plot_convergence
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        plot_convergence(series, out / "stability_convergence.png",
                         title="critical load at Chebyshev degree N (no refinement)")
        (out / "stability_bench.json").write_text(json.dumps(record, indent=1, default=float))
        print(f"\nwrote {out / 'stability_convergence.png'} and {out / 'stability_bench.json'}")
    return record


if __name__ == "__main__":
    main()
