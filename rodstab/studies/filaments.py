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
from .common import SCENES, Claim, run_many, simulate_or_partial, where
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
    tr, failure = simulate_or_partial(sc, t_end=periods * T, dt=dt, nodes=nodes, record=spec,
                                      planar=True)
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
    tr, failure = simulate_or_partial(sc, t_end=t_end, dt=dt, nodes=nodes, record=spec,
                                      planar=True)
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


#: the literature's critical load of the fixed-free filament that the paper quotes, to its
#: three figures (a discrete bead model)
PAPER_BETA_CR = 75.5


def _overdamped_onset(quick: bool) -> dict:
    """beta_cr of the overdamped fixed-free filament: mpmath, the spectral module, and the time
    domain on two grids with their Richardson value."""
    from ..stability import critical_load
    beta_ref, omega_ref = (float(v) for v in reference.overdamped_follower_filament())
    sc = overdamped_rod(0.0)
    cp = critical_load(sc, "follower_density", N=24)
    grids = (16, 32) if quick else (32, 64)
    td = {n: find_onset(sc, "follower_density", guess=76.1, nodes=n,
                        dt=2 * np.pi / omega_ref / 60, rel_tol=2e-3, ramp_time=0.05,
                        hold_time=0.6) for n in grids}
    a, b = td[grids[0]].value, td[grids[1]].value
    return {"beta_ref": beta_ref, "omega_ref": omega_ref, "spectral": cp, "grids": grids,
            "td": td, "richardson": b + (b - a) / 3}


def _inertial_onset(nodes: int) -> dict:
    """The Table 1 cantilever with Stokes drag: spectral onset and time-domain onset."""
    from ..stability import critical_load
    inert = load_scene(SCENES / "cantilever_follower.toml")
    cp = critical_load(inert, "follower_density")
    o = find_onset(inert, "follower_density", guess=cp.value, nodes=nodes, dt=0.01, rel_tol=2e-3)
    return {"spectral": cp, "time_domain": o, "nodes": nodes}


def compute(quick: bool, workers: int = 2) -> dict:
    """Every number of the study (no files)."""
    t_all = time.perf_counter()
    od = _overdamped_onset(quick)
    betas = (200.0, 400.0, 800.0) if quick else (150.0, 300.0, 600.0, 1200.0, 2400.0)
    freq = run_many(_overdamped_frequency, [(bb, 32, od["omega_ref"], od["beta_ref"])
                                            for bb in betas], workers)
    good = [(bb, w) for bb, w, _, _ in freq if w]
    fit = power_fit(*np.array(good).T) if len(good) >= 2 else None
    inertial = _inertial_onset(od["grids"][-1])
    t_pf = time.perf_counter()
    pf_rows, pf_fit = _pinned_free(quick, workers)
    from ..stability import critical_load
    # the spectral onset of the pinned-free rod's steady rotation (a drift: the turn about
    # the pin is a symmetry)
    drift = critical_load(overdamped_rod(1.0).with_values(**{"ends.left": "pinned"}),
                          "follower_density")
    return {"quick": quick, "overdamped": od, "betas": betas, "frequencies": freq,
            "scaling_points": good, "scaling": fit, "inertial": inertial,
            "pinned_free": pf_rows, "pinned_free_fit": pf_fit, "pinned_free_drift": drift,
            "pinned_free_runtime_s": time.perf_counter() - t_pf,
            "runtime_s": time.perf_counter() - t_all}


def _onset_rows(r: dict) -> list[tuple]:
    od, inert = r["overdamped"], r["inertial"]
    cp, ref = od["spectral"], od["beta_ref"]
    rows = [("overdamped", "spectral", cp.value, cp.frequency, cp.kind, cp.runtime_s,
             cp.value - ref)]
    rows += [("overdamped", f"time domain {n} nodes", o.value, o.frequency, o.kind, o.runtime_s,
              o.value - ref) for n, o in od["td"].items()]
    rows.append(("overdamped", "time domain Richardson", od["richardson"], float("nan"), "-",
                 0.0, od["richardson"] - ref))
    ci, oi = inert["spectral"], inert["time_domain"]
    rows.append(("inertial (Table 1, Stokes)", "spectral", ci.value, ci.frequency, ci.kind,
                 ci.runtime_s, float("nan")))
    rows.append(("inertial (Table 1, Stokes)", f"time domain {inert['nodes']} nodes", oi.value,
                 oi.frequency, oi.kind, oi.runtime_s, oi.value - ci.value))
    return rows


def _describe(row: dict) -> str:
    if row["rate"] is None:
        return f"beta {row['beta']:g}: {row['state']}"
    unit = "rad/s" if row["rod"] != "overdamped unit" else "rad"
    return (f"beta {row['beta']:g}: {row['state']}, {row['rate']:.4g} {unit}, "
            f"cv {row['rate_cv']:.1e}, {abs(row['turns']):.1f} turns")


def _pinned_free_claim(r: dict) -> dict:
    rows, pf_fit, quick = r["pinned_free"], r["pinned_free_fit"], r["quick"]
    od = where(rows, rod="overdamped unit")
    ti = [row for row in rows if row["rod"] != "overdamped unit"]
    above = [row for row in od if row["beta"] >= 50]
    rot_all = above and all(row["state"] == "rotating" for row in above)
    ti_ok = [row for row in ti if row["failure"] is None]
    drift = r["pinned_free_drift"]
    return Claim(
        "Pinned-free rod rotates (a rotating spiral) instead of beating", "a rotating spiral",
        "overdamped unit rod (rates in rad per zeta L^4/EI): " + "; ".join(map(_describe, od))
        + (f"; |rate| ~ beta^{pf_fit[0]:.3f}+-{pf_fit[2]:.3f} over beta >= 100" if pf_fit else "")
        + ". Table 1 rod (Stokes): " + "; ".join(map(_describe, ti)),
        f"onset of steady rotation (kind {drift.kind}) at beta = {drift.value:.6g} +- "
        f"{drift.error_estimate:.1e}",
        "confirmed" if rot_all and any(row["state"] == "rotating" for row in ti_ok) else
        ("partly" if rot_all else "refuted"),
        f"chord pin -> free end, unwrapped; rate = least-squares slope over the second half, "
        f"cv = std(dphi/dt)/|rate|; rotating = >= 1 turn, cv < 0.05, chord length constant to "
        f"2 %; {od[0]['nodes']} nodes, dt = T/80 (overdamped, 40 periods), dt 0.01 s "
        f"(Table 1 rod, {40 if quick else 120} s runs)"
        + "".join(f"; the beta = {row['beta']:g} Table 1 run stops at t = {row['t_end']:.2f} s "
                  "at self-contact: the spiral winds onto itself (the model has no contact "
                  "forces)" for row in ti if row["failure"] and "self-contact" in row["failure"])
    ).as_dict()


def claims(r: dict) -> list[dict]:
    """The paper's claims against the numbers of `compute`; every verdict computed from them."""
    od, fit, pf_fit = r["overdamped"], r["scaling"], r["pinned_free_fit"]
    ref, grids, cp = od["beta_ref"], od["grids"], od["spectral"]
    single = cp.kind == "hopf" and od["td"][grids[-1]].kind == "hopf"
    # the quoted value to its three figures, against the exact one
    matches = abs(PAPER_BETA_CR - ref) <= 0.05
    betas = r["betas"]
    return [
        Claim("Fixed-free filament: single critical point beta_cr",
              f"{PAPER_BETA_CR} EI/L^3 (literature)",
              f"{od['richardson']:.3f} (Richardson {grids[0]}/{grids[1]}), kind "
              f"{od['td'][grids[-1]].kind}", f"{cp.value:.4f} ({cp.kind})",
              "confirmed" if single and matches else "partly" if single else "refuted",
              f"exact {ref:.4f} (mpmath): {PAPER_BETA_CR} is "
              f"{100 * abs(PAPER_BETA_CR / ref - 1):.1f} % low (the literature's model has equal "
              "normal and tangential drag and a coarser discretisation)").as_dict(),
        Claim("Fixed-free: Omega ~ |F|^(4/3) far above onset", "exponent 4/3",
              f"exponent {fit[0]:.3f} +- {fit[2]:.3f} over beta = {betas[0]:g}-{betas[-1]:g}"
              if fit else "no fit", "-",
              ("confirmed" if fit and abs(fit[0] - 4 / 3) < max(3 * fit[2], 0.05) else "partly")
              if fit else "not checked",
              (f"the pinned-free rod's rotation rate does follow it: |rate| ~ beta^"
               f"{pf_fit[0]:.3f}+-{pf_fit[2]:.3f} (overdamped, beta >= 100)" if pf_fit else "")
              ).as_dict(),
        _pinned_free_claim(r),
    ]


def write(r: dict, out: Path) -> list[str]:
    """The study's tables: filaments.csv, filament_scaling.csv, pinned_free.csv."""
    pf = r["pinned_free"]
    keys = list(pf[0])
    paths = [
        write_csv(out / "filaments.csv", ["filament", "method", "critical_load",
                                          "frequency_rad_s", "kind", "runtime_s", "error"],
                  _onset_rows(r)),
        write_csv(out / "filament_scaling.csv",
                  ["beta", "omega_zeta_L4_over_EI", "runtime_s", "failure"],
                  [(bb, w, rt, fl or "") for bb, w, rt, fl in r["frequencies"]]),
        write_csv(out / "pinned_free.csv", keys,
                  [[row[k] if row[k] is not None else "" for k in keys] for row in pf])]
    return [str(p) for p in paths]


def plot(r: dict, out: Path) -> list[str]:
    """The scaling figures: the fixed-free frequency and the pinned-free rotation rate."""
    from ..plots.studies import plot_scaling
    outputs = []
    good, fit = r["scaling_points"], r["scaling"]
    if fit is not None:
        outputs.append(str(plot_scaling([g[0] for g in good], [g[1] for g in good], fit,
                                        out / "filament_scaling.png", r"$\beta = F L^3/EI$",
                                        "overdamped cantilever, frequency above onset")))
    rot = [(row["beta"], abs(row["rate"])) for row in where(r["pinned_free"], rod="overdamped unit")
           if row["state"] == "rotating"]
    if len(rot) >= 2:
        outputs.append(str(plot_scaling([b for b, _ in rot], [w for _, w in rot],
                                        r["pinned_free_fit"], out / "pinned_free_rate.png",
                                        r"$\beta = F L^3/EI$",
                                        "overdamped pinned-free rod, chord rotation rate")))
    return outputs


def run(quick: bool, out: Path, workers: int = 2) -> dict:
    t_all = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    r = compute(quick, workers)
    od, inert = r["overdamped"], r["inertial"]
    return {"name": NAME, "claims": claims(r),
            "numbers": {"beta_ref": od["beta_ref"], "spectral": od["spectral"].value,
                        "time_domain": {str(n): o.value for n, o in od["td"].items()},
                        "richardson": od["richardson"], "scaling": r["scaling"],
                        "inertial_spectral": inert["spectral"].value,
                        "inertial_td": inert["time_domain"].value,
                        "pinned_free": r["pinned_free"],
                        "pinned_free_rate_fit": r["pinned_free_fit"],
                        "pinned_free_drift": r["pinned_free_drift"].value,
                        "pinned_free_runtime_s": r["pinned_free_runtime_s"]},
            "outputs": write(r, out) + plot(r, out), "runtime_s": time.perf_counter() - t_all}
