"""Stiff and extreme cases: where the numerics hold and where they stop.

Each case is one short run of the paper's rod (Stokes, |F| = 15 N/m, L_ee/L = 0.9 unless the case
changes it) and reports whether Newton converged, the error of the beating frequency against a
refined run (dt/4) where one applies, Newton iterations per step and the cost.  Cases:
rho_inf = 0, 0.5, 1; dt up to a fifth of the beating period; slenderness L/d up to 1e4 (d
shrunk with E, density and beta = F L^3/EI fixed); L_ee/L down to 0.3, with the self-contact
distance (closest approach of centreline points more than 2 d apart along s) checked against
the diameter at every recorded shape: a run stops with a clear message at contact, since the
model has no contact forces; F up to ten times F_cr; no drag at all.  A failure is a message in
the table and a limit in docs/findings.md.
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ..analysis import dominant_frequency
from ..errors import ConvergenceError
from ..sim import RecordSpec, simulate, static_state
from ..files import write_csv
from .common import Claim, paper_scene, run_many

NAME = "extreme"


def self_distance(pos: np.ndarray, s: np.ndarray, gap: float) -> float:
    """Smallest distance between centreline points more than ``gap`` apart along s.

    pos : (n, 3) positions, s : (n,) arc lengths.  Vectorised over all pairs (n ~ 100)."""
    d = np.linalg.norm(pos[:, None, :] - pos[None, :, :], axis=-1)
    far = np.abs(s[:, None] - s[None, :]) > gap
    return float(np.min(d[far])) if np.any(far) else np.inf


def _case(name, overrides, kw, t_end, refine):
    sc = paper_scene(0.9, 15.0, "stokes").with_values(**overrides)
    d = sc.rod.diameter
    nodes = kw.get("nodes", 32)
    dt = kw.get("dt", 0.01)
    shapes = tuple(np.round(np.arange(0.5, t_end + 1e-9, 0.5), 6))
    spec = RecordSpec(every=max(1, int(round(0.02 / dt))), shapes_at=shapes, closure=True)
    out = {"case": name, "converged": True, "message": "", "frequency_hz": None, "error": None,
           "newton_mean": None, "runtime_s": 0.0, "min_self_distance_over_d": None,
           "closure_max": None}
    t0 = time.perf_counter()
    try:
        base = static_state(sc.with_values(**{"loads.follower_density": 0.0}), nodes)
        s = base.s
        dmin = self_distance(np.stack([base.x, np.zeros_like(base.x), base.z], 1), s, 2 * d)
        out["min_self_distance_over_d"] = dmin / d
        if dmin < d:
            raise ConvergenceError(f"self-contact in the pre-stressed state (closest approach "
                                   f"{dmin / d:.2f} d): the model has no contact forces",
                                   time=0.0)
        tr = simulate(sc, t_end=t_end, record=spec, **kw)
        dist = [self_distance(sh, s, 2 * d) for sh in tr.records.get("shapes", [])]
        if dist:
            out["min_self_distance_over_d"] = min(out["min_self_distance_over_d"], min(dist) / d)
            hit = [t for t, dd in zip(tr.records["shape_times"], dist) if dd < d]
            if hit:
                raise ConvergenceError(f"self-contact at t = {hit[0]:.2f} s (closest approach "
                                       f"{min(dist) / d:.2f} d): results past it are not physical",
                                       time=hit[0])
        half = tr.t.size // 2
        out["frequency_hz"] = dominant_frequency(tr.t[half:], tr.records["shear_midspan"][half:])
        out["newton_mean"] = tr.newton_iterations_mean
        out["closure_max"] = float(np.max(tr.records["closure"]))
        if refine:
            kw2 = dict(kw, dt=dt / 4)
            spec2 = RecordSpec(every=max(1, int(round(0.02 / (dt / 4)))), closure=False)
            tr2 = simulate(sc, t_end=t_end, record=spec2, **kw2)
            h2 = tr2.t.size // 2
            f2 = dominant_frequency(tr2.t[h2:], tr2.records["shear_midspan"][h2:])
            if out["frequency_hz"] and f2:
                out["error"] = abs(out["frequency_hz"] / f2 - 1)
    except ConvergenceError as exc:
        out["converged"] = False
        out["message"] = str(exc)
    out["runtime_s"] = time.perf_counter() - t0
    return out


def cases(quick: bool):
    """(name, scene overrides, simulate options, t_end, refine) of every case."""
    T = 20.0 if quick else 40.0
    c = []
    for r in (0.0, 0.5, 1.0):
        c.append((f"rho_inf = {r}", {}, {"rho_inf": r, "nodes": 32}, T, True))
    period = 1.0 / 1.1
    for frac in (0.02, 0.1, 0.2):
        c.append((f"dt = {frac:g} x beating period", {}, {"dt": frac * period, "nodes": 32}, T,
                  False))
    for slender in ((800.0, 3000.0, 1e4) if not quick else (3000.0, 1e4)):
        d = 8.0 / slender
        scale = (d / 0.0096) ** 4
        c.append((f"slenderness L/d = {slender:g}",
                  {"rod.diameter": d, "rod.I1": 4.24e-10 * scale, "rod.I3": 8.48e-10 * scale,
                   "rod.mass_per_length": 0.2019 * (d / 0.0096) ** 2,
                   "loads.follower_density": 15.0 * scale}, {"nodes": 32}, T, False))
    # the quick run keeps the two slacks at which the rod reaches itself (a limit it reports)
    for e in ((0.4, 0.3) if quick else (0.5, 0.4, 0.3)):
        c.append((f"L_ee/L = {e}", {"prestress.end_to_end": e, "loads.follower_density": 18.0},
                  {"nodes": 32}, T, False))
    c.append(("F = 10 F_cr (112 N/m)", {"loads.follower_density": 111.8}, {"nodes": 32},
              T / 2, False))
    c.append(("no drag", {"drag.law": "none"}, {"nodes": 32}, T, False))
    return c


def compute(quick: bool, workers: int = 2) -> dict:
    """One run per case of `cases` (no files)."""
    t_all = time.perf_counter()
    return {"cases": run_many(_case, cases(quick), workers),
            "runtime_s": time.perf_counter() - t_all}


def claims(r: dict) -> list[dict]:
    """Stability of the scheme over the dissipation and step cases; the verdict computed."""
    scheme = [c for c in r["cases"] if c["case"].startswith(("rho", "dt"))]
    return [Claim("Generalized-alpha: unconditionally stable, controllable dissipation",
                  "section Solution scheme",
                  "; ".join(f"{c['case']}: {'ok' if c['converged'] else 'FAILED'}"
                            for c in scheme), "-",
                  "confirmed" if all(c["converged"] for c in scheme) else "partly",
                  "see extreme.csv for errors and cost").as_dict()]


def write(r: dict, out: Path) -> list[str]:
    keys = ["case", "converged", "frequency_hz", "error", "newton_mean", "runtime_s",
            "min_self_distance_over_d", "closure_max", "message"]
    return [str(write_csv(out / "extreme.csv", keys, [[c[k] for k in keys] for c in r["cases"]]))]


def run(quick: bool, out: Path, workers: int = 2) -> dict:
    t_all = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    r = compute(quick, workers)
    limits = [f"{c['case']}: {c['message']}" for c in r["cases"] if not c["converged"]]
    return {"name": NAME, "claims": claims(r), "numbers": {"cases": r["cases"]},
            "limits": limits, "outputs": write(r, out),
            "runtime_s": time.perf_counter() - t_all}
