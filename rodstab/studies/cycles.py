"""The beating cycle of the paper's rod as a periodic orbit (L_ee/L = 0.9, Stokes drag).

Physics: past the rest state's first loss of stability the pre-stressed rod beats.  Here the cycle
is not bracketed by time runs but converged as a fixed point of the simulator's period map
(`rodstab.orbit`), with its Floquet multipliers in and out of the plane, each number with the
two-resolution error estimate.  The full run also continues the cycle down in the load, which
locates where the branch ends (a fold of cycles), and any loss of planar stability on the way.

The study is data: `compute` returns a frozen `CyclesResult`, `claims` derives every verdict from
its numbers and error bars, `write` puts the CSV, NPZ and figures on disk.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..scene import load_scene
from .common import SCENES, Claim, write_csv

NAME = "cycles"
LOAD = 15.0                 # N/m, the shipped beating scene
BRANCH_TO = 12.0            # N/m, how far down the full run continues


@dataclass(frozen=True)
class CyclesResult:
    """What the study computed.

    Attributes
    ----------
    orbit : rodstab.orbit.PeriodicOrbit
        The cycle at `LOAD`, checked at two resolutions.
    time_frequency_hz : float
        The settling time run's frequency at the orbit's numerics (Hz).
    branch : rodstab.orbit.continuation.CycleBranch or None
        The cycle continued down in the load (full run only).
    runtime_s : float
    """

    orbit: object
    time_frequency_hz: float
    branch: object
    runtime_s: float


def compute(quick: bool) -> CyclesResult:
    from ..orbit import periodic_orbit
    from ..orbit.continuation import continue_cycle
    t0 = time.perf_counter()
    scene = load_scene(SCENES / "prestressed_stokes.toml")
    orbit = periodic_orbit(scene)
    branch = None
    if not quick:
        branch = continue_cycle(scene, "follower_density", BRANCH_TO, first_step=0.3,
                                max_points=40)
    return CyclesResult(orbit, float(orbit.settle["frequency_hz"]), branch,
                        time.perf_counter() - t0)


def _leading(orbit, family: str):
    """(modulus, error) of the largest non-trivial multiplier of a family."""
    errs = orbit.errors["multipliers"]
    rest = [(abs(v), e) for i, ((v, f), e) in enumerate(zip(orbit.multipliers, errs))
            if f == family and i not in orbit.trivial]
    return max(rest)


def claims(result: CyclesResult) -> list[Claim]:
    """Verdicts computed from the numbers and their error bars."""
    o = result.orbit
    f, ef = o.frequency_hz, o.errors["frequency_hz"]
    # the time run is at the first level of the orbit's ladder (128 nodes, dt 0.005 s): compare
    # there, where both are the same discrete equations (the orbit's step T/N differs by 0.2 %)
    n_run = o.levels[1][0]
    f_same = o.levels[1][2]
    gap = abs(f_same - result.time_frequency_hz)
    agree = gap <= 1e-4 * f_same
    out = [Claim(
        "The beating at 15 N/m (L_ee/L = 0.9, Stokes) is a periodic orbit whose frequency the "
        "time runs measure",
        "beating (Fig. 5)", f"{result.time_frequency_hz:.6f} Hz (time run, {n_run} nodes)",
        f"orbit {f_same:.6f} Hz at {n_run} nodes; converged {f:.5f} +- {ef:.1e} Hz at "
        f"{o.fine.nodes} nodes",
        "confirmed" if agree else "refuted",
        f"|orbit - time run| = {gap:.1e} Hz at the same numerics (criterion 1e-4 relative); "
        f"the ladder of resolutions is {'asymptotic' if o.errors.get('_asymptotic') else 'not asymptotic'}"
        f"; shooting residual {o.fine.shooting.residual:.1e}")]
    dev = max(abs(o.multipliers[i][0] - 1.0) for i in o.trivial)
    out.append(Claim(
        "Symmetry multipliers (phase; rotation about the chord) equal 1",
        "-", "-", f"largest |mu - 1| = {dev:.1e}",
        "confirmed" if dev < 1e-6 else "refuted",
        "an accuracy check of the shooting and of the Arnoldi iteration"))
    for family in ("in-plane", "out-of-plane"):
        mod, err = _leading(o, family)
        settled = abs(mod - 1.0) > err
        out.append(Claim(
            f"The cycle at 15 N/m is stable to {family} perturbations",
            "-" if family == "in-plane" else
            "planar beating of clamped-clamped rods goes unstable off the plane (the authors' "
            "sequel, Phys. Rev. E 2021)",
            "-", f"largest non-trivial |mu| = {mod:.4f} +- {err:.2g}",
            ("confirmed" if mod < 1.0 else "refuted") if settled else "not checked",
            "verdict on the stability of this cycle; 'not checked' when the error bar "
            "reaches the unit circle"))
    if result.branch is not None:
        out += _branch_claims(result.branch)
    return out


def _branch_claims(branch) -> list[Claim]:
    folds = [b for b in branch.bifurcations if b.kind == "fold"]
    off = [b for b in branch.bifurcations if b.kind == "out-of-plane"]
    out = []
    if folds:
        first = max(folds, key=lambda b: b.value)
        out.append(Claim(
            "Lowering the load, the 15 N/m beating branch ends at a fold of cycles",
            "-", "-", f"fold at {first.value:.6f} N/m, {first.frequency_hz:.5f} Hz",
            "confirmed" if first.located else "not checked",
            f"located to |dp/ds| = {first.residual:.1e}; {len(folds)} folds in all down to "
            f"{min(p.value for p in branch.points):.3f} N/m"))
    out.append(Claim(
        "Planar cycles on the continued branch lose stability off the plane",
        "yes (Phys. Rev. E 2021, clamped-clamped)", "-",
        ", ".join(f"{b.value:.5f} N/m" for b in off) or "no crossing on the branch",
        "confirmed" if off else "refuted",
        "out-of-plane multipliers through the unit circle, located by secant iterations"))
    return out


def write(result: CyclesResult, out: Path) -> list[str]:
    from ..plots.orbit import plot_branch, plot_orbit
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    o = result.orbit
    rows = [[float(v.real), float(v.imag), abs(v), fam, int(i in o.trivial), e]
            for i, ((v, fam), e) in enumerate(zip(o.multipliers, o.errors["multipliers"]))]
    files = [write_csv(out / "cycles_multipliers.csv",
                       ["re", "im", "modulus", "family", "trivial", "error_estimate"], rows)]
    np.savez_compressed(out / "cycles_orbit.npz", shapes=o.fine.shapes,
                        t=np.linspace(0, o.period, o.fine.steps + 1))
    files += [out / "cycles_orbit.npz", plot_orbit(o, out / "cycles_orbit.png",
                                                   "beating cycle, L_ee/L = 0.9, 15 N/m")]
    if result.branch is not None:
        cols, table = result.branch.table()
        files.append(write_csv(out / "cycles_branch.csv", cols, table.tolist()))
        files.append(plot_branch(result.branch, out / "cycles_branch.png",
                                 "cycle branch, L_ee/L = 0.9, Stokes"))
    return [str(f) for f in files]


def run(quick: bool, out: Path) -> dict:
    """Compute, write and judge (the `rodstab reproduce` interface)."""
    result = compute(quick)
    o = result.orbit
    numbers = {"frequency_hz": o.frequency_hz, "frequency_error_hz": o.errors["frequency_hz"],
               "time_frequency_hz": result.time_frequency_hz,
               "leading_out_of_plane": _leading(o, "out-of-plane")[0],
               "leading_in_plane": _leading(o, "in-plane")[0]}
    if result.branch is not None:
        numbers["bifurcations"] = [b.to_json() for b in result.branch.bifurcations]
    return {"name": NAME, "claims": claims(result), "numbers": numbers,
            "outputs": write(result, out), "runtime_s": result.runtime_s}
