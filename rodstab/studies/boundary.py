"""Study 2, the critical load F_cr against the slack L_ee/L (paper Fig. 2), Stokes and Morrison.

Physics: the Table 1 rod, clamped at both ends and pre-buckled to L_ee < L, under a uniform
compressive follower load F (N/m).  The spectral module finds that the buckled equilibrium's
first loss of stability is a fold of the static branch (a real eigenvalue through zero), so F_cr
does not depend on the drag law at all (drag vanishes at rest); past it the rod jumps into
large-amplitude beating.  Scalings: F in N/m (EI/L^3 = 0.0571 N/m for this rod).

Curves: `rodstab.stability.stability_boundary` (Chebyshev).  Points: `rodstab.onset.find_onset`
(time runs only) on two grids and their Richardson extrapolation (the box scheme is second order;
the single-grid error of the fold is 1.6 % at 32 nodes, 0.4 % at 64, 0.1 % at 128), with the
bracket of the finer grid.  Hysteresis: from a beating state the load is lowered in steps of
3 % of the onset and the beating is seen to persist below the fold (bistable window).
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..onset import find_onset
from ..onset.detect import sweep_down
from ..files import write_csv
from .common import Claim, paper_scene, run_many, where

NAME = "boundary"
#: Chebyshev degree of the spectral curves (converged to 1e-12, docs/studies.md)
SPECTRAL_N = 40


def _onset_case(end_to_end, drag, nodes, guess, rel_tol):
    sc = paper_scene(end_to_end, 0.0, drag)
    o = find_onset(sc, "follower_density", guess=guess, nodes=nodes, dt=0.01, rel_tol=rel_tol)
    return {"end_to_end": end_to_end, "drag": drag, "nodes": nodes, "value": o.value,
            "lo": o.bracket[0], "hi": o.bracket[1], "kind": o.kind, "runtime_s": o.runtime_s,
            "probes": len(o.probes),
            "failures": sum(p.failure is not None for p in o.probes)}


def _hysteresis_case(end_to_end, drag, nodes, lo, hi, stages=6, refine=0):
    sc = paper_scene(end_to_end, 0.0, drag)
    h = sweep_down(sc, "follower_density", hi, lo, nodes=nodes, dt=0.01, rho_inf=0.5,
                   stages=stages, refine=refine)
    return {"end_to_end": end_to_end, "drag": drag, "persists": h.persists, "dies": h.dies,
            "loop": h.loop, "amplitudes": h.amplitudes, "runtime_s": h.runtime_s}


@dataclass(frozen=True)
class BoundaryResult:
    """The numbers of the study: the spectral curves, the time-domain points, the hysteresis."""

    curve_x: np.ndarray
    curves: dict            # drag law -> spectral F_cr over curve_x (N/m)
    spectral_runtime_s: dict
    points: list            # one per (slack, drag): time-domain and spectral F_cr
    grids: tuple
    hysteresis: list
    runtime_s: float

    @property
    def worst(self) -> float:
        return max(abs(p["time_domain"] / p["spectral"] - 1) for p in self.points)

    @property
    def worst_fine(self) -> float:
        return max(abs(p["fine"] / p["spectral"] - 1) for p in self.points)

    @property
    def drag_difference(self) -> float:
        """Largest relative difference of F_cr between the drag laws: of the spectral curves
        where both were computed, else of the time-domain points at the shared slacks."""
        if "morrison" in self.curves:
            return float(np.max(np.abs(self.curves["morrison"] / self.curves["stokes"] - 1)))
        return max(abs(a["time_domain"] / b["time_domain"] - 1)
                   for a in where(self.points, drag="stokes")
                   for b in where(self.points, drag="morrison", end_to_end=a["end_to_end"]))


def compute(quick: bool, workers: int = 2) -> BoundaryResult:
    t_all = time.perf_counter()
    curve_x = np.array([0.98, 0.9, 0.7, 0.5]) if quick else \
        np.array([0.98, 0.95, 0.9, 0.85, 0.8, 0.75, 0.7, 0.65, 0.6, 0.55, 0.5])
    curves, spec_time = _spectral_curves(curve_x, ("stokes",) if quick else ("stokes", "morrison"))
    # time-domain onset at every slack of the curve (Stokes; the quick run at the paper's 0.9
    # alone); Morrison at fewer slacks, since the fold is drag-independent and the Morrison
    # points only confirm that
    stokes_x = (0.9,) if quick else tuple(float(e) for e in curve_x)
    morrison_x = (0.9,) if quick else (0.98, 0.9, 0.8, 0.7, 0.6, 0.5)
    td = [(e, "stokes") for e in stokes_x] + [(e, "morrison") for e in morrison_x]
    grids = (32, 64) if quick else (64, 128)
    rel_tol = 2e-3 if quick else 1e-3
    spec = lambda e: float(np.interp(-e, -curve_x, curves["stokes"]))  # noqa: E731
    # the guess only saves probes: the box scheme puts the fold ~0.4 % high at 64 nodes
    cases = [(e, d, n, spec(e) * (1 + 0.004 * (64 / n) ** 2), rel_tol)
             for e, d in td for n in grids]
    by = {(r["end_to_end"], r["drag"], r["nodes"]): r
          for r in run_many(_onset_case, cases, workers)}
    points = [_point(e, d, by[(e, d, grids[0])], by[(e, d, grids[1])], grids, curve_x, curves)
              for e, d in td]
    # hysteresis at L_ee/L = 0.9: the full run lowers the load (3 % steps) until the beating
    # dies, then brackets the lower end of the bistable window to 0.12 % of the fold.  The
    # quick run leaves it out: on its 32 nodes six stages did not reach the window's end (the
    # cycles study locates that end as a fold of cycles)
    hcases = [] if quick else [(0.9, d, grids[0], by[(0.9, d, grids[0])]["lo"],
                                by[(0.9, d, grids[0])]["hi"], 30, 2) for d in ("stokes", "morrison")]
    hyst = run_many(_hysteresis_case, hcases, workers)
    return BoundaryResult(curve_x, curves, spec_time, points, grids, hyst,
                          time.perf_counter() - t_all)


def _spectral_curves(curve_x: np.ndarray, drags) -> tuple[dict, dict]:
    from ..stability import stability_boundary
    curves, runtime = {}, {}
    for drag in drags:
        t0 = time.perf_counter()
        curves[drag] = stability_boundary(paper_scene(0.9, 0.0, drag), "follower_density",
                                          "end_to_end", values=curve_x, N=SPECTRAL_N)[0]
        runtime[drag] = time.perf_counter() - t0
    return curves, runtime


def _point(e, d, a, b, grids, curve_x, curves) -> dict:
    """One time-domain point: the Richardson value of the two grids against the spectral F_cr
    at exactly this slack."""
    rich = b["value"] + (b["value"] - a["value"]) / ((grids[1] / grids[0]) ** 2 - 1)
    if d in curves and e in curve_x:
        sv = float(np.interp(-e, -curve_x, curves[d]))
    else:
        from ..stability import critical_load
        sv = critical_load(paper_scene(e, 0.0, d), "follower_density", N=SPECTRAL_N).value
    return {"end_to_end": e, "drag": d, "time_domain": rich, "lo": b["lo"], "hi": b["hi"],
            "spectral": sv, "kind": b["kind"], "coarse": a["value"], "fine": b["value"],
            "runtime_coarse_s": a["runtime_s"], "runtime_fine_s": b["runtime_s"],
            "failures": a["failures"] + b["failures"]}


def claims(r: BoundaryResult) -> list[dict]:
    """The paper's claims against the numbers; every verdict is computed from them."""
    rising = bool(np.all(np.diff(r.curves["stokes"]) > 0))      # curve_x decreasing
    all_fold = all(p["kind"] == "fold" for p in r.points)
    any_fold = any(p["kind"] == "fold" for p in r.points)
    drag_diff = r.drag_difference
    # the paper's bound on the drag difference; the spectral curves (a fold is static) differ
    # by rounding, the time-domain points by their own error (their brackets)
    drag_bound = 1e-3
    g0, g1 = r.grids
    return [
        Claim("F_cr rises as L_ee/L falls (more pre-stress, larger F_cr)",
              "Fig. 2: increasing with pre-stress",
              " ".join(f"{p['end_to_end']}:{p['time_domain']:.3f}"
                       for p in where(r.points, drag="stokes")),
              " ".join(f"{e}:{v:.3f}" for e, v in zip(r.curve_x, r.curves["stokes"])),
              "confirmed" if rising else "refuted", "N/m, Stokes").as_dict(),
        Claim("F_cr nearly the same for Stokes and Morrison drag", "discrepancies +-0.1 %",
              f"max |M/S - 1| = {100 * drag_diff:.3f} %" if "morrison" not in r.curves else
              "see boundary.csv", f"max |M/S - 1| = {100 * drag_diff:.2e} %",
              "confirmed" if drag_diff < drag_bound else "refuted",
              "exactly drag-independent: the loss of stability is a fold of the static branch, "
              "and drag vanishes at rest").as_dict(),
        Claim("Kind of the onset", "oscillations emerge when |F| > F_cr (onset of beating)",
              "fold (jump to a distant beating state) at every slack" if all_fold else
              "not all fold: see boundary.csv", "fold of the static branch",
              # beating starts past F_cr either way; from a fold, not a Hopf point, it is
              # not born there with a small amplitude
              "confirmed" if not any_fold else "partly",
              "the beating is not born at F_cr by a Hopf bifurcation: past the fold there is no "
              "rest state nearby and the rod jumps to large-amplitude beating").as_dict(),
        Claim("Time-domain onset agrees with the spectral F_cr within 0.5 %",
              "-", f"worst {100 * r.worst:.3f} % (Richardson {g0}/{g1} nodes); "
              f"{100 * r.worst_fine:.3f} % at {g1} nodes alone", "reference",
              "confirmed" if r.worst < 5e-3 else "refuted").as_dict(),
    ] + [_hysteresis_claim(h) for h in r.hysteresis[:1]]


def _hysteresis_claim(h0: dict) -> dict:
    return Claim("Hysteresis at L_ee/L = 0.9 (Stokes)", "not discussed",
                 f"beating persists down to {min(h0['persists']):.3f} N/m, "
                 + (f"dies at {h0['dies']:.3f} N/m" if h0["dies"] is not None else
                    "not seen to die (lower the load further)")
                 if h0["persists"] else "no beating state found", "-",
                 "new" if h0["loop"] else "not checked",
                 "bistable window below the fold: the onset is subcritical").as_dict()


def write(r: BoundaryResult, out: Path) -> list[str]:
    """The study's tables: boundary.csv, boundary_spectral.csv, hysteresis.csv."""
    g0, g1 = r.grids
    rows = [(p["end_to_end"], p["drag"], p["spectral"], p["coarse"], p["fine"],
             p["time_domain"], p["lo"], p["hi"], 100 * (p["time_domain"] / p["spectral"] - 1),
             100 * (p["fine"] / p["spectral"] - 1), p["kind"], p["runtime_coarse_s"],
             p["runtime_fine_s"], p["failures"]) for p in r.points]
    paths = [
        write_csv(out / "boundary.csv",
                  ["L_ee_over_L", "drag", "F_cr_spectral", f"F_td_{g0}", f"F_td_{g1}",
                   "F_td_richardson", "bracket_lo", "bracket_hi", "diff_richardson_pct",
                   f"diff_{g1}_pct", "kind_td", f"runtime_{g0}_s", f"runtime_{g1}_s",
                   "probes_newton_failed"], rows),
        write_csv(out / "boundary_spectral.csv",
                  ["L_ee_over_L"] + [f"F_cr_{d}" for d in r.curves],
                  list(zip(r.curve_x, *r.curves.values()))),
        write_csv(out / "hysteresis.csv",
                  ["L_ee_over_L", "drag", "beating_persists_at", "dies_at", "loop", "runtime_s"],
                  [(h["end_to_end"], h["drag"], " ".join(f"{v:.3f}" for v in h["persists"]),
                    h["dies"], h["loop"], h["runtime_s"]) for h in r.hysteresis])]
    return [str(p) for p in paths]


def run(quick: bool, out: Path, workers: int = 2) -> dict:
    t_all = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    r = compute(quick, workers)
    from ..plots.studies import plot_boundary
    png = plot_boundary(r.curve_x, r.curves, r.points, out / "boundary.png")
    return {"name": NAME, "claims": claims(r),
            "numbers": {"points": r.points,
                        "spectral_curve": {d: list(v) for d, v in r.curves.items()},
                        "curve_x": list(r.curve_x), "spectral_runtime_s": r.spectral_runtime_s,
                        "hysteresis": r.hysteresis, "worst_rel_diff": r.worst,
                        "grids": r.grids},
            "outputs": write(r, out) + [str(png)], "runtime_s": time.perf_counter() - t_all}
