"""The 3D state a filament selects just above its onset, and as the load grows (part of the
`regimes3d` study).

Filaments: clamped-free and pinned-free, under a tip or a uniform follower load, overdamped (the
unit rod of `rodstab.studies.filaments`, L = EI = 1, zeta = 1) or inertial (the Table 1 rod with
Stokes drag).  For each, the spectral onset (`rodstab.stability.critical_load`: value, kind,
Hopf frequency), then 3D runs at multiples of it from the straight rod with a 3D disturbance
(``perturbation.plane = "both"``), classified by `rodstab.motion.classify_motion` over their
second half.  For a whirl, the rotation rate is compared with the Hopf frequency: the rotating
wave of the double (isotropic) Hopf pair turns at that frequency at onset.  For the
clamped-free rods the planar beating cycle is also converged as a periodic orbit
(`rodstab.orbit`) and its out-of-plane Floquet multipliers say whether planar beating is stable
in 3D.  For the overdamped clamped-free rods the whirl is also converged as a steady state of
the turning frame, and followed far above onset (`rodstab.studies.whirls`).

The overdamped pinned-free rod is not run in 3D: with no mass and a ball joint, nothing resists
a spin about its axis (`rodstab simulate` refuses it).
"""
from __future__ import annotations

import time

import numpy as np

from ..motion import classify_motion
from ..scene import load_scene
from ..sim import RecordSpec
from .common import SCENES, Claim, simulate_or_partial

#: periods of the Hopf frequency run (overdamped, inertial) and points per period (overdamped)
PERIODS = {"overdamped": 150, "inertial": 60}
STEPS_PER_PERIOD = 60
NODES = 32

#: the rods: (name, scene factory, load parameter)
RODS = ("clamped-free, overdamped, tip follower", "clamped-free, overdamped, uniform follower",
        "clamped-free, inertial, uniform follower", "clamped-free, inertial, tip follower",
        "pinned-free, inertial, uniform follower")


def filament(name: str):
    """(scene, load parameter) of a named filament, its load set to 1."""
    from .filaments import overdamped_rod
    if name == "clamped-free, overdamped, tip follower":
        return overdamped_rod(0.0).with_values(**{"loads.tip_follower": 1.0}), "tip_follower"
    if name == "clamped-free, overdamped, uniform follower":
        return overdamped_rod(1.0), "follower_density"
    if name == "clamped-free, inertial, uniform follower":
        return load_scene(SCENES / "cantilever_follower.toml"), "follower_density"
    if name == "clamped-free, inertial, tip follower":
        # Beck's column with the Table 1 rod's Stokes drag (undamped flutter grows unbounded)
        return (load_scene(SCENES / "beck.toml").with_values(**{"drag.law": "stokes"}),
                "tip_follower")
    if name == "pinned-free, inertial, uniform follower":
        return load_scene(SCENES / "pinned_free.toml"), "follower_density"
    raise KeyError(name)


def onset(name: str) -> dict:
    """The filament's spectral first loss of stability."""
    from ..stability import critical_load
    sc, param = filament(name)
    cp = critical_load(sc, param)
    return {"rod": name, "param": param, "value": cp.value, "kind": cp.kind,
            "frequency": cp.frequency, "units": cp.units}


def run_state(name: str, multiple: float, crit: dict, periods_scale: float = 1.0) -> dict:
    """A 3D run of the filament at ``multiple`` times its onset load, classified."""
    sc, param = filament(name)
    overdamped = sc.rod.mass_per_length == 0.0
    L = sc.rod.length
    load = multiple * crit["value"]
    sc = sc.with_values(**{f"loads.{param}": load, "perturbation.plane": "both"})
    # the drift of a pinned-free rod starts with no frequency: its period from the rotation
    # measured in the planar study (about 10 s for the Table 1 rod)
    period = 2 * np.pi / crit["frequency"] if crit["frequency"] > 0 else 10.0
    periods = PERIODS["overdamped" if overdamped else "inertial"] * periods_scale
    dt = period / STEPS_PER_PERIOD if overdamped else min(0.01, period / 40)
    spec = RecordSpec(every=2, shear_midspan=False, closure=False,
                      positions_at=(0.5 * L, 0.75 * L, L))
    t0 = time.perf_counter()
    tr, failure = simulate_or_partial(sc, t_end=periods * period, dt=dt, nodes=NODES,
                                      record=spec, planar=False)
    m = classify_motion(tr.t, tr.records["positions"], L)
    tip = tr.records["positions"][:, 2]
    half = tip.shape[0] // 2
    rotation = m.frequencies.get("rotation")
    return {"rod": name, "param": param, "multiple": multiple, "load": load,
            "units": crit["units"], "onset_kind": crit["kind"],
            "hopf_rad_s": crit["frequency"], "motion": m.label, "settled": bool(m.settled),
            "rotation_hz": rotation, "shape_hz": m.frequencies.get("shape"),
            "rotation_over_hopf": (2 * np.pi * abs(rotation) / crit["frequency"]
                                   if rotation is not None and crit["frequency"] > 0 else None),
            "tip_extent": float(np.max(np.hypot(tip[half:, 0], tip[half:, 1]))) / L,
            "nodes": NODES, "dt": dt, "t_end": float(tr.t[-1]),
            "runtime_s": time.perf_counter() - t0, "failure": failure,
            "_tip_track": tip[half:, :2] / L,
            # the last state, from which `rodstab.studies.whirls` converges a whirl
            "_state": tr.state if overdamped and name.startswith("clamped-free") else None}


def planar_cycle_stability(name: str, multiple: float, crit: dict) -> dict:
    """The planar beating cycle of a clamped-free filament at ``multiple`` times its onset
    (`rodstab.orbit.periodic_orbit`, `NODES` nodes, the runs' step, no error ladder) and its
    leading non-trivial Floquet multipliers in each family: an out-of-plane one outside the
    unit circle means planar beating is unstable in 3D."""
    from ..orbit import periodic_orbit
    sc, param = filament(name)
    overdamped = sc.rod.mass_per_length == 0.0
    period = 2 * np.pi / crit["frequency"]
    dt = period / STEPS_PER_PERIOD if overdamped else min(0.01, period / 40)
    sc = sc.with_values(**{f"loads.{param}": multiple * crit["value"],
                           "numerics.t_end": 40 * period})
    t0 = time.perf_counter()
    po = periodic_orbit(sc, nodes=NODES, dt=dt, check=False)
    d = po.to_dict()
    trivial = set(d["trivial"])
    leading = {}
    for i, (re, im, family) in enumerate(d["multipliers"]):
        if i not in trivial and family not in leading:
            leading[family] = float(np.hypot(re, im))
    return {"rod": name, "multiple": multiple, "frequency_hz": float(d["frequency_hz"]),
            "out_of_plane_leading": leading.get("out-of-plane"),
            "in_plane_leading": leading.get("in-plane"),
            "trivial_deviation": float(max(d["trivial_deviation"])),
            "stable_in_3d": bool(max(leading.values()) < 1.0),
            "runtime_s": time.perf_counter() - t0}


def filament_states(cases, workers: int = 2, periods_scale: float = 1.0) -> dict:
    """Onsets of the rods named in ``cases`` ((rod, multiple) pairs), their 3D runs, and the
    Floquet multipliers of the planar cycle of each clamped-free rod at its first multiple."""
    from .common import run_many
    t0 = time.perf_counter()
    crit = {name: onset(name) for name in dict.fromkeys(name for name, _ in cases)}
    runs = run_many(run_state, [(name, mult, crit[name], periods_scale) for name, mult in cases],
                    workers)
    first = {}
    for name, mult in cases:
        first.setdefault(name, mult)
    cycles = run_many(planar_cycle_stability,
                      [(name, mult, crit[name]) for name, mult in first.items()
                       if name.startswith("clamped-free")], workers)
    from .whirls import whirl_of_run
    firsts = [r for r in runs if r["multiple"] == first[r["rod"]]]
    whirls = [w for w in (whirl_of_run(r, crit[r["rod"]]) for r in firsts) if w is not None]
    return {"onsets": list(crit.values()), "runs": runs, "cycles": cycles, "whirls": whirls,
            "runtime_s": time.perf_counter() - t0}


def whirl_claim(states: dict) -> Claim:
    """Clarke, Hwang & Keaveny (Phys. Rev. Fluids 2024; Schnitzer, JFM 2025): the overdamped
    clamped filament under a tip follower force loses stability in a double Hopf bifurcation,
    and whirling, not planar beating, is the stable state just above it."""
    tip = sorted((r for r in states["runs"]
                  if r["rod"] == "clamped-free, overdamped, tip follower"),
                 key=lambda r: r["multiple"])
    others = "; ".join(f"{r['rod']} at {r['multiple']:g} x onset: {r['motion']}"
                       + ("" if r["settled"] else " (not settled)")
                       for r in states["runs"] if r not in tip)
    if not tip:
        return Claim("The overdamped clamped filament whirls just above onset",
                     "PRF 2024: whirling stable, planar beating unstable", "-", "-",
                     "not checked", others)
    first = tip[0]
    ok = (first["motion"] == "whirling" and first["settled"]
          and first["rotation_over_hopf"] is not None
          and abs(first["rotation_over_hopf"] - 1.0) < 0.1)
    numbers = "; ".join(
        f"{r['multiple']:g} x onset: {r['motion']}"
        + (f" at {r['rotation_over_hopf']:.3f} x the Hopf frequency"
           if r["rotation_over_hopf"] is not None else "")
        + ("" if r["settled"] else " (not settled)") for r in tip)
    crit = next(c for c in states["onsets"] if c["rod"] == first["rod"])
    cycle = next((c for c in states.get("cycles", []) if c["rod"] == first["rod"]), None)
    floquet = ("" if cycle is None else
               f"; its planar beating cycle at {cycle['multiple']:g} x onset has an "
               f"out-of-plane Floquet multiplier of modulus {cycle['out_of_plane_leading']:.4f}"
               f" ({'stable' if cycle['stable_in_3d'] else 'unstable'} in 3D; trivial "
               f"multipliers 1 to {cycle['trivial_deviation']:.0e})")
    ok = ok and (cycle is None or not cycle["stable_in_3d"])
    return Claim(
        "The overdamped clamped filament under a tip follower force whirls just above its "
        "onset: the rotating wave of the double Hopf pair, not planar beating, is selected in 3D",
        "Clarke, Hwang & Keaveny (PRF 2024): supercritical double Hopf, whirling stable and "
        "planar beating unstable at onset", numbers + f" (3D runs from a 3D disturbance, "
        f"{first['nodes']} nodes, {PERIODS['overdamped']} periods)",
        f"onset {crit['value']:.4f} EI/L^2, Hopf {crit['frequency']:.3f} EI/(zeta L^4)"
        + floquet,
        "confirmed" if ok else "refuted",
        f"the other filaments: {others}" if others else "")
