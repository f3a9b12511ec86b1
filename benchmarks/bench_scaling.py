"""Cost per time step against the number of grid points (32 to 512).

Two scenes: Beck's column at 0.5 P_cr (small motion: few Newton iterations, the factorisation
kept across steps) and the pre-stressed clamped-clamped rod beating at F = 15 N/m with Stokes
drag (large motion: about seven simplified-Newton iterations and one factorisation per step).
Each run takes 200 steps of dt = 0.01 s after a 1 s warm-up; the figures are the median of
three runs.  A linear cost shows as a constant time per step per node.

Run: python benchmarks/bench_scaling.py [--nodes 32 64 128 256 512] [--planar/--3d]
"""
from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from rodstab.scene import scene_from_dict  # noqa: E402
from rodstab.sim import RecordSpec, simulate  # noqa: E402
from rodstab.sim.integrator import Stepper  # noqa: E402

SCENES = {
    "beck": {"ends": {"left": "clamped", "right": "free"}, "loads": {"tip_follower": 4.58}},
    "beating": {"prestress": {"end_to_end": 0.9}, "loads": {"follower_density": 15.0},
                "drag": {"law": "stokes"}},
}


def per_step(scene, nodes, planar, steps=200, dt=0.01):
    warm = simulate(scene, t_end=1.0, dt=dt, nodes=nodes, planar=planar,
                    record=RecordSpec(shear_midspan=False, closure=False))
    stepper = Stepper(scene, nodes, dt, rho_inf=scene.numerics.rho_inf, planar=planar)
    y, yd = stepper.start(warm.state, 1e-10, 25)
    tol, it = scene.numerics.newton_tol, scene.numerics.newton_max_iter
    t0 = time.perf_counter()
    for n in range(steps):
        y1, yd = stepper.step(y, yd, 1.0 + n * dt, tol, it)
        stepper.accept(y, y1, dt, 1.0 + (n + 1) * dt)
        y = y1
    wall = time.perf_counter() - t0
    return wall / steps, stepper.stats["newton_iterations"] / steps, stepper.stats["factorizations"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--nodes", type=int, nargs="+", default=[32, 64, 128, 256, 512])
    ap.add_argument("--3d", dest="planar", action="store_false")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    print(f"{'scene':>8} {'nodes':>6} {'ms/step':>9} {'us/step/node':>13} {'newton/step':>12} {'factorisations':>15}")
    for name, data in SCENES.items():
        scene = scene_from_dict(data)
        for n in args.nodes:
            runs = [per_step(scene, n, args.planar) for _ in range(args.repeat)]
            t = np.median([r[0] for r in runs])
            print(f"{name:>8} {n:>6} {1e3 * t:9.3f} {1e6 * t / n:13.2f} {runs[0][1]:12.2f} {runs[0][2]:15d}")


if __name__ == "__main__":
    main()
