"""Study 6, fixed-free and pinned-free filaments (the paper's discussion, after its ref. on
active filaments): a cantilever under a uniform compressive follower load.

Physics and scalings: beta = F L^3/EI.  Overdamped (no inertia, Stokes drag zeta on the normal
velocity): time in zeta L^4/EI; the straight state loses stability by a Hopf bifurcation at
beta_cr = 76.10 (mpmath, `rodstab.reference.overdamped_follower_filament`; the paper quotes 75.5
from the literature), and far above it the frequency is quoted to grow as |F|^(4/3).  Here a unit
rod (L = EI = 1, zeta = 1) is used.  Inertial: the Table 1 rod clamped-free with Stokes drag
(scene ``cantilever_follower``), Hopf onset from both solvers.  Pinned-free (scene
``pinned_free``): past onset the rod does not beat but rotates steadily about the pin; the mean
rotation rate of the chord (pin to free end) and its steadiness are measured.
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from .. import reference
from ..errors import ConvergenceError
from ..onset import find_onset
from ..scene import load_scene, scene_from_dict
from ..sim import RecordSpec, simulate
from .common import SCENES, Claim, run_many, write_csv
from .frequency import power_fit

NAME = "filaments"


def overdamped_rod(beta: float = 0.0, nodes: int = 32):
    """Unit overdamped cantilever: L = EI = 1, zeta = rho_f d Cn / 2 = 1, follower density beta."""
    return scene_from_dict({
        "rod": {"length": 1.0, "bending_stiffness": 1.0, "torsional_stiffness": 1.0,
                "mass_per_length": 0.0, "diameter": 0.01},
        "ends": {"left": "clamped", "right": "free"},
        "loads": {"follower_density": float(beta)},
        "drag": {"law": "stokes", "fluid_density": 2000.0, "Cn": 0.1, "Ct": 0.1},
        "perturbation": {"amplitude": 1e-3},
        "numerics": {"nodes": nodes}})


def _overdamped_frequency(beta, nodes, omega_cr, beta_cr, periods=40):
    """Steady angular frequency (units EI/(zeta L^4)) of the tip's transverse motion."""
    omega_guess = omega_cr * (beta / beta_cr) ** (4 / 3)
    T = 2 * np.pi / omega_guess
    dt = T / 60
    sc = overdamped_rod(beta, nodes)
    spec = RecordSpec(every=1, shear_midspan=False, positions_at=(1.0,), closure=False)
    t0 = time.perf_counter()
    try:
        tr = simulate(sc, t_end=periods * T, dt=dt, nodes=nodes, record=spec, planar=True)
    except ConvergenceError as exc:
        return beta, None, time.perf_counter() - t0, str(exc)
    from ..analysis import dominant_frequency
    x = tr.records["positions"][:, 0, 0]
    i0 = tr.t.size // 2
    f = dominant_frequency(tr.t[i0:], x[i0:])
    amp = np.ptp(x[i0:])
    return beta, (2 * np.pi * f if f and amp > 0.05 else None), tr.runtime_s, None


def _pinned_free(quick):
    sc = load_scene(SCENES / "pinned_free.toml")
    L = sc.rod.length
    F = 4.0 * 76.1 * sc.rod.EI2 / L ** 3      # well past onset
    sc = sc.with_values(**{"loads.follower_density": F})
    spec = RecordSpec(every=5, shear_midspan=False, positions_at=(0.0, L), closure=False)
    t0 = time.perf_counter()
    failure = None
    try:
        tr = simulate(sc, t_end=40.0 if quick else 120.0, dt=0.01, nodes=32 if quick else 64,
                      record=spec, planar=True)
    except ConvergenceError as exc:
        tr, failure = exc.partial, str(exc)
    pos = tr.records["positions"]
    chord = pos[:, 1] - pos[:, 0]
    ang = np.unwrap(np.arctan2(chord[:, 0], chord[:, 2]))
    half = tr.t.size // 2
    rate = np.gradient(ang[half:], tr.t[half:])
    return {"F": F, "mean_rate": float(np.mean(rate)) if rate.size else None,
            "rate_cv": float(np.std(rate) / abs(np.mean(rate))) if rate.size else None,
            "turns": float((ang[-1] - ang[0]) / (2 * np.pi)), "runtime_s": time.perf_counter() - t0,
            "failure": failure}


def run(quick: bool, out: Path, workers: int = 2) -> dict:
    t_all = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    from ..stability import critical_load
    beta_ref, omega_ref = (float(v) for v in reference.overdamped_follower_filament())
    rows = []
    # overdamped: spectral and time domain
    sc = overdamped_rod(0.0)
    cp = critical_load(sc, "follower_density", N=24)
    rows.append(("overdamped", "spectral", cp.value, cp.frequency, cp.kind, cp.runtime_s,
                 cp.value - beta_ref))
    grids = (16, 32) if quick else (32, 64)
    td = {}
    for n in grids:
        o = find_onset(sc, "follower_density", guess=76.1, nodes=n, dt=2 * np.pi / omega_ref / 60,
                       rel_tol=2e-3, ramp_time=0.05, hold_time=0.6)
        td[n] = o
        rows.append(("overdamped", f"time domain {n} nodes", o.value, o.frequency, o.kind,
                     o.runtime_s, o.value - beta_ref))
    a, b = td[grids[0]].value, td[grids[1]].value
    rich = b + (b - a) / 3
    rows.append(("overdamped", "time domain Richardson", rich, float("nan"), "-", 0.0,
                 rich - beta_ref))
    # large-load scaling
    betas = (200.0, 400.0, 800.0) if quick else (150.0, 300.0, 600.0, 1200.0, 2400.0)
    freq = run_many(_overdamped_frequency, [(bb, 32, omega_ref, beta_ref) for bb in betas], workers)
    good = [(bb, w) for bb, w, _, _ in freq if w]
    fit = power_fit(*np.array(good).T) if len(good) >= 2 else None
    write_csv(out / "filament_scaling.csv", ["beta", "omega_zeta_L4_over_EI", "runtime_s", "failure"],
              [(bb, w, rt, fl or "") for bb, w, rt, fl in freq])
    # inertial cantilever
    inert = load_scene(SCENES / "cantilever_follower.toml")
    cpi = critical_load(inert, "follower_density")
    oi = find_onset(inert, "follower_density", guess=cpi.value, nodes=grids[-1], dt=0.01,
                    rel_tol=2e-3)
    rows.append(("inertial (Table 1, Stokes)", "spectral", cpi.value, cpi.frequency, cpi.kind,
                 cpi.runtime_s, float("nan")))
    rows.append(("inertial (Table 1, Stokes)", f"time domain {grids[-1]} nodes", oi.value,
                 oi.frequency, oi.kind, oi.runtime_s, oi.value - cpi.value))
    write_csv(out / "filaments.csv", ["filament", "method", "critical_load", "frequency_rad_s",
                                      "kind", "runtime_s", "error"], rows)
    pf = _pinned_free(quick)
    write_csv(out / "pinned_free.csv", list(pf), [list(pf.values())])
    png = None
    if fit is not None:
        from ..plots.studies import plot_scaling
        png = plot_scaling([g[0] for g in good], [g[1] for g in good], fit,
                           out / "filament_scaling.png", r"$\beta = F L^3/EI$",
                           "overdamped cantilever, frequency above onset")
    claims = [
        Claim("Fixed-free filament: single critical point beta_cr", "75.5 EI/L^3 (literature)",
              f"{rich:.3f} (Richardson {grids[0]}/{grids[1]}), kind {td[grids[-1]].kind}",
              f"{cp.value:.4f} ({cp.kind})",
              "partly", f"exact {beta_ref:.4f} (mpmath): 75.5 is 0.8 % low (the literature's "
              "model has equal normal and tangential drag and a coarser discretisation)").as_dict(),
        Claim("Fixed-free: Omega ~ |F|^(4/3) far above onset", "exponent 4/3",
              f"exponent {fit[0]:.3f} +- {fit[2]:.3f} over beta = {betas[0]:g}-{betas[-1]:g}"
              if fit else "no fit", "-",
              ("confirmed" if fit and abs(fit[0] - 4 / 3) < max(3 * fit[2], 0.05) else "partly")
              if fit else "not checked").as_dict(),
        Claim("Pinned-free rod rotates instead of beating", "a rotating spiral",
              f"mean chord rotation {pf['mean_rate']:.3f} rad/s, variation {pf['rate_cv']:.2f}, "
              f"{pf['turns']:.1f} turns" if pf["mean_rate"] is not None else str(pf["failure"]),
              "spectral module fails for pinned-free (defining-system Newton)",
              "confirmed" if pf["mean_rate"] and abs(pf["turns"]) > 1 and pf["rate_cv"] < 0.5
              else "refuted", "Table 1 rod, Stokes drag, F = 4 x 76.1 EI/L^3").as_dict(),
    ]
    outputs = [str(out / f) for f in ("filaments.csv", "filament_scaling.csv", "pinned_free.csv")]
    if png:
        outputs.append(str(png))
    return {"name": NAME, "claims": claims,
            "numbers": {"beta_ref": beta_ref, "spectral": cp.value,
                        "time_domain": {str(n): td[n].value for n in grids}, "richardson": rich,
                        "scaling": fit, "inertial_spectral": cpi.value, "inertial_td": oi.value,
                        "pinned_free": pf},
            "outputs": outputs, "runtime_s": time.perf_counter() - t_all}
