"""Study 1, Beck's column (paper, section "Benchmark").

Physics: a cantilever under a compressive tangential tip force P, no drag. The straight state
loses stability by flutter (two bending frequencies merge) at P_cr = 20.0510 EI/L^2 (mpmath:
`rodstab.reference.beck_critical_load`); the paper prints 20.51 as the classical value and its
own ramped-load simulation 20.10.  Scalings: P in EI/L^2, time in T = sqrt(m L^4/EI) = 5.32 s for
the Table 1 rod.

Three estimates, each with its error against the exact value and its run time:

* spectral: `rodstab.stability.critical_load` (Chebyshev, N and N + 16);
* time domain, fixed loads: `rodstab.onset.find_onset` (growth rates by the matrix pencil,
  sigma^2 = a (P - P_cr) above onset, bisection) on two grids and their Richardson extrapolation
  (the box scheme is second order in h), rho_inf = 1 (no numerical damping, so the neutral
  modes below onset stay neutral);
* time domain, the paper's protocol: one slowly ramped tip load; the local growth rate of the
  envelope is fitted in sliding windows (matrix pencil) and sigma^2 against P(t) is extrapolated
  to zero over the part of the ramp just above onset.
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from .. import reference
from ..errors import ConvergenceError
from ..onset import find_onset, leading, matrix_pencil
from ..onset.detect import load_scale
from ..scene import load_scene
from ..sim import RecordSpec, simulate
from ..files import write_csv
from .common import SCENES, Claim

NAME = "beck"


def ramp_estimate(scene, p_lo: float, p_hi: float, duration: float, nodes: int, dt: float,
                  window: float = 12.0) -> dict:
    """The paper's protocol: P(t) rises linearly from p_lo to p_hi (EI/L^2 units) over
    ``duration``; sigma(P) from sliding-window pencils; sigma^2 linear in P extrapolated to 0."""
    k = load_scale(scene, "tip_follower")
    L = scene.rod.length
    P = lambda t: k * (p_lo + (p_hi - p_lo) * min(t / duration, 1.0))
    sc = scene.with_values(**{"loads.tip_follower": k * p_lo})
    spec = RecordSpec(every=max(1, int(round(0.05 / dt))), shear_midspan=False,
                      positions_at=(L,), closure=False)
    t0 = time.perf_counter()
    try:
        traj = simulate(sc, t_end=duration, dt=dt, nodes=nodes, rho_inf=1.0, tip_load=P,
                        record=spec, planar=True)
    except ConvergenceError as exc:
        traj = exc.partial
    t, x = traj.t, traj.records["positions"][:, 0, 0]
    step = max(1, int(round(0.5 * window / (t[1] - t[0]))))
    n_w = int(round(window / (t[1] - t[0])))
    rows = []
    for i in range(0, t.size - n_w, step):
        seg = x[i:i + n_w]
        if np.max(np.abs(seg)) > 0.01 * L or np.max(np.abs(seg)) == 0:
            break
        lam = leading(matrix_pencil(t[i:i + n_w], seg / np.max(np.abs(seg)), max_order=6))
        tm = t[i] + 0.5 * window
        rows.append((P(tm) / k, lam.real, lam.imag))
    rows = np.array(rows)
    grow = rows[rows[:, 1] > 0.02] if rows.size else rows
    est = None
    if grow.shape[0] >= 2:
        use = grow[:4]
        a, b = np.polyfit(use[:, 0], use[:, 1] ** 2, 1)
        est = -b / a
    return {"value": est, "rows": rows, "runtime_s": time.perf_counter() - t0}


def run(quick: bool, out: Path) -> dict:
    """Compute, write ``beck.csv`` and ``beck.png`` under ``out``, return numbers and claims."""
    t_all = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    scene = load_scene(SCENES / "beck.toml")
    k = load_scale(scene, "tip_follower")
    exact, omega_exact = (float(v) for v in reference.beck_critical_load())
    rows = []
    # spectral
    from ..stability import critical_load
    N = 24 if quick else 32
    cp = critical_load(scene, "tip_follower", N=N)
    spec_val = cp.value / k
    rows.append(("spectral", f"N={cp.N} (N_coarse={cp.N_coarse})", spec_val,
                 spec_val - exact, cp.error_estimate / k, cp.runtime_s))
    # time domain, fixed loads, two grids
    grids = (16, 32) if quick else (32, 64)
    td = {}
    for n in grids:
        o = find_onset(scene, "tip_follower", guess=20.05 * k, nodes=n, dt=0.01, rho_inf=1.0,
                       rel_tol=2e-3 if quick else 5e-4)
        td[n] = o
        rows.append(("time, fixed loads", f"nodes={n}, dt=0.01, rho_inf=1", o.value / k,
                     o.value / k - exact, (o.bracket[1] - o.bracket[0]) / k, o.runtime_s))
    n1, n2 = grids
    v1, v2 = td[n1].value / k, td[n2].value / k
    rich = v2 + (v2 - v1) / ((n2 / n1) ** 2 - 1)
    rows.append(("time, Richardson", f"nodes {n1}+{n2}", rich, rich - exact, abs(rich - v2),
                 td[n1].runtime_s + td[n2].runtime_s))
    # the paper's ramp
    ramp = ramp_estimate(scene, 19.6, 21.2, 160.0 if quick else 320.0, grids[-1], 0.01)
    if ramp["value"] is not None:
        rows.append(("time, slow ramp (paper)", f"nodes={grids[-1]}, dt=0.01, 0.01 EI/L^2/s",
                     ramp["value"], ramp["value"] - exact, float("nan"), ramp["runtime_s"]))
    write_csv(out / "beck.csv", ["method", "numerics", "P_cr_L2_over_EI", "error",
                                 "error_estimate", "runtime_s"], rows)
    from ..plots.studies import plot_beck
    png = plot_beck(td, k, exact, ramp, out / "beck.png")
    best_td = rich
    verdict = "confirmed" if abs(best_td - exact) / exact < 5e-3 else "refuted"
    claims = [
        Claim("Beck's column: classical P_cr", "20.51 EI/L^2 (printed as the classical value)",
              f"{rich:.4f}", f"{spec_val:.6f}",
              "refuted" if abs(20.51 - exact) / exact > 5e-3 else "confirmed",
              f"the classical value is {exact:.6f} (mpmath); 20.51 is a misprint of 20.05 "
              f"({100 * (20.51 - exact) / exact:.1f} % off)").as_dict(),
        Claim("Beck's column: the paper's simulation", "20.10 EI/L^2, within 2 % of classical",
              f"{rich:.4f} (err {100 * (rich - exact) / exact:+.3f} %)",
              f"{spec_val:.6f} (err {100 * (spec_val - exact) / exact:+.1e} %)", verdict,
              f"paper's 20.10 is {100 * (20.10 - exact) / exact:+.2f} % from exact").as_dict(),
    ]
    return {"name": NAME, "claims": claims,
            "numbers": {"exact": exact, "spectral": spec_val, "spectral_runtime_s": cp.runtime_s,
                        "time_domain": {str(n): td[n].value / k for n in grids},
                        "time_domain_runtime_s": {str(n): td[n].runtime_s for n in grids},
                        "richardson": rich, "ramp": ramp["value"],
                        "ramp_runtime_s": ramp["runtime_s"],
                        "frequency_TD": td[grids[-1]].frequency * np.sqrt(
                            scene.rod.mass_per_length * scene.rod.length ** 4 / scene.rod.EI2),
                        "frequency_exact": omega_exact},
            "outputs": [str(out / "beck.csv"), str(png)],
            "runtime_s": time.perf_counter() - t_all}
