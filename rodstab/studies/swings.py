"""The swing of the rod held at both ends about its chord, as a periodic orbit of the 3D rod.

Where the swirl about the chord is unstable (`rodstab.studies.whirls`), the regime map's runs
move out of the plane periodically without a net turn.  This module converges that motion as a
cycle of the full 3D rod (`rodstab.orbit.spatial`: shooting with the turn about the chord, the
drift per period an unknown), with its multipliers on every component and an error estimate
from the same cycle at 3/4 of the nodes and 4/3 of the step; the full study also follows it
along the load (`follow_spatial_cycle`) until shooting loses it, and from there in its period
(`rodstab.orbit.period_branch`) to the fold of cycles where it ends.
"""
from __future__ import annotations

import time

import numpy as np

from ..errors import ConvergenceError
from .common import Claim, paper_scene

#: the full study follows the swing in these load steps (N/m) down and up from the map's run;
#: a load it cannot reach is approached in halved steps down to BRANCH_MIN_STEP (each failed
#: shooting costs up to a dozen Newton corrections of the 3D cycle, so the halvings are bounded)
BRANCH_STEP = 0.1
BRANCH_MIN_STEP = BRANCH_STEP / 8
BRANCH_REACH = (10.0, 18.0)
#: past the branch's last cycle down the load, the swing is followed in its period, from a first
#: step of this fraction of it, for up to this multiple of it, to the fold where it ends
FOLD_FIRST_STEP = 5e-3
FOLD_PERIOD_REACH = 2.0


def swing_case(cases: list, rows: dict) -> dict | None:
    """The map's non-planar periodic run at the lowest slack whose drift comes first (the
    swirl's slack), at its lowest such load; None when there is none."""
    for e in sorted({c["end_to_end"] for c in cases}):
        row = rows.get(e)
        if row is None or row.get("first") != "out-of-plane":
            continue
        runs = sorted((c for c in cases if c["end_to_end"] == e
                       and c["regime"] == "non-planar-periodic"
                       and c.get("_state") is not None), key=lambda c: c["F"])
        if runs:
            return runs[0]
    return None


def swing_of_case(case: dict, num: dict, follow: bool = False) -> dict:
    """The cycle a map run (classified non-planar periodic) ended on, converged on the map's
    grid from its last state, its check at 3/4 of the nodes and 4/3 of the step, and with
    ``follow`` the branch along the load."""
    from ..accuracy import REFINE
    from ..orbit.cycle import resample
    from ..orbit.period_map import PeriodMap
    from ..orbit.spatial import SpatialOrbit, _errors, _refined, converge_spatial_cycle
    t0 = time.perf_counter()
    e, F = case["end_to_end"], case["F"]
    sc = paper_scene(e, F).with_values(**{"perturbation.plane": "both"})
    nodes, dt = num.get("swing_nodes", num["nodes"]), num.get("swing_dt", num["dt"])
    out = {"rod": f"clamped-clamped (Table 1), L_ee/L = {e:g}", "end_to_end": e, "F": F,
           "run_frequency_hz": case["frequency_hz"], "run_nodes": num["nodes"],
           "run_dt": num["dt"], "nodes": nodes, "dt": dt, "failure": None}
    period0 = 1.0 / case["frequency_hz"]
    try:
        steps = int(round(period0 / dt))
        run_map = PeriodMap(sc, num["nodes"], steps, planar=False)
        x0 = run_map.start(case["_state"], period0)
        if nodes != num["nodes"]:
            x0 = resample(run_map, x0, PeriodMap(sc, nodes, steps, planar=False))
        fine = converge_spatial_cycle(sc, nodes, steps, x0, period0, from_run=True)
        coarse = _refined(sc, fine, 1.0 / REFINE, True, None)
    except ConvergenceError as exc:
        out.update(failure=f"shooting from the map's run failed: {exc}",
                   runtime_s=time.perf_counter() - t0)
        return out
    errors = _errors(fine, coarse, 1.0 / (REFINE ** 2 - 1.0), fine, coarse)
    out["orbit"] = SpatialOrbit(sc, fine, coarse, errors, {"from": "the map's run"},
                                time.perf_counter() - t0,
                                [(c.nodes, c.steps, 1.0 / c.period, c.drift)
                                 for c in (coarse, fine)])
    if follow:
        out["branch"] = _both_ways(sc, fine, F)
    out["runtime_s"] = time.perf_counter() - t0
    return out


def _both_ways(scene, cycle, F: float) -> dict:
    """The swing followed down and up the follower density from F in `BRANCH_STEP` steps, and
    from the last cycle down in its period (the load solved for, ``low_branch``) to the fold
    where it ends (``low_fold``, None when the period branch finds none)."""
    from ..orbit.spatial import follow_spatial_cycle
    lo, hi = BRANCH_REACH
    down = follow_spatial_cycle(scene, cycle, "follower_density",
                                np.arange(F - BRANCH_STEP, lo - 1e-9, -BRANCH_STEP),
                                min_step=BRANCH_MIN_STEP)
    up = follow_spatial_cycle(scene, cycle, "follower_density",
                              np.arange(F + BRANCH_STEP, hi + 1e-9, BRANCH_STEP),
                              min_step=BRANCH_MIN_STEP)
    low_branch, low_fold = _low_fold(scene, down)
    return {"down": down, "up": up, "low_branch": low_branch, "low_fold": low_fold}


def _low_fold(scene, down):
    """The swing past the last cycle of the branch down the load, followed in its period
    (`rodstab.orbit.period_branch`), and the fold of cycles where it ends: (branch, fold), the
    fold None when there is none within `FOLD_PERIOD_REACH` times the period, both None when
    the period branch fails."""
    from ..orbit.period_branch import folds, follow_period, locate_period_fold
    if not down.cycles:
        return None, None
    last = down.cycles[-1]
    at = scene.with_values(**{"loads.follower_density": down.values[-1]})
    try:
        branch = follow_period(at, last, "follower_density", FOLD_PERIOD_REACH * last.period,
                               first_step=FOLD_FIRST_STEP * last.period)
        found = folds(branch)
        return branch, (locate_period_fold(at, branch, found[-1]) if found else None)
    except ConvergenceError:
        return None, None


def swing_rows(swing: dict | None) -> tuple[list[str], list[list]]:
    """CSV rows: the cycle on the map's grid and its check; with a branch, every cycle of it."""
    from ..orbit.spatial import SpatialBranch
    cols = ["value", "period", "frequency_hz", "drift", "swing", "radius_min", "radius_max",
            "leading_modulus", "leading_re", "leading_im", "trivial_deviation", "nodes",
            "steps_per_period"]
    if not swing or swing.get("failure"):
        return cols, []
    rows = []
    for c in (swing["orbit"].coarse, swing["orbit"].fine):
        b = SpatialBranch("follower_density", [swing["F"]], [c], "reached", 0.0)
        rows.append(b.table()[1][0] + [c.nodes, c.steps])
    for part in ("down", "up"):
        b = swing.get("branch", {}).get(part)
        if b is not None:
            rows += [r + [c.nodes, c.steps] for r, c in zip(b.table()[1], b.cycles)]
    fold = swing.get("branch", {}).get("low_fold")
    if fold is not None:
        b = SpatialBranch("follower_density", [fold.value], [fold.cycle], "fold", 0.0)
        rows.append(b.table()[1][0] + [fold.cycle.nodes, fold.cycle.steps])
    return cols, rows


def swing_claims(swing: dict | None) -> list:
    """The swing against PRE 2021's flips and against the map run it came from."""
    name = "the rod held at both ends swings about its chord: a periodic orbit of the 3D rod"
    paper = ("PRE 2021 (Fatehiboroujeni, Gopinath, Goyal): swirling with periodic flips of the "
             "swirl direction")
    if swing is None:
        return [Claim(name, paper, "no non-planar periodic run in the map", "-", "not checked")]
    if swing["failure"]:
        return [Claim(name, paper, "-", swing["failure"], "not checked")]
    orbit = swing["orbit"]
    c, err = orbit.fine, orbit.errors
    m = c.multipliers
    lead, lead_err = orbit.leading()
    dev = max(abs(m.values[i] - 1.0) for i in m.trivial)
    f_orbit, f_run = 1.0 / c.period, swing["run_frequency_hz"]
    periodic = abs(c.drift) < 1e-8 and dev < 1e-6
    agrees = abs(f_run - f_orbit) <= max(2e-2 * f_orbit, 3 * err["frequency_hz"])
    verdict = "partly" if periodic and agrees else "refuted"
    branch = swing.get("branch")
    reach = ""
    if branch:
        vals = branch["down"].values[::-1] + [swing["F"]] + branch["up"].values
        lost = branch["down"].crossings() + branch["up"].crossings()
        reach = (f"; followed from {min(vals):.4g} to {max(vals):.4g} N/m, period "
                 f"{branch['down'].cycles[-1].period if branch['down'].cycles else c.period:.4g}"
                 f" s at the low end, "
                 + ("; ".join(f"a multiplier leaves the unit circle between {a:.4g} and "
                              f"{b:.4g} N/m" for a, b, _, _ in lost) if lost else
                    "no multiplier leaves the unit circle")
                 + f" (down: {branch['down'].stopped[:80]}; up: {branch['up'].stopped[:80]})"
                 + _fold_text(branch.get("low_fold")))
    return [Claim(
        f"{swing['rod']}, {swing['F']:g} N/m: {name}, reversing its turn every half period",
        paper,
        f"map run ({swing['run_nodes']} nodes, dt {swing['run_dt']:g} s): non-planar periodic "
        f"at {f_run:.4g} Hz",
        f"cycle of the 3D rod ({c.nodes} nodes, {c.steps} steps per period): period {c.period:.5g} +- {err['period']:.2g} s "
        f"({f_orbit:.5g} Hz), drift {abs(c.drift):.1e} rad per period, swing "
        f"{c.swing:.4g} +- {err['swing']:.2g} rad about the chord, mid-span "
        f"{c.radius[0]:.3g}-{c.radius[1]:.3g} m from it; symmetry multipliers 1 to {dev:.1e}; "
        f"largest other |mu| = {lead:.3g} +- {lead_err:.2g}: "
        f"{'stable' if lead + lead_err < 1 else 'unsettled' if lead - lead_err < 1 else 'unstable'}"
        + reach,
        verdict,
        "the swirl's direction reverses periodically as PRE 2021 reports, in its mildest "
        "form: the rod turns back before half a turn, with no net turn per period (not a "
        "swirl with flips after full turns); the error from the same cycle at 3/4 of the "
        "nodes and 4/3 of the step")]


def _fold_text(fold) -> str:
    """The located fold at the swing's low end, for the claim."""
    if fold is None:
        return "; no fold located past the branch's low end"
    mu = fold.critical_multiplier
    return (f"; it ends at a fold of cycles at {fold.value:.6g} N/m (period {fold.period:.5g} s, "
            f"{fold.cycle.steps} steps; |dp/dT| T / p = {fold.residual:.1e}, multiplier there "
            f"{mu.real:.4f}), located by Newton on dp/dT along the swing followed in its period")
