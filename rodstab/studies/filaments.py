"""Study 6, fixed-free and pinned-free filaments (the paper's discussion, after its ref. on
active filaments): a cantilever under a uniform compressive follower load.

Physics and scalings: beta = F L^3/EI.  Overdamped (no inertia, Stokes drag zeta on the normal
velocity): time in zeta L^4/EI; the straight state loses stability by a Hopf bifurcation at
beta_cr = 76.10 (mpmath, `rodstab.reference.overdamped_follower_filament`; the paper quotes 75.5
from the literature), and far above it the frequency is quoted to grow as |F|^(4/3).  Here a unit
rod (L = EI = 1, zeta = 1) is used.  Inertial: the Table 1 rod clamped-free with Stokes drag
(scene ``cantilever_follower``), Hopf onset from both solvers.  Pinned-free: the
overdamped unit rod over beta and the Table 1 rod (scene ``pinned_free``); the chord from the pin
to the free end is followed (`chord_rotation`): its unwrapped angle gives the mean rotation rate
over the second half of the run and its steadiness, and the state (rotating, beating, static).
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
from ..files import write_csv
from .common import SCENES, Claim, run_many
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


def chord_rotation(t: np.ndarray, pin: np.ndarray, tip: np.ndarray) -> dict:
    """Rotation measure of a pinned-free rod from its chord (pin to free end).

    The chord angle phi(t) = atan2(c1, c3) in the (e1, e3) plane is unwrapped; over the second
    half of the record: ``rate`` is the mean angular velocity (slope of a least-squares line
    phi = rate t + c, rad/s), ``rate_cv`` the standard deviation of dphi/dt over |rate|,
    ``turns`` the turns made in the second half, ``swing`` the peak-to-peak of phi about the
    line (rad), ``chord_variation`` the peak-to-peak of |chord| over its mean.  ``state`` is
    ``"rotating"`` (>= 1 turn, rate_cv < 0.05 and chord_variation < 0.02: a rigid shape turning
    steadily about the pin, the spiral), ``"static"`` (swing and rate below 1e-4),
    ``"beating"`` (less than half a turn, swing > 1e-2) or ``"irregular"``.
    """
    c = np.asarray(tip) - np.asarray(pin)
    phi = np.unwrap(np.arctan2(c[:, 0], c[:, 2]))
    h = t.size // 2
    tt, pp = t[h:], phi[h:]
    if tt.size < 4:
        return {"rate": None, "rate_cv": None, "turns": None, "swing": None,
                "chord_variation": None, "state": "too short"}
    A = np.stack([tt, np.ones_like(tt)], 1)
    (rate, c0), *_ = np.linalg.lstsq(A, pp, rcond=None)
    d = np.gradient(pp, tt)
    swing = float(np.ptp(pp - A @ np.array([rate, c0])))
    turns = float((pp[-1] - pp[0]) / (2 * np.pi))
    ln = np.linalg.norm(c[h:], axis=1)
    cv = float(np.std(d) / abs(rate)) if abs(rate) > 0 else float("inf")
    chord_var = float(np.ptp(ln) / np.mean(ln))
    if abs(turns) >= 1 and cv < 0.05 and chord_var < 0.02:
        state = "rotating"
    elif swing < 1e-4 and abs(rate) * (tt[-1] - tt[0]) < 1e-4:
        state = "static"
    elif abs(turns) < 0.5 and swing > 1e-2:
        state = "beating"
    else:
        state = "irregular"
    return {"rate": float(rate), "rate_cv": cv, "turns": turns, "swing": swing,
            "chord_variation": chord_var, "state": state}


def _pinned_overdamped(beta: float, nodes: int, periods: float = 40.0):
    """Unit overdamped pinned-free rod at beta: chord rotation measure, run time."""
    # rate guess from a 32-node run (rate ~ 61 (beta/100)^(4/3) EI/(zeta L^4)) sets the step
    omega = 61.0 * (max(beta, 40.0) / 100.0) ** (4 / 3)
    T = 2 * np.pi / omega
    dt = T / 80
    sc = overdamped_rod(beta, nodes).with_values(**{"ends.left": "pinned"})
    spec = RecordSpec(every=1, shear_midspan=False, positions_at=(0.0, 1.0), closure=False)
    t0 = time.perf_counter()
    failure = None
    try:
        tr = simulate(sc, t_end=periods * T, dt=dt, nodes=nodes, record=spec, planar=True)
    except ConvergenceError as exc:
        tr, failure = exc.partial, str(exc)
    pos = tr.records["positions"]
    m = chord_rotation(tr.t, pos[:, 0], pos[:, 1])
    return {"rod": "overdamped unit", "beta": beta, "F": beta, "nodes": nodes, "dt": dt,
            "t_end": float(tr.t[-1]), **m, "runtime_s": time.perf_counter() - t0,
            "failure": failure}


def _pinned_inertial(beta: float, nodes: int, t_end: float, dt: float = 0.01):
    """Table 1 rod pinned-free, Stokes drag, F = beta EI/L^3: chord rotation measure."""
    sc = load_scene(SCENES / "pinned_free.toml")
    L = sc.rod.length
    F = beta * sc.rod.EI2 / L ** 3
    sc = sc.with_values(**{"loads.follower_density": F})
    spec = RecordSpec(every=5, shear_midspan=False, positions_at=(0.0, L), closure=False)
    t0 = time.perf_counter()
    failure = None
    try:
        tr = simulate(sc, t_end=t_end, dt=dt, nodes=nodes, record=spec, planar=True)
    except ConvergenceError as exc:
        tr, failure = exc.partial, str(exc)
    pos = tr.records["positions"]
    m = chord_rotation(tr.t, pos[:, 0], pos[:, 1])
    if failure:
        m["state"] = "stopped (" + ("self-contact" if "self-contact" in failure else "failed") + ")"
    return {"rod": "Table 1, Stokes", "beta": beta, "F": F, "nodes": nodes, "dt": dt,
            "t_end": float(tr.t[-1]), **m, "runtime_s": time.perf_counter() - t0,
            "failure": failure}


def _pinned_free(quick, workers: int = 2):
    """Pinned-free rods: overdamped unit rod over beta, and the Table 1 rod (inertial)."""
    od = (25.0, 50.0, 100.0, 200.0, 400.0) if quick else \
        (25.0, 35.0, 50.0, 70.0, 100.0, 200.0, 400.0, 800.0, 1600.0)
    n = 32 if quick else 64
    rows = run_many(_pinned_overdamped, [(b, n) for b in od], workers)
    inert = (50.0, 100.0, 304.4) if quick else (50.0, 100.0, 200.0, 304.4)
    rows += run_many(_pinned_inertial, [(b, n, 40.0 if quick else 120.0) for b in inert],
                     workers)
    big = [(r["beta"], abs(r["rate"])) for r in rows if r["rod"] == "overdamped unit"
           and r["state"] == "rotating" and r["beta"] >= 100]
    fit = power_fit(*np.array(big).T) if len(big) >= 2 else None
    return rows, fit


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
    t_pf = time.perf_counter()
    pf_rows, pf_fit = _pinned_free(quick, workers)
    t_pf = time.perf_counter() - t_pf
    pf_keys = list(pf_rows[0])
    write_csv(out / "pinned_free.csv", pf_keys, [[r[k] if r[k] is not None else "" for k in pf_keys]
                                                 for r in pf_rows])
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
              if fit else "not checked",
              (f"the pinned-free rod's rotation rate does follow it: |rate| ~ beta^"
               f"{pf_fit[0]:.3f}+-{pf_fit[2]:.3f} (overdamped, beta >= 100)" if pf_fit else "")
              ).as_dict(),
    ]
    od = [r for r in pf_rows if r["rod"] == "overdamped unit"]
    ti = [r for r in pf_rows if r["rod"] != "overdamped unit"]
    above = [r for r in od if r["beta"] >= 50]
    rot_all = above and all(r["state"] == "rotating" for r in above)
    ti_ok = [r for r in ti if r["failure"] is None]

    def desc(r):
        if r["rate"] is None:
            return f"beta {r['beta']:g}: {r['state']}"
        unit = "rad/s" if r["rod"] != "overdamped unit" else "rad"
        return (f"beta {r['beta']:g}: {r['state']}, {r['rate']:.4g} {unit}, cv {r['rate_cv']:.1e}, "
                f"{abs(r['turns']):.1f} turns")
    claims.append(Claim(
        "Pinned-free rod rotates (a rotating spiral) instead of beating", "a rotating spiral",
        "overdamped unit rod (rates in rad per zeta L^4/EI): " + "; ".join(desc(r) for r in od)
        + (f"; |rate| ~ beta^{pf_fit[0]:.3f}+-{pf_fit[2]:.3f} over beta >= 100" if pf_fit else "")
        + ". Table 1 rod (Stokes): " + "; ".join(desc(r) for r in ti),
        "spectral module fails for pinned-free (defining-system Newton)",
        "confirmed" if rot_all and any(r["state"] == "rotating" for r in ti_ok) else
        ("partly" if rot_all else "refuted"),
        f"chord pin -> free end, unwrapped; rate = least-squares slope over the second half, "
        f"cv = std(dphi/dt)/|rate|; rotating = >= 1 turn, cv < 0.05, chord length constant to "
        f"2 %; {od[0]['nodes']} nodes, dt = T/80 (overdamped, 40 periods), dt 0.01 s "
        f"(Table 1 rod, {40 if quick else 120} s runs)"
        + "".join(f"; the beta = {r['beta']:g} Table 1 run stops at t = {r['t_end']:.2f} s at "
                  "self-contact: the spiral winds onto itself (the model has no contact forces)"
                  for r in ti if r["failure"] and "self-contact" in r["failure"])).as_dict())
    outputs = [str(out / f) for f in ("filaments.csv", "filament_scaling.csv", "pinned_free.csv")]
    if png:
        outputs.append(str(png))
    rot = [(r["beta"], abs(r["rate"])) for r in od if r["state"] == "rotating"]
    if len(rot) >= 2:
        from ..plots.studies import plot_scaling
        outputs.append(str(plot_scaling([b for b, _ in rot], [w for _, w in rot], pf_fit,
                                        out / "pinned_free_rate.png", r"$\beta = F L^3/EI$",
                                        "overdamped pinned-free rod, chord rotation rate")))
    return {"name": NAME, "claims": claims,
            "numbers": {"beta_ref": beta_ref, "spectral": cp.value,
                        "time_domain": {str(n): td[n].value for n in grids}, "richardson": rich,
                        "scaling": fit, "inertial_spectral": cpi.value, "inertial_td": oi.value,
                        "pinned_free": pf_rows, "pinned_free_rate_fit": pf_fit,
                        "pinned_free_runtime_s": t_pf},
            "outputs": outputs, "runtime_s": time.perf_counter() - t_all}
