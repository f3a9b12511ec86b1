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


#: the paper's numbers for Beck's column (EI/L^2): the classical value as printed, and its
#: own simulation
PAPER_CLASSICAL, PAPER_SIMULATION = 20.51, 20.10


def compute(quick: bool) -> dict:
    """Every number of the study (no files): P_cr from mpmath, the spectral module, fixed-load
    time runs on two grids with their Richardson value, and the paper's slow ramp."""
    t_all = time.perf_counter()
    scene = load_scene(SCENES / "beck.toml")
    k = load_scale(scene, "tip_follower")
    exact, omega_exact = (float(v) for v in reference.beck_critical_load())
    from ..stability import critical_load
    cp = critical_load(scene, "tip_follower", N=24 if quick else 32)
    grids = (16, 32) if quick else (32, 64)
    td = {n: find_onset(scene, "tip_follower", guess=20.05 * k, nodes=n, dt=0.01, rho_inf=1.0,
                        rel_tol=2e-3 if quick else 5e-4) for n in grids}
    n1, n2 = grids
    v1, v2 = td[n1].value / k, td[n2].value / k
    ramp = ramp_estimate(scene, 19.6, 21.2, 160.0 if quick else 320.0, grids[-1], 0.01)
    rod = scene.rod
    return {"scene": scene, "scale": k, "exact": exact, "omega_exact": omega_exact,
            "spectral": cp, "grids": grids, "td": td,
            "richardson": v2 + (v2 - v1) / ((n2 / n1) ** 2 - 1), "ramp": ramp,
            "frequency_TD": td[n2].frequency * np.sqrt(rod.mass_per_length * rod.length ** 4
                                                       / rod.EI2),
            "runtime_s": time.perf_counter() - t_all}


def claims(r: dict) -> list[dict]:
    """The paper's two numbers against the exact value; every verdict computed."""
    exact, rich = r["exact"], r["richardson"]
    spec = r["spectral"].value / r["scale"]
    return [
        Claim("Beck's column: classical P_cr",
              f"{PAPER_CLASSICAL} EI/L^2 (printed as the classical value)",
              f"{rich:.4f}", f"{spec:.6f}",
              "refuted" if abs(PAPER_CLASSICAL - exact) / exact > 5e-3 else "confirmed",
              f"the classical value is {exact:.6f} (mpmath); {PAPER_CLASSICAL} is a misprint of "
              f"20.05 ({100 * (PAPER_CLASSICAL - exact) / exact:.1f} % off)").as_dict(),
        Claim("Beck's column: the paper's simulation",
              f"{PAPER_SIMULATION} EI/L^2, within 2 % of classical",
              f"{rich:.4f} (err {100 * (rich - exact) / exact:+.3f} %)",
              f"{spec:.6f} (err {100 * (spec - exact) / exact:+.1e} %)",
              "confirmed" if abs(rich - exact) / exact < 5e-3 else "refuted",
              f"paper's {PAPER_SIMULATION} is {100 * (PAPER_SIMULATION - exact) / exact:+.2f} % "
              "from exact").as_dict(),
    ]


def write(r: dict, out: Path) -> list[str]:
    """beck.csv: each method's P_cr, its error against mpmath, its estimate and its cost."""
    k, exact, cp = r["scale"], r["exact"], r["spectral"]
    spec = cp.value / k
    rows = [("spectral", f"N={cp.N} (N_coarse={cp.N_coarse})", spec, spec - exact,
             cp.error_estimate / k, cp.runtime_s)]
    rows += [("time, fixed loads", f"nodes={n}, dt=0.01, rho_inf=1", o.value / k,
              o.value / k - exact, (o.bracket[1] - o.bracket[0]) / k, o.runtime_s)
             for n, o in r["td"].items()]
    n1, n2 = r["grids"]
    rich = r["richardson"]
    rows.append(("time, Richardson", f"nodes {n1}+{n2}", rich, rich - exact,
                 abs(rich - r["td"][n2].value / k), r["td"][n1].runtime_s + r["td"][n2].runtime_s))
    ramp = r["ramp"]
    if ramp["value"] is not None:
        rows.append(("time, slow ramp (paper)", f"nodes={n2}, dt=0.01, 0.01 EI/L^2/s",
                     ramp["value"], ramp["value"] - exact, float("nan"), ramp["runtime_s"]))
    return [str(write_csv(out / "beck.csv", ["method", "numerics", "P_cr_L2_over_EI", "error",
                                             "error_estimate", "runtime_s"], rows))]


def run(quick: bool, out: Path) -> dict:
    """Compute, write ``beck.csv`` and ``beck.png`` under ``out``, return numbers and claims."""
    t_all = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    r = compute(quick)
    from ..plots.studies import plot_beck
    png = plot_beck(r["td"], r["scale"], r["exact"], r["ramp"], out / "beck.png")
    k, grids, td = r["scale"], r["grids"], r["td"]
    return {"name": NAME, "claims": claims(r),
            "numbers": {"exact": r["exact"], "spectral": r["spectral"].value / k,
                        "spectral_runtime_s": r["spectral"].runtime_s,
                        "time_domain": {str(n): td[n].value / k for n in grids},
                        "time_domain_runtime_s": {str(n): td[n].runtime_s for n in grids},
                        "richardson": r["richardson"], "ramp": r["ramp"]["value"],
                        "ramp_runtime_s": r["ramp"]["runtime_s"],
                        "frequency_TD": r["frequency_TD"], "frequency_exact": r["omega_exact"]},
            "outputs": write(r, out) + [str(png)], "runtime_s": time.perf_counter() - t_all}
