"""Calibration of the error estimates: each default answer against an independent reference.

A case is one command run the way a user runs it (no numerics given) on one scene, and an
independent reference for its number: mpmath (Beck, Leipholz, the overdamped filament, the
elastica), a closed form (cantilever frequencies), or a refined run (a higher Chebyshev degree,
more nodes and a smaller step).  `calibrate` returns one `CalibrationRow` per case: the value,
the reference, the actual error, the estimate and their ratio.  An estimate is honest when the
actual error is at most the estimate in at least 90 % of the cases and never more than three
times it (`summary`).

    python benchmarks/bench_calibration.py [--full]     # the table, as text and CSV
"""
from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from typing import Callable

import numpy as np

from .scene import Scene, scene_from_dict

__all__ = ["CalibrationRow", "Case", "cases", "calibrate", "summary"]

#: errors below this fraction of the value are rounding: an estimate at least that small is
#: not taken as an underestimate of a rounding-level error
ROUNDING = 1e-11


@dataclass(frozen=True)
class Case:
    """One default answer and its reference.

    ``answer()`` returns (value, error_estimate); ``reference()`` returns (value, source).
    """

    name: str
    command: str
    answer: Callable[[], tuple[float, float]]
    reference: Callable[[], tuple[float, str]]
    quick: bool = True


@dataclass(frozen=True)
class CalibrationRow:
    """The calibration of one case: ``ratio`` is actual error / estimate (<= 1: bounded)."""

    name: str
    command: str
    value: float
    reference: float
    source: str
    error: float
    estimate: float
    ratio: float
    bounded: bool
    runtime_s: float


def _paper(end_to_end: float, load: float = 0.0, drag: str = "stokes") -> Scene:
    return scene_from_dict({"prestress": {"end_to_end": end_to_end},
                            "loads": {"follower_density": load}, "drag": {"law": drag}})


def _unit(ends: dict, loads: dict, **rod) -> Scene:
    return scene_from_dict({"rod": {"length": 1.0, "mass_per_length": 1.0,
                                    "bending_stiffness": 1.0, "diameter": 1e-8, **rod},
                            "ends": ends, "loads": loads, **({"drag": {"law": "stokes"}}
                                                             if rod.get("mass_per_length") == 0.0
                                                             else {})})


CANTILEVER = {"left": "clamped", "right": "free"}


def _critical(scene: Scene, **kw):
    from .stability.outofplane import critical_load_3d
    cp = critical_load_3d(scene, **kw)
    return cp.value, cp.error_estimate


def _static(scene: Scene):
    from .accuracy import rest_state
    rs = rest_state(scene)
    return rs.compression, rs.error_estimate


def _elastica(end_to_end: float, scene: Scene):
    from . import reference
    ref = reference.elastica_clamped_clamped(end_to_end)
    return float(ref["compression"]) * scene.rod.EI2 / scene.rod.length ** 2, "mpmath elastica"


def _spatial_ladder(scene: Scene):
    from .accuracy import STATIC_RTOL, _spatial_rest
    rs = _spatial_rest(scene, 48, STATIC_RTOL, None)
    return rs.compression, "3D statics, Richardson over 49-193 points"


def _frequency(scene: Scene):
    from .accuracy import checked_simulate
    from .sim import RecordSpec
    run = checked_simulate(scene, RecordSpec(positions_at=(0.5 * scene.rod.length,)))
    return run.summary["frequency_hz"], run.summary["errors"]["frequency_hz"]


def _spectral_frequency(scene: Scene, measured: Callable[[], float]):
    """The spectral module's vibration frequency (Hz) nearest the measured one (the other
    solver); the nearest must be unambiguous (the next one 10 % or more further away)."""
    from .stability import spectrum
    from .stability.base_state import equilibrium
    sp = spectrum(scene, equilibrium(scene, N=48))
    f = np.unique(np.round(np.abs(sp.trusted_eigenvalues.imag) / (2 * np.pi), 12))
    f = f[f > 0]
    m = measured()
    order = np.argsort(np.abs(f - m))
    if order.size > 1 and abs(f[order[1]] - m) < abs(f[order[0]] - m) + 0.1 * m:
        raise RuntimeError(f"no unambiguous spectral line near {m:.6g} Hz")
    return float(f[order[0]]), "spectral module, N = 48"


def _in_plane(scene: Scene, **kw):
    from .stability import critical_load
    cp = critical_load(scene, **kw)
    return cp.value, cp.error_estimate


def _refined_in_plane(scene: Scene):
    value, _ = _in_plane(scene, N=96, N_refine=112)
    return value, "Chebyshev N = 96 / 112 (in-plane)"


def _refined_critical(scene: Scene):
    value, _ = _critical(scene, N=96, N_refine=112)
    return value, "Chebyshev N = 96 / 112"


def cases() -> list[Case]:
    """The calibration set: shipped scenes, the paper's rod over the slack and both drags,
    Beck's and Leipholz's columns, the overdamped filament, cantilever vibration."""
    from . import reference
    out: list[Case] = []
    beck = _unit(CANTILEVER, {"tip_follower": 1.0})
    out.append(Case("Beck, unit rod", "critical", lambda: _critical(beck),
                    lambda: (float(reference.beck_critical_load()[0]), "mpmath")))
    leip = _unit(CANTILEVER, {"follower_density": 1.0})
    out.append(Case("Leipholz, unit rod", "critical", lambda: _critical(leip),
                    lambda: (float(reference.leipholz_critical_load()[0]), "mpmath")))
    fil = _unit(CANTILEVER, {"follower_density": 1.0}, mass_per_length=0.0)
    out.append(Case("overdamped filament", "critical", lambda: _critical(fil),
                    lambda: (float(reference.overdamped_follower_filament()[0]), "mpmath")))
    # both families where the out-of-plane one comes first (0.5, 0.7); the in-plane fold alone
    # where it does (0.9, 0.95: the quick set, whose refined references are cheap)
    for e in (0.5, 0.7):
        sc = _paper(e, 1.0)
        out.append(Case(f"paper's rod, L_ee/L = {e}, Stokes, both families", "critical",
                        lambda sc=sc: _critical(sc), lambda sc=sc: _refined_critical(sc),
                        quick=False))
    for e in (0.9, 0.95):
        sc = _paper(e, 1.0)
        out.append(Case(f"paper's rod, L_ee/L = {e}, Stokes, in-plane", "critical",
                        lambda sc=sc: _in_plane(sc), lambda sc=sc: _refined_in_plane(sc)))
    mor = _paper(0.9, 1.0, "morrison")
    out.append(Case("paper's rod, L_ee/L = 0.9, Morrison", "critical", lambda: _critical(mor),
                    lambda: _refined_critical(mor), quick=False))
    for e in (0.5, 0.8, 0.95):
        sc = _paper(e)
        out.append(Case(f"paper's rod, L_ee/L = {e}, unloaded", "static",
                        lambda sc=sc: _static(sc), lambda sc=sc, e=e: _elastica(e, sc)))
    # below the out-of-plane limit the rod rests in 3D: another ladder of grids
    sc = _paper(0.3)
    out.append(Case("paper's rod, L_ee/L = 0.3, unloaded (3D rest state)", "static",
                    lambda sc=sc: _static(sc), lambda sc=sc: _spatial_ladder(sc)))
    for nodes in (32, 64, 128):
        sc = _paper(0.8).with_values(**{"numerics.nodes": nodes})
        out.append(Case(f"paper's rod, L_ee/L = 0.8, grid {nodes} nodes", "static",
                        lambda sc=sc: _static(sc), lambda sc=sc: _elastica(0.8, sc)))
    cant = _unit(CANTILEVER, {}).with_values(**{"perturbation.amplitude": 1e-4,
                                                "numerics.t_end": 40.0, "numerics.nodes": 32,
                                                "numerics.dt": 0.01, "numerics.rho_inf": 1.0})
    beta = float(reference.beam_roots("clamped-free", 1)[0])
    out.append(Case("unit cantilever, 32 nodes, dt 0.01", "simulate", lambda: _frequency(cant),
                    lambda: (beta ** 2 / (2 * np.pi), "closed form")))
    buckled = _paper(0.9, 5.0, "none").with_values(**{"perturbation.amplitude": 1e-3,
                                                      "numerics.t_end": 30.0})
    memo: dict = {}

    def buckled_answer():
        memo["run"] = memo.get("run") or _frequency(buckled)
        return memo["run"]

    out.append(Case("paper's rod, L_ee/L = 0.9, 5 N/m, small vibration", "simulate",
                    buckled_answer,
                    lambda: _spectral_frequency(buckled.with_values(**{"drag.law": "none"}),
                                                lambda: buckled_answer()[0]), quick=False))
    out.extend(_shipped_cases())
    return out


def _shipped_cases() -> list[Case]:
    """`critical` on every shipped scene, as a user runs it (by name, no numerics), against the
    same search refined (the shipped rods have rotary inertia and drag, which the closed forms
    leave out)."""
    from .scene import load_scene, shipped_scenes
    out = []
    for name, path in sorted(shipped_scenes().items()):
        sc = load_scene(path)
        out.append(Case(f"shipped scene {name}", "critical", lambda sc=sc: _critical(sc),
                        lambda sc=sc: _best_refined_critical(sc), quick=False))
    return out


def _best_refined_critical(scene: Scene):
    """The refined search at N = 64 / 80 or 96 / 112, whichever estimates its own error smaller:
    rounding grows with N, and for the pinned-free drift (a deflated neutral mode) it dominates
    from N = 80 on (estimates 1.5e-9 at 64 / 80, 1.5e-8 at 96 / 112)."""
    from .stability.outofplane import critical_load_3d
    runs = [critical_load_3d(scene, N=n, N_refine=n + 16) for n in (64, 96)]
    best = min(runs, key=lambda cp: cp.error_estimate)
    return best.value, f"Chebyshev N = {best.N_coarse} / {best.N}"


def calibrate(selected: list[Case] | None = None, quick: bool = True) -> list[CalibrationRow]:
    """Run each case (the quick ones when ``quick``) and compare it with its reference."""
    rows = []
    for case in selected if selected is not None else cases():
        if quick and not case.quick:
            continue
        t0 = time.perf_counter()
        value, estimate = case.answer()
        runtime = time.perf_counter() - t0
        ref, source = case.reference()
        error = abs(value - ref)
        floor = ROUNDING * abs(ref)
        ratio = error / max(estimate, floor, 1e-300)
        rows.append(CalibrationRow(case.name, case.command, float(value), float(ref), source,
                                   float(error), float(estimate), float(ratio),
                                   bool(error <= max(estimate, floor)), runtime))
    return rows


def summary(rows: list[CalibrationRow]) -> dict:
    """Fraction of cases whose estimate bounds the error, and the worst underestimate."""
    bounded = np.mean([r.bounded for r in rows]) if rows else float("nan")
    worst = max((r.ratio for r in rows), default=float("nan"))
    return {"cases": len(rows), "bounded_fraction": float(bounded),
            "worst_ratio": float(worst), "honest": bool(bounded >= 0.9 and worst <= 3.0)}


def as_dicts(rows: list[CalibrationRow]) -> list[dict]:
    return [asdict(r) for r in rows]
