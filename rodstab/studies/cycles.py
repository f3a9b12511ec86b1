"""The beating cycle of the paper's rod as a periodic orbit (L_ee/L = 0.9, Stokes drag).

Physics: past the rest state's first loss of stability the pre-stressed rod beats.  Here the cycle
is not bracketed by time runs but converged as a fixed point of the simulator's period map
(`rodstab.orbit`), with its Floquet multipliers in and out of the plane, each number with the
two-resolution error estimate.  The full run also continues the cycle down in the load, which
locates where the branch ends (a fold of cycles), and any loss of planar stability on the way;
and, at several slacks and both drags, it lowers the load from 15 N/m by a time sweep and
locates the fold of cycles where the beating it follows ends (`rodstab.orbit.window`), with
time runs either side saying whether the rod comes to rest there; and it continues the mode-1
Stokes cycle and the Morrison cycle across the second frequency jump (`JUMP_BRANCHES`).

The study is data: `compute` returns a frozen `CyclesResult`, `claims` derives every verdict from
its numbers and error bars, `write` puts the CSV, NPZ and figures on disk.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..scene import load_scene
from ..files import write_csv
from .common import SCENES, Claim

NAME = "cycles"
LOAD = 15.0                 # N/m, the shipped beating scene
BRANCH_TO = 12.0            # N/m, how far down the full run continues
#: the full run's scan of planar cycles in 3D: slacks, and loads as multiples of F_cr
SCAN_SLACKS = (0.6, 0.7, 0.8, 0.9, 0.95)
SCAN_RATIOS = (1.15, 1.35)
#: the full run's ends of the bistable window (slack, drag law), at the boundary study's
#: time-domain numerics (64 nodes, dt 0.01 s), each from a time sweep down from 15 N/m
WINDOW_CASES = ((0.9, "stokes"), (0.9, "morrison"), (0.8, "stokes"), (0.95, "stokes"))
#: the full run's cycle branches across the second Stokes jump, at L_ee/L = 0.9: (drag, from,
#: to (N/m), nodes, dt (s), first step): the mode-1 Stokes cycle up past its torus, and the
#: Morrison cycle over the same loads and beyond
JUMP_BRANCHES = (("stokes", 25.0, 27.5, 96, 0.0025, 0.25),
                 ("morrison", 15.0, 40.0, 64, 0.01, 0.5))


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
    scan : list of dict
        Full run only: the planar cycle at each (slack, load) of the scan, its leading
        multipliers of both families with their errors, or why there is none.
    windows : tuple of (slack, drag, WindowEnd or str)
        Full run only: the located end of the bistable window of each `WINDOW_CASES` entry
        (`rodstab.orbit.window.window_end`), or why it was not found.
    jumps : tuple of (drag, CycleBranch or str)
        Full run only: the `JUMP_BRANCHES` continued (in-plane family), or why not.
    runtime_s : float
    """

    orbit: object
    time_frequency_hz: float
    branch: object
    runtime_s: float
    scan: tuple = ()
    windows: tuple = ()
    jumps: tuple = ()


def compute(quick: bool) -> CyclesResult:
    from ..orbit import periodic_orbit
    from ..orbit.continuation import continue_cycle
    t0 = time.perf_counter()
    scene = load_scene(SCENES / "prestressed_stokes.toml")
    orbit = periodic_orbit(scene)
    branch, scan, windows, jumps = None, (), (), ()
    if not quick:
        branch = continue_cycle(scene, "follower_density", BRANCH_TO, first_step=0.3,
                                max_points=40)
        scan = tuple(_scan(scene))
        windows = tuple(_windows(scene, WINDOW_CASES))
        jumps = tuple(_jumps(scene, JUMP_BRANCHES))
    return CyclesResult(orbit, float(orbit.settle["frequency_hz"]), branch,
                        time.perf_counter() - t0, scan, windows, jumps)


def _jumps(scene, cases):
    """(drag, the cycle branch or why there is none) for each `JUMP_BRANCHES` entry: settled
    by a 100 s run at its first load, continued in the in-plane family, no relocation."""
    from ..errors import RodstabError
    from ..orbit.continuation import continue_cycle
    for drag, start, to, nodes, dt, step in cases:
        sc = scene.with_values(**{"loads.follower_density": start, "drag.law": drag,
                                  "numerics.t_end": 100.0})
        try:
            yield drag, continue_cycle(sc, "follower_density", to, nodes=nodes, dt=dt,
                                       first_step=step, families=("in-plane",), check=False,
                                       max_points=60)
        except RodstabError as exc:
            yield drag, str(exc)


def _windows(scene, cases):
    """(slack, drag, WindowEnd or the reason there is none) for each case."""
    from ..errors import RodstabError
    from ..orbit.window import window_end
    for e, drag in cases:
        sc = scene.with_values(**{"prestress.end_to_end": e, "loads.follower_density": LOAD,
                                  "drag.law": drag})
        try:
            yield e, drag, window_end(sc)
        except RodstabError as exc:
            yield e, drag, str(exc)


def _scan(scene):
    """The planar cycle at each slack and load of the scan, by `periodic_orbit`'s defaults
    (the frequency from its ladder of resolutions; the multipliers at 128 nodes, their error
    the 96-node change scaled by the ladder's tail), with the leading non-trivial multiplier
    of each family."""
    from ..errors import RodstabError
    from ..orbit import periodic_orbit
    from .frequency import spectral_onsets
    f_cr = spectral_onsets(SCAN_SLACKS)
    for e in SCAN_SLACKS:
        for k in SCAN_RATIOS:
            F = round(k * f_cr[e], 3)
            sc = scene.with_values(**{"prestress.end_to_end": e, "loads.follower_density": F})
            row = {"end_to_end": e, "F": F, "ratio": k}
            try:
                o = periodic_orbit(sc)
            except RodstabError as exc:
                yield {**row, "note": str(exc).split(";")[0]}
                continue
            row.update(frequency_hz=o.frequency_hz,
                       frequency_error=o.errors.get("frequency_hz", float("nan")))
            for fam, key in (("in-plane", "in"), ("out-of-plane", "out")):
                row[f"mu_{key}"], row[f"mu_{key}_error"] = o.leading(fam)
            yield {**row, "note": ""}


def claims(result: CyclesResult) -> list[Claim]:
    """Verdicts computed from the numbers and their error bars."""
    o = result.orbit
    f, ef = o.frequency_hz, o.errors.get("frequency_hz", float("nan"))
    # the time run is at the first level of the orbit's ladder (128 nodes, dt 0.005 s): compare
    # there, where both are the same discrete equations (the orbit's step T/N differs by 0.2 %)
    settle_nodes = o.settle.get("nodes")
    same = [lv for lv in o.levels if lv[0] == settle_nodes] or o.levels[-1:]
    n_run, f_same = same[0][0], same[0][2]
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
        f"the ladder of resolutions is {'asymptotic' if o.asymptotic else 'not asymptotic'}"
        f"; shooting residual {o.fine.shooting.residual:.1e}")]
    dev = max(abs(o.multipliers[i][0] - 1.0) for i in o.trivial)
    out.append(Claim(
        "Symmetry multipliers (phase; rotation about the chord) equal 1",
        "-", "-", f"largest |mu - 1| = {dev:.1e}",
        "confirmed" if dev < 1e-6 else "refuted",
        "an accuracy check of the shooting and of the Arnoldi iteration"))
    for family in ("in-plane", "out-of-plane"):
        mod, err = o.leading(family)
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
    if result.scan:
        out.append(_scan_claim(result.scan))
    out += [_window_claim(e, drag, w) for e, drag, w in result.windows]
    if result.jumps:
        out.append(_jump_claim(dict(result.jumps)))
    return out


def _jump_claim(jumps: dict) -> Claim:
    """The second Stokes jump: the mode-1 cycle's first loss of stability on its way up is a
    torus (a complex pair of multipliers leaving the unit circle), and the Morrison cycle over
    the same and higher loads has no bifurcation at all."""
    stokes, morrison = jumps.get("stokes"), jumps.get("morrison")
    what = ("The second Stokes frequency jump is a torus (Neimark-Sacker) bifurcation of the "
            "mode-1 cycle; the Morrison cycle has none")
    if isinstance(stokes, str) or isinstance(morrison, str) or stokes is None or morrison is None:
        why = "; ".join(x for x in (stokes, morrison) if isinstance(x, str))
        return Claim(what, "'may be related to activation of higher order modes'", "-",
                     why or "not run", "not checked", "")
    first = min(stokes.bifurcations, key=lambda b: b.value, default=None)
    torus = first is not None and first.kind == "torus" and first.located
    mu = max(abs(p.leading("in-plane")) for p in morrison.points)
    calm = not morrison.bifurcations and mu < 0.5
    lo, hi = (min(p.value for p in morrison.points), max(p.value for p in morrison.points))
    ang = (np.degrees(np.angle(first.multiplier))
           if first is not None and first.multiplier is not None else float("nan"))
    stokes_text = ("no crossing on the mode-1 branch" if first is None else
                   f"mode-1 cycle: first crossing a {first.kind} at {first.value:.4f} N/m "
                   f"({first.frequency_hz:.4f} Hz, multiplier at {abs(ang):.1f} degrees)")
    return Claim(
        what, "'may be related to activation of higher order modes' (a higher mode takes over)",
        "the frequency study's cold starts: a jump between 30 and 32 N/m, not steady past it",
        f"{stokes_text}; Morrison cycle {lo:.1f}-{hi:.1f} N/m: {len(morrison.bifurcations)} "
        f"bifurcations, leading multiplier at most {mu:.4f}",
        "confirmed" if torus and calm else "refuted",
        f"L_ee/L = 0.9; Stokes {stokes.nodes} nodes, {stokes.steps} steps per period; "
        f"Morrison {morrison.nodes} nodes, {morrison.steps} steps per period; the torus's "
        "spread over five resolutions is +-0.3 N/m (docs/orbits.md)")


def _window_claim(e: float, drag: str, w) -> Claim:
    """Where the beating reached by lowering the load ends, and what the rod does below."""
    from ..orbit.window import CHECK_MARGIN, CHECK_PERIODS
    what = f"Lowering the load, the beating ends at a fold of cycles (L_ee/L = {e}, {drag})"
    if isinstance(w, str):
        return Claim(what, "not discussed", "-", w, "not checked", "no fold located")
    rest = next((s.value for s in w.sweep if not s.moving), None)
    err = "" if w.error_estimate is None else f" +- {w.error_estimate:.1e}"
    computed = f"fold {w.value:.5f}{err} N/m at {w.frequency_hz:.4f} Hz"
    if w.below is None:
        below, verdict = "not run", "not checked"
    elif not w.below.moving:
        below, verdict = "the rod comes to rest", "confirmed"
    else:
        freq = w.below.frequency_hz
        below = ("the rod moves on" + (f" at {freq:.3f} Hz" if freq else "")
                 + ": another motion carries the window further down")
        verdict = "partly"
    swept = (f"sweep: beating down to {min(s.value for s in w.sweep if s.moving):.4g} N/m, "
             f"at rest at {rest:.4g} N/m")
    return Claim(what, "not discussed", swept, computed, verdict,
                 f"{w.nodes} nodes, {w.steps} steps per period; {CHECK_PERIODS} periods "
                 f"{100 * CHECK_MARGIN:.1f} % below the fold: {below}")


def _scan_claim(scan) -> Claim:
    """Settled verdicts of the scan: stable where |mu| + error < 1, unstable where
    |mu| - error > 1."""
    done = [r for r in scan if "mu_out" in r]
    unstable = [r for r in done if r["mu_out"] - r["mu_out_error"] > 1.0]
    stable = [r for r in done if r["mu_out"] + r["mu_out_error"] < 1.0]
    verdict = ("partly" if unstable and stable else "confirmed" if unstable else
               "refuted" if stable else "not checked")
    fmt = lambda rs: ", ".join(f"({r['end_to_end']}, {r['F']:.2f} N/m)" for r in rs) or "none"
    return Claim(
        "Planar beating of clamped-clamped rods is destabilised by off-plane perturbations",
        "yes (Phys. Rev. E 2021)", "-",
        f"unstable: {fmt(unstable)}; stable: {fmt(stable)}",
        verdict,
        f"{len(done)} of {len(scan)} scan points have a cycle; the rest are unsettled or have "
        "no periodic planar motion")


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
            for i, ((v, fam), e) in enumerate(zip(o.multipliers, o.errors.get("multipliers")
                                                  or [float("nan")] * len(o.multipliers)))]
    files = [write_csv(out / "cycles_multipliers.csv",
                       ["re", "im", "modulus", "family", "trivial", "error_estimate"], rows)]
    np.savez_compressed(out / "cycles_orbit.npz", shapes=o.fine.shapes,
                        t=np.linspace(0, o.period, o.fine.steps + 1))
    files += [out / "cycles_orbit.npz", plot_orbit(o, out / "cycles_orbit.png",
                                                   "beating cycle, L_ee/L = 0.9, 15 N/m")]
    if result.scan:
        keys = ["end_to_end", "F", "ratio", "frequency_hz", "frequency_error", "mu_in",
                "mu_in_error", "mu_out", "mu_out_error", "note"]
        files.append(write_csv(out / "cycles_3d_scan.csv", keys,
                               [[r.get(k, "") for k in keys] for r in result.scan]))
    if result.windows:
        files += _write_windows(result.windows, out)
    if result.branch is not None:
        cols, table = result.branch.table()
        files.append(write_csv(out / "cycles_branch.csv", cols, table.tolist()))
        files.append(plot_branch(result.branch, out / "cycles_branch.png",
                                 "cycle branch, L_ee/L = 0.9, Stokes"))
    for drag, branch in result.jumps:
        if isinstance(branch, str):
            continue
        cols, table = branch.table()
        files.append(write_csv(out / f"cycles_jump_{drag}.csv", cols, table.tolist()))
        files.append(plot_branch(branch, out / f"cycles_jump_{drag}.png",
                                 f"cycle branch across the second jump, L_ee/L = 0.9, {drag}"))
    return [str(f) for f in files]


def _write_windows(windows, out: Path) -> list:
    from ..plots.orbit import plot_window_end
    keys = ["end_to_end", "drag", "fold", "error_estimate", "frequency_hz", "start",
            "last_beating_stage", "first_rest_stage", "below_moving", "below_frequency_hz",
            "above_frequency_hz", "nodes", "steps_per_period", "runtime_s", "note"]
    rows, files = [], []
    for e, drag, w in windows:
        if isinstance(w, str):
            rows.append([e, drag] + [""] * (len(keys) - 3) + [w])
            continue
        beating = [s.value for s in w.sweep if s.moving]
        rest = [s.value for s in w.sweep if not s.moving]
        rows.append([e, drag, w.value, w.error_estimate, w.frequency_hz, w.start, min(beating),
                     rest[0] if rest else "", w.below.moving if w.below else "",
                     w.below.frequency_hz if w.below else "",
                     w.above.frequency_hz if w.above else "", w.nodes, w.steps, w.runtime_s,
                     ""])
        files.append(plot_window_end(w, out / f"cycles_window_{e}_{drag}.png",
                                     f"end of the bistable window, L_ee/L = {e}, {drag}"))
    return [write_csv(out / "cycles_window.csv", keys, rows)] + files


def run(quick: bool, out: Path) -> dict:
    """Compute, write and judge (the `rodstab reproduce` interface)."""
    result = compute(quick)
    o = result.orbit
    numbers = {"frequency_hz": o.frequency_hz,
               "frequency_error_hz": o.errors.get("frequency_hz", float("nan")),
               "time_frequency_hz": result.time_frequency_hz,
               "leading_out_of_plane": o.leading("out-of-plane")[0],
               "leading_in_plane": o.leading("in-plane")[0]}
    if result.branch is not None:
        numbers["bifurcations"] = [b.to_dict() for b in result.branch.bifurcations]
    if result.windows:
        numbers["window_ends"] = [
            {"end_to_end": e, "drag": d, **({"note": w} if isinstance(w, str) else
                                            {"fold": w.value, "error_estimate": w.error_estimate,
                                             "ends_at_rest": w.ends_at_rest})}
            for e, d, w in result.windows]
    if result.jumps:
        numbers["jump_branches"] = {
            drag: ({"note": b} if isinstance(b, str) else
                   {"bifurcations": [x.to_dict() for x in b.bifurcations],
                    "nodes": b.nodes, "steps_per_period": b.steps, "runtime_s": b.runtime_s})
            for drag, b in result.jumps}
    return {"name": NAME, "claims": claims(result), "numbers": numbers,
            "outputs": write(result, out), "runtime_s": result.runtime_s}
