"""Beck's column at half its flutter load: wall time and accuracy of the time-domain simulator.

The paper's rod (Table 1) as a cantilever with a compressive tangential tip load
P = 0.5 P_cr = 0.5 * 20.0510 EI/L^2, no drag, 50 grid points, 10 s of simulated time, released
from the scene's default disturbance.  The first two bending frequencies are fitted to the tip
displacement (least squares) and compared with the converged values: the finite eigenvalues of
the Chebyshev collocation problem (rotary inertia included), converged to 1e-12.

For reference: an explicit Cosserat code (PyElastica 1.0.0) needs a stable step of about
1.5 microseconds for this rod and took about 250 s for the same 10 s.

Run: python benchmarks/bench_beck.py [--repeat 3] [--dt 0.01] [--nodes 50]
"""
from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from rodstab.analysis import fit_frequencies  # noqa: E402
from rodstab.reference import beck_critical_load  # noqa: E402
from rodstab.scene import scene_from_dict  # noqa: E402
from rodstab.sim import RecordSpec, simulate  # noqa: E402
from rodstab.stability import spectrum  # noqa: E402


def beck_scene(fraction: float):
    base = scene_from_dict({"ends": {"left": "clamped", "right": "free"}})
    rod = base.rod
    p_cr = beck_critical_load()[0] * rod.EI2 / rod.length ** 2
    return base.with_values(**{"loads.tip_follower": fraction * p_cr}), p_cr


def converged_frequencies(scene, count=2):
    sp = spectrum(scene, N=40)
    lam = sp.eigenvalues[sp.trusted]
    w = np.sort(np.abs(lam.imag[lam.imag > 1e-9]))
    return w[:count]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--dt", type=float, default=0.01)
    ap.add_argument("--nodes", type=int, default=50)
    ap.add_argument("--t-end", type=float, default=10.0)
    args = ap.parse_args()
    scene, p_cr = beck_scene(0.5)
    ref = converged_frequencies(scene)
    times, freqs = [], None
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        traj = simulate(scene, t_end=args.t_end, dt=args.dt, nodes=args.nodes,
                        record=RecordSpec(positions_at=(scene.rod.length,), shear_midspan=False))
        times.append(time.perf_counter() - t0)
        freqs = fit_frequencies(traj.t, traj.records["positions"][:, 0, 0], 2)
    err = np.abs(freqs / ref - 1)
    print(f"Beck's column, P = 0.5 P_cr = {0.5 * p_cr:.4f} N, nodes {args.nodes}, dt {args.dt} s, "
          f"rho_inf {scene.numerics.rho_inf}, t_end {args.t_end} s ({traj.stats['steps']} steps)")
    print(f"  wall time: median {np.median(times):.3f} s, min {min(times):.3f} s over {args.repeat} runs")
    print(f"  Newton iterations per step {traj.newton_iterations_mean:.2f}, "
          f"factorisations {traj.stats['factorizations']}")
    for k in range(2):
        print(f"  bending frequency {k + 1}: {freqs[k]:.6f} rad/s, converged {ref[k]:.6f} rad/s, "
              f"relative error {err[k]:.2e}")
    print(f"  speed-up against 250 s: {250.0 / np.median(times):.0f}x")


if __name__ == "__main__":
    main()
