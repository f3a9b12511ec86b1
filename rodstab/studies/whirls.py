"""Whirls as steady states of the turning frame (part of the `regimes3d` study): the overdamped
clamped-free filaments' (beside `rodstab.studies.filaments3d`) and the swirl about the chord of
the Table 1 rod held at both ends, past its out-of-plane drift.

From the last state of each overdamped clamped-free filament's 3D run, the whirl is converged
by Chebyshev collocation (`rodstab.stability.whirl`) and followed in the load up to `TOP`
times the onset, with its Floquet exponents (the Chebyshev pencil in the turning frame).  The
branch gives the whirl's rate law far above onset, to be set against the scaling of a bending
boundary layer at the loaded end: a tip force P makes the length (EI/P)^(1/2) and the rate
EI / (zeta l^4), so P^2; a distributed load q makes (EI/q)^(1/3), so q^(4/3).  The first load
at which the whirl's leading exponent crosses zero is located by the secant method.  The swirl
of the rod held at both ends starts from the regime map's whirling run at each slack and is
followed down to the drift load, where it is born, and up past the map's loads.
"""
from __future__ import annotations

import time

import numpy as np

from ..errors import ConvergenceError
from .common import Claim

#: top of each whirl branch (multiples of the onset load), points on it, and the rate law the
#: boundary layer predicts far above onset
TOP = {"tip_follower": 60.0, "follower_density": 200.0}
POINTS = 30
LAW = {"tip_follower": 2.0, "follower_density": 4.0 / 3.0}
LAW_TEXT = {"tip_follower": "P^2 (tip)", "follower_density": "q^(4/3) (distributed)"}
LAW_SOURCE = {"tip_follower": "dimensional analysis of the tip boundary layer",
              "follower_density": "the 4/3 law of active filaments under distributed follower "
                                  "forces (the paper's |F|^(4/3) for the fixed-free filament)"}
#: the fit of the rate law starts at this fraction of the top load; the largest deviation of
#: its exponent from the law for a confirmed claim
FIT_FROM, LAW_TOL = 0.3, 0.01


def whirl_of_run(run: dict, crit: dict) -> dict | None:
    """The whirl an overdamped clamped-free filament's run ended on, its branch in the load
    and where it loses stability; None for other rods or runs without a final state."""
    from ..stability.whirl import whirl_branch
    from .filaments3d import filament
    if not run["rod"].startswith("clamped-free, overdamped") or run.get("_state") is None:
        return None
    t0 = time.perf_counter()
    sc, param = filament(run["rod"])
    sc = sc.with_values(**{f"loads.{param}": run["load"]})
    out = {"rod": run["rod"], "param": param, "onset": crit["value"],
           "hopf_rad_s": crit["frequency"], "start_multiple": run["multiple"],
           "run_rotation_rad_s": (2 * np.pi * run["rotation_hz"]
                                  if run["rotation_hz"] is not None else None),
           "run_motion": run["motion"]}
    start = _start(sc, run["_state"], out, t0)
    if start is None:
        return out
    mults = np.geomspace(run["multiple"], TOP[param], POINTS)
    branch = [start] + whirl_branch(sc, param, crit["value"] * mults[1:], start)
    rows = branch_rows(sc, param, crit["value"] * mults, branch, crit["value"],
                       hopf=crit["frequency"])
    loss, regain = crossings(sc, param, branch, rows, crit["value"])
    out.update(failure=None, rows=rows, loss=loss, regain=regain,
               start_omega_rad_s=start.omega, start_growth=rows[0]["growth"],
               end_exponent=top_exponent(rows), law=LAW[param],
               runtime_s=time.perf_counter() - t0)
    return out


def branch_rows(scene, param: str, loads, branch: list, unit: float, *, hopf=None,
                radius_at=None) -> list:
    """One row per whirl of a branch: its load (and over ``unit``), rate (over ``hopf`` when
    given), the distance from the axis of the far end (or of the point at ``radius_at``), and
    its leading Floquet exponent."""
    from ..stability.whirl import leading_exponent
    rows = []
    for F, w in zip(loads, branch):
        lam = leading_exponent(scene.with_values(**{f"loads.{param}": float(F)}), w)
        radius = (w.tip_radius if radius_at is None else float(np.hypot(
            *w.shape.at(np.array([radius_at]))["positions"][0, :2])))
        rows.append({"multiple": float(F / unit), "load": float(F),
                     "omega_rad_s": w.omega, "omega_error": w.omega_error,
                     "omega_over_hopf": None if hopf is None else abs(w.omega) / hopf,
                     "tip_radius": radius, "growth": lam.real,
                     "growth_frequency": abs(lam.imag), "stable": bool(lam.real < 0.0),
                     "degree": w.degrees[-1]})
    return rows


def crossings(scene, param: str, branch: list, rows: list, unit: float):
    """(loss, regain) along a whirl branch: the first load where its leading exponent crosses
    into the right half-plane and the next where it comes back, each located by
    `rodstab.stability.whirl.stability_loss` (None where there is none); ``unit`` is the load
    the ``multiple`` is given in."""
    from ..stability.whirl import stability_loss
    k = next((i for i in range(1, len(rows)) if rows[i - 1]["stable"] and not rows[i]["stable"]),
             None)
    if k is None:
        return None, None
    F, w, lam = stability_loss(scene, param, branch[k - 1], branch[k], rows[k - 1]["load"],
                               rows[k]["load"])
    loss = {"load": float(F), "multiple": float(F / unit), "omega_rad_s": w.omega,
            "exponent_frequency": abs(lam.imag), "tip_radius": w.tip_radius}
    j = next((i for i in range(k + 1, len(rows)) if rows[i]["stable"]), None)
    if j is None:
        return loss, None
    # stable again: the same secant with the ends' roles swapped
    F, w, lam = stability_loss(scene, param, branch[j], branch[j - 1], rows[j]["load"],
                               rows[j - 1]["load"])
    return loss, {"load": float(F), "multiple": float(F / unit), "omega_rad_s": w.omega,
                  "exponent_frequency": abs(lam.imag)}


def _start(scene, state, out: dict, t0: float):
    """The whirl near a run's last state, or None with ``out`` filled in as a failure."""
    from ..stability.whirl import whirl, whirl_from_run
    try:
        return whirl(scene, *whirl_from_run(scene, state))
    except ConvergenceError as exc:
        out.update(failure=f"no whirl near the run's last state: {exc}", rows=[], loss=None,
                   regain=None, runtime_s=time.perf_counter() - t0)
        return None


def top_exponent(rows: list) -> float:
    """The exponent of the rate's power law over the branch's last half-decade of load
    (least squares in log-log: the local exponent wanders by +-0.1 about the trend as the
    boundary layer's shape changes)."""
    m = np.array([r["multiple"] for r in rows])
    om = np.abs([r["omega_rad_s"] for r in rows])
    top = m >= FIT_FROM * m[-1]
    return float(np.polyfit(np.log(m[top]), np.log(om[top]), 1)[0])


def whirl_rows(whirls: list) -> tuple[list, list]:
    """Columns and rows of ``regimes3d_whirls.csv`` (filaments: the load over the onset and
    the free end's distance from the axis over L; swirls of the rod held at both ends: over
    the drift load, and the mid-span's distance in m)."""
    cols = ["rod", "multiple_of_onset_or_drift", "load", "omega_rad_s", "omega_error",
            "omega_over_hopf", "radius", "leading_growth_per_s",
            "leading_growth_frequency_rad_s", "stable", "degree"]
    rows = [(w["rod"], r["multiple"], r["load"], r["omega_rad_s"], r["omega_error"],
             "" if r["omega_over_hopf"] is None else r["omega_over_hopf"], r["tip_radius"],
             r["growth"], r["growth_frequency"], r["stable"], r["degree"])
            for w in whirls for r in w["rows"]]
    return cols, rows


def whirl_claims(whirls: list) -> list:
    """The rate law of each whirl branch against the boundary layer's, and where the whirl
    loses stability."""
    out = []
    for w in whirls:
        if w["failure"]:
            out.append(Claim(f"{w['rod']}: the whirl far above onset", "-", w["failure"], "-",
                             "not checked", ""))
            continue
        law = LAW_TEXT[w["param"]]
        dev = abs(w["end_exponent"] - w["law"])
        top = w["rows"][-1]
        loss = w["loss"]
        out.append(Claim(
            f"{w['rod']}: the whirl's rate grows as {law} far above onset (the bending "
            f"boundary layer at the loaded end)",
            LAW_SOURCE[w["param"]],
            (f"3D run at {w['start_multiple']:g} x onset: {w['run_motion']}"
             + (f", turning at {abs(w['run_rotation_rad_s']):.6g} rad/s"
                if w["run_rotation_rad_s"] else "")),
            f"whirl at {w['start_multiple']:g} x onset: {abs(w['start_omega_rad_s']):.8g} "
            f"rad/s; exponent {w['end_exponent']:.4f} from {FIT_FROM * top['multiple']:.0f} to "
            f"{top['multiple']:.0f} x onset (there {top['omega_over_hopf']:.1f} x the Hopf "
            f"frequency), law {w['law']:.4f}"
            + (f"; loses stability at {loss['multiple']:.6g} x onset ({loss['load']:.6g}, a "
               f"complex pair at {loss['exponent_frequency']:.5g} rad/s in the turning frame)"
               if loss else "; stable over the whole branch"),
            "confirmed" if dev < LAW_TOL else "refuted",
            f"Chebyshev collocation of the whirl in the turning frame, degrees to rtol 1e-10; "
            f"{len(w['rows'])} loads from {w['start_multiple']:g} to {top['multiple']:.0f} x "
            f"onset"))
    return out


#: a swirl branch runs from just above the drift load (this multiple of it) to this multiple of
#: the map's top load, in this many points each way
SWIRL_FROM, SWIRL_TOP, SWIRL_POINTS = 1.01, 1.5, 11


def swirl_of_case(case: dict, drift_load: float, top_load: float) -> dict | None:
    """The swirl about the chord of the Table 1 rod held at both ends: the whirl the map's
    run ``case`` (classified whirling) ended on, converged, followed in the follower density
    from just above the out-of-plane drift at ``drift_load`` (where it is born) to
    `SWIRL_TOP` x ``top_load``, with its exponents and where it loses stability."""
    from ..stability.whirl import whirl_branch
    from .common import paper_scene
    if case.get("_state") is None or case["regime"] != "whirling":
        return None
    t0 = time.perf_counter()
    e, F0 = case["end_to_end"], case["F"]
    sc = paper_scene(e, F0)
    out = {"rod": f"clamped-clamped (Table 1), L_ee/L = {e:g}", "param": "follower_density",
           "end_to_end": e, "drift_load": drift_load, "start_load": F0,
           "run_rotation_rad_s": 2 * np.pi * case["rotation_hz"]}
    start = _start(sc, case["_state"], out, t0)
    if start is None:
        return out
    loads_down = np.linspace(F0, SWIRL_FROM * drift_load, SWIRL_POINTS)[1:]
    loads_up = np.linspace(F0, SWIRL_TOP * top_load, SWIRL_POINTS)[1:]
    down = whirl_branch(sc, "follower_density", loads_down, start)
    up = whirl_branch(sc, "follower_density", loads_up, start)
    loads = np.r_[loads_down[:len(down)][::-1], F0, loads_up[:len(up)]]
    branch = down[::-1] + [start] + up
    rows = branch_rows(sc, "follower_density", loads, branch, drift_load,
                       radius_at=0.5 * sc.rod.length)
    loss, regain = crossings(sc, "follower_density", branch, rows, drift_load)
    out.update(failure=None, rows=rows, loss=loss, regain=regain, start_omega_rad_s=start.omega,
               start_growth=next(r["growth"] for r in rows if r["load"] == F0),
               runtime_s=time.perf_counter() - t0)
    return out


def swirl_claims(swirls: list, cases: list) -> list:
    """Each swirl branch against the map's runs at its slack: between the drift and the loss
    of stability the runs whirl (a rigid turn about the chord); between the loss and where the
    swirl is stable again they do not."""
    out = []
    for s in swirls:
        if s["failure"]:
            out.append(Claim(f"{s['rod']}: the swirl about the chord", "-", s["failure"], "-",
                             "not checked", ""))
            continue
        loss, regain = s["loss"], s["regain"]
        top = loss["load"] if loss else float("inf")
        back = regain["load"] if regain else float("inf")
        runs = [c for c in cases if c["end_to_end"] == s["end_to_end"]]
        inside = [c for c in runs if s["drift_load"] < c["F"] < top]
        above = [c for c in runs if top < c["F"] < back]
        ok = (all(c["regime"] == "whirling" for c in inside)
              and all(c["regime"] != "whirling" for c in above) and bool(inside))
        start = next(r for r in s["rows"] if r["load"] == s["start_load"])
        out.append(Claim(
            f"{s['rod']}: past the out-of-plane drift the rod swirls about its chord, a whirl "
            f"steady in the turning frame, stable up to a loss of stability",
            "PRE 2021 (Fatehiboroujeni, Gopinath, Goyal): swirling of clamped-clamped rods",
            "; ".join(f"{c['F']:g} N/m: {c['regime']}"
                      + (f" at {2 * np.pi * abs(c['rotation_hz']):.4g} rad/s"
                         if c["regime"] == "whirling" else "") for c in runs),
            f"swirl born at the drift {s['drift_load']:.6g} N/m; at {s['start_load']:g} N/m "
            f"{abs(s['start_omega_rad_s']):.6g} rad/s, leading exponent "
            f"{start['growth']:+.4g} 1/s; "
            + (f"loses stability at {loss['load']:.6g} N/m ({abs(loss['omega_rad_s']):.5g} "
               f"rad/s; a complex pair at {loss['exponent_frequency']:.4g} rad/s in the "
               f"turning frame)" if loss else "stable over the branch")
            + (f", stable again from {regain['load']:.6g} N/m" if regain else ""),
            "confirmed" if ok else "refuted",
            f"Chebyshev whirl in the turning frame (rtol 1e-10 in the degree) from the map's "
            f"run at {s['start_load']:g} N/m, {len(s['rows'])} loads from "
            f"{s['rows'][0]['load']:.4g} to {s['rows'][-1]['load']:.4g} N/m; the map's runs "
            f"classify the motion"))
    return out
