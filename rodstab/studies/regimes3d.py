"""Study: which 3D motion the prestressed clamped-clamped rod settles into (issue 6).

Physics: the Table 1 rod, clamped at both ends on the e3 axis, pre-buckled to L_ee/L in the
(e1, e3) plane, under a compressive follower density F with Stokes drag, started from its planar
static state (or, past the in-plane fold, from the unloaded pre-stressed state with F applied at
t = 0) plus a small 3D disturbance (``perturbation.plane = "both"``: an in-plane shape change and
an out-of-plane velocity field).  All 12 unknowns per node are solved.  Over the second half of
each run the track of three centreline points (L/4, L/2, 3L/4) is classified by
`rodstab.motion.classify_motion` (its labels and their definitions are there: rest, planar
beating, non-planar periodic, whirling, swirling, swirl flips, quasi-periodic, irregular), with the
twist rate at mid-span kept for swirl reversals.  A rigid rotation of the buckled rod about its
chord (the steady motion past the out-of-plane drift) is a whirl in that vocabulary; PRE 2021
calls the rotation of a clamped-clamped rod about its chord swirling, rigid or not.

The clamped-pinned rod (`clamped_pinned`), the softly constrained case of Fatehiboroujeni,
Gopinath & Goyal (PRE 2021), who report planar flapping only: the spectral first losses of both
families and 3D runs past the fold (and between an out-of-plane drift and the fold).  The pinned
end is a ball joint, so the rotation about the chord is a neutral mode here too.

The stability boundary of both families (`boundary`): at each L_ee/L of a grid the in-plane
critical load (a fold) and the out-of-plane one (a drift: steady rotation about the chord) of the
planar branch, and the crossover L_ee/L where they coincide, by bisection on the sign of
F_out - F_in (`crossover`).  Its rows give the map's spectral thresholds.  Frequencies (Hz)
are the classifier's, from the shape: the beating frequency, or the rotation rate about the chord
for a rotation.
The 3D state each filament selects above its onset (`rodstab.studies.filaments3d`,
``regimes3d_filaments.csv/.png``), and the overdamped clamped-free filaments' whirls far above
it, with their stability and rate law (`rodstab.studies.whirls`, ``regimes3d_whirls.csv/.png``).
The unloaded rod's rest states over L_ee/L (`rest_branch`): the non-planar branch below the
load-free out-of-plane limit beside the planar one, with both stabilities
(``regimes3d_branch.csv/.png``).
Outputs: ``regimes3d_boundary.csv/.png``, ``regimes3d_crossover.csv``, ``regimes3d.csv``, the
map, one 3D shape figure per regime and ``regimes3d_motion.gif`` (the most three-dimensional
moving regime; quick: 21 frames).  Run time (one BLAS thread): quick (32 nodes, dt = 0.01 s,
20 s, 3 x 3 map, boundary at 3 slacks + 6 bisections, clamped-pinned at 0.9 with both pins)
about 1.5 min wall on 2 cores; full (96 nodes, dt = 0.005 s, chunks of 40 s up to 400 s, 5 x 5 map, boundary at 17 slacks + 8
bisections, clamped-pinned at 5 slacks with both pins, 61-frame GIF): see docs/threed.md and docs/studies.md.
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ..errors import ConvergenceError, NothingFound
from ..motion import MOTIONS, classify_motion
from ..sim import RecordSpec, simulate
from ..files import write_csv
from .common import Claim, paper_scene, simulate_or_partial
from .filaments3d import filament_states, whirl_claim
from .swings import swing_case, swing_claims, swing_of_case, swing_rows
from .whirls import swirl_claims, whirl_claims, whirl_rows

NAME = "regimes3d"
FOLD_GAP = 1e-3  # N/m: how close to the in-plane fold the out-of-plane growth is taken
MAX_STEP = 2.0   # dimensionless load step of the stability sweeps (F L^3 / EI)
REGIMES = MOTIONS + ("failed",)
#: motions that turn about the chord (the drift's sequel)
ROTATING = ("whirling", "swirling", "swirl-flip")


def numerics(quick: bool) -> dict:
    if quick:
        return {"nodes": 32, "dt": 0.01, "t_end": 20.0, "end_to_end": (0.5, 0.7, 0.9),
                "F": (6.0, 9.0, 13.0), "chebyshev": 40,
                "boundary_end_to_end": (0.3, 0.5, 0.7, 0.9), "bisections": 5,
                "animation_every": 3, "pinned_end_to_end": (0.9,),
                "hinged_end_to_end": (0.9,), "pinned_t_end": 20.0, "reversed_runs": False,
                "reversed_load_max": 500.0, "reversed_end_to_end": (0.5, 0.9),
                "twisted": ((0.9, 0.5, 1.0),), "twisted_nodes": 33, "twisted_dt": 0.02,
                "twisted_t_end": 40.0,
                "branch_end_to_end": (0.25, 0.3, 0.35, 0.38, 0.4, 0.405, 0.41, 0.415, 0.42),
                "filaments": (("clamped-free, overdamped, tip follower", 1.1),
                              ("clamped-free, overdamped, uniform follower", 1.1),
                              ("clamped-free, inertial, uniform follower", 1.1)),
                "filament_periods": 1.0}
    # the full map's runs go on in chunks of t_end up to t_max (400 beating periods at 1 Hz)
    # while the classifier has not settled: slow growth needs hundreds of periods to show
    # 96 nodes and dt = 0.005 s, the numerics of the Stokes beating's converged branch: on 48
    # nodes the beating at 0.9 and 15 N/m flips out of its plane within 200 s (a false
    # swirl-flip; 96 nodes beat in the plane at 1.3725 Hz for 200 s).  The swing is converged
    # and followed on 32 nodes, dt = 0.01 s (0.5 % in frequency by the refinement ladder)
    return {"nodes": 96, "dt": 0.005, "t_end": 40.0, "t_max": 400.0,
            "swing_nodes": 32, "swing_dt": 0.01,
            "end_to_end": (0.5, 0.6, 0.7, 0.8, 0.9),
            "F": (6.0, 8.0, 10.0, 12.0, 15.0), "chebyshev": 40,
            "boundary_end_to_end": (0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5, 0.55, 0.6, 0.65, 0.7,
                                    0.75, 0.8, 0.85, 0.9, 0.95, 0.99),
            "bisections": 8, "animation_every": 1,
            "pinned_end_to_end": (0.5, 0.6, 0.7, 0.8, 0.9),
            "hinged_end_to_end": (0.5, 0.6, 0.7, 0.8, 0.9), "pinned_t_end": 40.0,
            "reversed_runs": True, "reversed_load_max": 2000.0,
            "reversed_end_to_end": (0.5, 0.6, 0.7, 0.8, 0.9),
            "twisted": ((0.9, 0.5, 1.0), (0.7, 1.0, 0.5)), "twisted_nodes": 48,
            "twisted_dt": 0.01, "twisted_t_end": 60.0,
            "branch_end_to_end": tuple(np.round(np.r_[np.arange(0.2, 0.40, 0.01),
                                                      0.402, 0.405, 0.408, 0.41, 0.412,
                                                      0.415, 0.42, 0.43], 4)),
            "filaments": tuple((rod, m) for rod, ms in (
                ("clamped-free, overdamped, tip follower", (1.05, 1.1, 1.5, 2.0, 3.0)),
                ("clamped-free, overdamped, uniform follower", (1.1, 1.5, 3.0)),
                ("clamped-free, inertial, uniform follower", (1.1, 1.5, 2.0)),
                ("clamped-free, inertial, tip follower", (1.1, 1.5)),
                ("pinned-free, inertial, uniform follower", (1.5, 3.0))) for m in ms),
            "filament_periods": 2.0}


def at_rest(case: dict) -> bool:
    """A run that ended at a planar rest state, or on a planar motion still decaying to it
    (`rodstab.motion.DECAY_RATIO`)."""
    return case["planar"] and case["regime"] == "rest"


def case_motion(t: np.ndarray, points: np.ndarray, L: float, twist=None) -> dict:
    """The map's numbers of one run from `classify_motion`: ``regime`` (its label),
    ``planar``, ``settled``, ``frequency_hz`` (beating frequency, or the rotation rate for a
    rotation; None at rest), ``rotation_hz`` (signed), ``rotation_turns``, ``flips``,
    ``flip_interval_s``, ``out_of_plane_max`` (m), ``amplitude`` (m), ``amplitude_ratio``."""
    m = classify_motion(t, points, L, twist=twist)
    freq = m.frequencies.get("shape")
    if m.label in ROTATING:
        freq = abs(m.frequencies["rotation"])
    return {"regime": m.label, "planar": m.planar, "settled": m.settled, "frequency_hz": freq,
            "rotation_hz": m.frequencies.get("rotation", 0.0) if not m.planar else 0.0,
            "rotation_turns": m.turns if not m.planar else 0.0,
            "flips": m.flips.count if m.flips else 0,
            "flip_interval_s": m.flips.mean_interval_s if m.flips else None,
            "out_of_plane_max": m.non_planarity, "amplitude": m.amplitude,
            "amplitude_ratio": m.amplitude_ratio}


def run_case(e: float, F: float, num: dict, amplitude: float = 1e-2,
             right_end: str = "clamped", left_end: str = "clamped") -> dict:
    """One 3D run of the map and its classification (numbers only); ``right_end`` "pinned" or
    "hinged" for the clamped-pinned rod, ``left_end`` for the pinned-clamped one (the follower
    load, toward s = 0, then points to the pin)."""
    sc = paper_scene(e, F).with_values(**{"perturbation.plane": "both",
                                          "perturbation.amplitude": amplitude,
                                          "ends.right": right_end, "ends.left": left_end})
    L = sc.rod.length
    te = num["t_end"]
    t_max = max(num.get("t_max", te), te)
    chunks = int(round(t_max / te))
    # every 0.1 s over the last 6 s of each chunk: planarity of the late shapes and the
    # animation frames, wherever the run stops
    shapes_at = tuple(k * te - 0.1 * j for k in range(1, chunks + 1) for j in range(60, -1, -1))
    rec = RecordSpec(every=5, shear_midspan=False, positions_at=(0.5 * L, 0.25 * L, 0.75 * L),
                     shapes_at=shapes_at, closure=True, state_at=(0.5 * L,))
    t0 = time.perf_counter()
    tr, failure, settled_at = settled_run(sc, rec, num, chunks)
    out = {"end_to_end": e, "F": F, "runtime_s": time.perf_counter() - t0, "failure": failure,
           "initial_state": tr.settings.get("initial_state", "") if tr is not None else "",
           "t_end": float(tr.t[-1]) if tr is not None and tr.t.size else 0.0,
           "settled_at": settled_at}
    if failure is not None and (tr is None or tr.t.size < 32):
        out.update(regime="failed", planar=False, settled=False, frequency_hz=None,
                   rotation_hz=0.0, rotation_turns=0.0, flips=0, flip_interval_s=None,
                   out_of_plane_max=float("nan"), amplitude=float("nan"),
                   amplitude_ratio=float("nan"))
        return out
    out.update(case_motion(tr.t, tr.records["positions"], L, twist=tr.records["state"][:, 0, 11]))
    if failure is not None:
        out["regime"] = "failed"
    out["closure_max"] = float(np.max(tr.records["closure"]))
    shapes = tr.records.get("shapes", np.zeros((0, num["nodes"], 3)))
    times = np.asarray(tr.records.get("shape_times", np.zeros(0)))
    late = times >= out["t_end"] - 6.0 - 1e-9          # the last chunk's frames
    out["_shapes"], out["_shape_times"] = shapes[late], times[late]
    out["_track"] = (tr.t, tr.records["positions"][:, 0, :])
    out["_state"] = tr.state             # where `rodstab.studies.whirls` starts a swirl
    return out


def settled_run(scene, record: RecordSpec, num: dict, chunks: int):
    """(trajectory, failure, settled_at) of a map run: ``chunks`` runs of ``num["t_end"]``
    each continuing the last from its checkpoint (bit for bit the uninterrupted run), stopped
    once the classifier calls the motion settled with the same label twice running, or after
    the last chunk.  ``settled_at`` is the time it stopped early, None otherwise.  One chunk:
    a plain run."""
    import tempfile
    te = num["t_end"]
    options = dict(dt=num["dt"], nodes=num["nodes"], planar=False, record=record)
    if chunks <= 1:
        tr, failure = simulate_or_partial(scene, t_end=te, **options)
        return tr, failure, None
    L = scene.rod.length
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "run.npz"
        previous = None
        for k in range(1, chunks + 1):
            # one step past the chunk's end: a checkpoint is written before the last step
            # only, so the one at k t_end exists for the next chunk to resume from
            tr, failure = simulate_or_partial(
                scene, t_end=k * te + num["dt"], checkpoint_every=te, checkpoint_path=path,
                resume_from=path if k > 1 else None, **options)
            if failure is not None or tr is None:
                return tr, failure, None
            label = case_motion(tr.t, tr.records["positions"], L)
            if label["settled"] and previous == label["regime"] and k < chunks:
                return tr, None, float(tr.t[-1])
            previous = label["regime"] if label["settled"] else None
    return tr, None, None


def branch_growth(e: float, loads, N: int) -> list[float]:
    """Largest real part (1/s) of the slow (|lambda| < 10 1/s) non-neutral out-of-plane
    eigenvalues on the planar branch at each follower density of ``loads`` (increasing, N/m),
    by direct eigenvalues along a pseudo-arclength continuation of the branch."""
    from ..stability import outofplane as oop
    from ..stability.base_state import continuation, equilibrium
    out, base = [], None
    for F in loads:
        sc = paper_scene(e, F)
        base = equilibrium(sc, N=N) if base is None else \
            continuation(sc, "follower_density", F, base)
        lam = oop.spectrum(sc, base).trusted_eigenvalues
        out.append(float(np.max(lam.real[np.abs(lam) < 10.0])))
    return out


def fold_growth(e: float, N: int) -> tuple[float, float]:
    """(in-plane fold F (N/m), growth (1/s) of the slow out-of-plane mode just below it):
    positive when the out-of-plane drift comes first, i.e. F_out - F_in < 0."""
    from ..stability import critical_load
    fold = critical_load(paper_scene(e, 0.0), N=N, max_step=MAX_STEP).value
    return fold, branch_growth(e, [fold - 0.5, fold - 0.05, fold - 0.005, fold - FOLD_GAP],
                               N)[-1]


def family_loads(e: float, N: int) -> dict:
    """Both families' first losses of the planar branch at one L_ee/L (Stokes, F the parameter).

    Returns
    -------
    dict
        ``end_to_end``; ``inplane`` / ``inplane_kind`` / ``inplane_error`` (N/m: the in-plane
        critical load, its kind, |value(N) - value(N + 16)|); the same ``outplane*`` keys for
        the out-of-plane family, None when the planar branch reaches the in-plane fold before
        any out-of-plane eigenvalue crosses (``outplane_reason`` says so); ``first`` (family)
        and ``value``, ``kind`` of the first loss; ``state``, the rest state the point belongs
        to: ``planar``, or ``non-planar`` below the load-free out-of-plane limit, where the
        first loss is that state's drift at zero load (``first`` ``3d``, with ``drift_rate``
        and ``drift_rate_error`` in rad/s per N/m); ``runtime_s``.
    """
    from ..stability.outofplane import critical_load_3d
    t0 = time.perf_counter()
    # the out-of-plane search tests the last stretch below the in-plane fold itself (down to
    # 3e-5 of the load): at L_ee/L 0.7-0.75 the drift lies within 0.01 N/m of the fold
    cp = critical_load_3d(paper_scene(e, 0.0), N=N, max_step=MAX_STEP)
    mine = {"value": cp.value, "kind": cp.kind, "error": cp.error_estimate}
    other = dict(cp.other)
    oth = {"value": other.get("value"), "kind": other.get("kind"), "error": None}
    ip, op_ = (mine, oth) if cp.family == "in-plane" else (oth, mine)
    reason = other.get("reason", "")
    first_out = op_["value"] is not None and op_["value"] < ip["value"]
    first = op_ if first_out else ip
    row = {"end_to_end": float(e), "inplane": ip["value"], "inplane_kind": ip["kind"],
           "inplane_error": ip["error"], "outplane": op_["value"], "outplane_kind": op_["kind"],
           "outplane_error": op_["error"], "outplane_reason": reason,
           "first": "out-of-plane" if first_out else "in-plane", "value": first["value"],
           "kind": first["kind"], "state": "planar", "drift_rate": None,
           "drift_rate_error": None}
    if op_["value"] == 0.0 and op_["kind"] == "divergence":
        # below the load-free out-of-plane limit the rod rests out of its plane: the point is
        # that state's first loss (a drift at zero load, `rodstab.sim.critical3d`)
        from ..sim.critical3d import spatial_critical_load
        sp = spatial_critical_load(paper_scene(e, 0.0), "follower_density")
        row.update(state="non-planar", first="3d", value=0.0, kind=sp.kind,
                   drift_rate=sp.drift_rate, drift_rate_error=sp.drift_rate_error)
    row["runtime_s"] = time.perf_counter() - t0
    return row


def _difference(row: dict) -> float:
    """F_out-of-plane - F_in-plane (N/m); +inf when the out-of-plane family does not cross on the
    planar branch before the fold (it then comes second)."""
    return np.inf if row["outplane"] is None else row["outplane"] - row["inplane"]


def crossover(lo: float, hi: float, N: int, bisections: int, known=()) -> dict:
    """L_ee/L where both families lose stability at the same load, by bisection on the sign of
    F_out-of-plane - F_in-plane between ``lo`` (out-of-plane first) and ``hi`` (in-plane first).

    Inside the bracket the sign is that of minus the slow out-of-plane growth just below the
    fold (`fold_growth`): negative difference <=> the drift mode is already unstable there.

    Returns
    -------
    dict
        ``end_to_end`` (bracket midpoint), ``bracket`` (lo, hi), ``half_width``, ``F`` (the
        in-plane fold load at the bracket ends, averaged: N/m), ``points`` (L_ee/L, fold F,
        growth at the fold) of every bisection step.
    """
    rows = {r["end_to_end"]: r for r in known}
    for e, want in ((lo, -1), (hi, 1)):
        d = _difference(rows[e]) if e in rows else -fold_growth(e, N)[1]
        if np.sign(d) != want:
            raise NothingFound(f"F_out - F_in does not change sign between L_ee/L = {lo} "
                               f"and {hi}")
    folds = {e: rows[e]["inplane"] for e in (lo, hi) if e in rows}
    points = []
    for _ in range(bisections):
        mid = 0.5 * (lo + hi)
        fold, g = fold_growth(mid, N)
        folds[mid] = fold
        points.append((mid, fold, g))
        if g > 0:
            lo = mid
        else:
            hi = mid
    for e in (lo, hi):
        if e not in folds:
            folds[e] = fold_growth(e, N)[0]
    return {"end_to_end": 0.5 * (lo + hi), "bracket": (lo, hi), "half_width": 0.5 * (hi - lo),
            "F": 0.5 * (folds[lo] + folds[hi]), "F_inplane_lo": folds[lo],
            "F_inplane_hi": folds[hi], "points": points}


def boundary(end_to_end, N: int, bracket=None, bisections: int = 6) -> dict:
    """Both stability curves over L_ee/L and their crossover (the issue-6 boundary figure).

    Parameters
    ----------
    end_to_end : sequence of float
        Slacks of the curves.
    N : int
        Chebyshev degree (the refinement is N + 16).
    bracket : (float, float), optional
        Where to bisect for the crossover; default the neighbouring grid slacks where the first
        family changes from out-of-plane to in-plane.
    bisections : int

    Returns
    -------
    dict
        ``rows`` (`family_loads` at each L_ee/L of the grid), ``crossover`` (`crossover`, or
        ``end_to_end`` None with an ``error``), ``runtime_s``.
    """
    t0 = time.perf_counter()
    rows = [family_loads(e, N) for e in end_to_end]
    if bracket is None:
        srt = sorted(rows, key=lambda r: r["end_to_end"])
        pairs = [(a["end_to_end"], b["end_to_end"]) for a, b in zip(srt, srt[1:])
                 if _difference(a) < 0 < _difference(b)]
        bracket = pairs[0] if pairs else None
    try:
        if bracket is None:
            raise NothingFound("the first family does not change over the grid")
        cross = crossover(bracket[0], bracket[1], N, bisections, known=rows)
    except ConvergenceError as exc:
        cross = {"end_to_end": None, "error": str(exc), "rows": []}
    return {"rows": rows, "crossover": cross, "runtime_s": time.perf_counter() - t0}


def _as_thresholds(rows) -> list[dict]:
    """`boundary` rows in the form of `thresholds` (first loss and the other family)."""
    out = []
    for r in rows:
        first_in = r["first"] == "in-plane"
        other = {"family": "out-of-plane" if first_in else "in-plane",
                 "value": r["outplane"] if first_in else r["inplane"],
                 "kind": r["outplane_kind"] if first_in else r["inplane_kind"]}
        out.append({"end_to_end": r["end_to_end"], "value": r["value"], "family": r["first"],
                    "kind": r["kind"], "other": other})
    return out


def thresholds(end_to_end, N: int) -> list[dict]:
    """Spectral first loss of stability over both families at each L_ee/L (Stokes)."""
    from ..stability.outofplane import critical_load_3d
    rows = []
    for e in end_to_end:
        try:
            cp = critical_load_3d(paper_scene(e, 0.0), N=N)
            rows.append({"end_to_end": e, "value": cp.value, "family": cp.family,
                         "kind": cp.kind, "other": dict(cp.other)})
        except ConvergenceError as exc:
            rows.append({"end_to_end": e, "value": None, "family": None, "kind": None,
                         "other": {"error": str(exc)}})
    return rows


PAST_FOLD = 1.3  # the clamped-pinned runs past the fold load at this multiple of it


def clamped_pinned(num: dict, N: int, workers: int = 2) -> dict:
    """The softly constrained rod of Fatehiboroujeni et al. (PRE 2021): clamped at s = 0,
    pinned at s = L, the follower load pointing to the clamp; with both kinds of pin, a ball
    joint (``pinned``: no moment about any axis, so the turn about the chord is a neutral mode)
    and a revolute joint about the normal to the rod's plane (``hinged``: that turn is held).

    At each L_ee/L of ``num["pinned_end_to_end"]`` (ball joint) and ``num["hinged_end_to_end"]``
    (hinge): the spectral first losses of both families (`critical_load_3d`), and 3D runs from a
    small 3D disturbance at ``PAST_FOLD`` x the in-plane fold (the flapping regime) and, where
    the out-of-plane family goes first, midway between its load and the fold.
    """
    from ..stability.outofplane import critical_load_3d
    from .common import run_many
    t0 = time.perf_counter()
    spectral, cases = [], []
    for pin, slacks in (("pinned", num["pinned_end_to_end"]),
                        ("hinged", num.get("hinged_end_to_end", ()))):
        for e in slacks:
            sc = paper_scene(e, 0.0).with_values(**{"ends.right": pin})
            cp = critical_load_3d(sc, N=N)
            fold = cp.value if cp.family == "in-plane" else cp.other["value"]
            out_F = cp.value if cp.family == "out-of-plane" else cp.other.get("value")
            spectral.append({"pin": pin, "end_to_end": e, "fold": fold,
                             "first_family": cp.family, "first_kind": cp.kind,
                             "first": cp.value, "outplane": out_F,
                             "outplane_kind": (cp.kind if cp.family == "out-of-plane"
                                               else cp.other.get("kind"))})
            cases.append((pin, e, round(PAST_FOLD * fold, 2)))
            if cp.family == "out-of-plane":
                cases.append((pin, e, round(0.5 * (cp.value + fold), 3)))
    pnum = dict(num, t_end=num["pinned_t_end"])
    runs = run_many(run_case, [(e, F, pnum, 1e-2, pin) for pin, e, F in cases], workers)
    for (pin, _, _), r in zip(cases, runs):
        r["pin"] = pin
    reversed_ = reversed_load(num, N, spectral, workers)
    return {"spectral": spectral, "runs": runs, "reversed": reversed_,
            "runtime_s": time.perf_counter() - t0}


def reversed_load(num: dict, N: int, forward: list, workers: int = 2) -> dict:
    """The rods of ``num["reversed_end_to_end"]`` with the follower load pointing to the pin
    (pinned or hinged at s = 0, clamped at s = L: the load acts toward s = 0): the first loss of both families up to
    ``num["reversed_load_max"]`` (EI/L^3: 2000 in the full study, 500 in the quick one), and,
    where ``num["reversed_runs"]``, a 3D run from a small 3D disturbance at `PAST_FOLD` x the
    forward rod's fold."""
    from ..stability.bifurcation import NoInstability
    from ..stability.outofplane import critical_load_3d
    from .common import run_many
    rows, cases = [], []
    folds = {(f["pin"], f["end_to_end"]): f["fold"] for f in forward}
    for pin, e in ((pin, e) for pin in ("pinned", "hinged")
                   for e in num["reversed_end_to_end"]):
        sc = paper_scene(e, 0.0).with_values(**{"ends.left": pin, "ends.right": "clamped"})
        row = {"pin": pin, "end_to_end": e}
        try:
            cp = critical_load_3d(sc, N=N, load_max=num["reversed_load_max"])
            row.update(first=cp.value, first_family=cp.family, first_kind=cp.kind, note="")
        except NoInstability as exc:
            row.update(first=None, first_family=None, first_kind=None, note=str(exc))
        rows.append(row)
        if num.get("reversed_runs") and folds.get((pin, e)) is not None:
            cases.append((pin, e, round(PAST_FOLD * folds[(pin, e)], 2)))
    rnum = dict(num, t_end=num["pinned_t_end"])
    runs = run_many(run_case, [(e, F, rnum, 1e-2, "clamped", pin) for pin, e, F in cases],
                    workers) if cases else []
    for (pin, _, _), r in zip(cases, runs):
        r["pin"] = pin
    return {"spectral": rows, "runs": runs}


def _reversed_claim(cp: dict) -> Claim:
    rev = cp["reversed"]
    lost = [r for r in rev["spectral"] if r["first"] is not None]
    sp = "; ".join(f"{r['pin']} {r['end_to_end']:g}: "
                   + (f"{r['first_family']} {r['first_kind']} at {r['first']:.4f} N/m"
                      if r["first"] is not None else r["note"]) for r in rev["spectral"])
    td = "; ".join(f"{r['pin']} {r['end_to_end']:g} at {r['F']:g} N/m: {r['regime']}"
                   for r in rev["runs"]) or "(3D runs in the full study)"
    moving = [r for r in rev["runs"] if r["regime"] != "rest"]
    held = len(rev["spectral"]) - len(lost)
    verdict = ("confirmed" if not lost and not moving else "refuted" if not held
               else "partly")
    return Claim(
        "Clamped-pinned rod with the follower load reversed (pointing to the pin): no "
        "instability", "PRE 2021: reversing the directionality of the forces quenches the "
        "instability", td, sp, verdict,
        f"{held} of {len(rev['spectral'])} rods keep both families stable over the whole "
        f"search; {len(rev['runs']) - len(moving)} of {len(rev['runs'])} 3D runs past the "
        f"forward rod's fold come to rest"
        + ("; with the load reversed the rod still loses stability at "
           + ", ".join(f"L_ee/L = {r['end_to_end']:g} ({r['pin']})" for r in lost)
           + ": reversal quenches the instability only at small slack" if lost and held
           else ""))


def twisted_whirl(num: dict) -> list[dict]:
    """Initially twisted clamped rods under a follower load, for each (L_ee/L, turns, F) of
    ``num["twisted"]``: the Fredholm verdict and the drift's rate from the statics
    (`spatial_critical_load`, Richardson over 33/65/129 points, and on the run's grid), and a
    3D run from the unloaded twisted rest state with the load applied at t = 0, classified."""
    from ..sim.critical3d import drift_rate, spatial_critical_load
    from ..sim.static3d import twisted_rest_state
    rows, n = [], num["twisted_nodes"]
    for e, turns, F in num["twisted"]:
        t0 = time.perf_counter()
        sc = paper_scene(e, F).with_values(**{"prestress.twist": turns,
                                              "perturbation.amplitude": 0.0})
        cp = spatial_critical_load(sc, "follower_density")
        unloaded = sc.with_values(**{"loads.follower_density": 0.0})
        on_grid = drift_rate(unloaded, twisted_rest_state(unloaded, n), "follower_density")
        L = sc.rod.length
        tr = simulate(sc, t_end=num["twisted_t_end"], dt=num["twisted_dt"], nodes=n,
                      planar=False, record=RecordSpec(every=5, shear_midspan=False,
                                                      closure=False,
                                                      positions_at=(0.5 * L, 0.25 * L,
                                                                    0.75 * L)))
        m = classify_motion(tr.t, tr.records["positions"], L)
        rows.append({"end_to_end": e, "turns": turns, "F": F, "kind": cp.kind,
                     "drift_rate": cp.drift_rate, "drift_rate_error": cp.drift_rate_error,
                     "rate_on_grid": on_grid, "motion": m.label,
                     "measured_rate": 2 * np.pi * m.frequencies.get("rotation", 0.0) / F,
                     "nodes": n, "runtime_s": time.perf_counter() - t0})
    return rows


#: relative agreement of the run's whirl with the statics' rate on the same grid (the rate is
#: linear in the load only at first: 0.33 % apart at 1 N/m on the paper's rod at 0.9)
WHIRL_RATE_TOL = 0.02


def _twisted_claim(rows: list) -> Claim:
    td = "; ".join(f"{r['end_to_end']:g}, {r['turns']:g} turns, {r['F']:g} N/m: {r['motion']} "
                   f"at {r['measured_rate']:.4f} rad/s per N/m ({r['nodes']} nodes)"
                   for r in rows)
    sp = "; ".join(f"{r['end_to_end']:g}, {r['turns']:g} turns: {r['kind']} at 0, rate "
                   f"{r['drift_rate']:.5f} +- {r['drift_rate_error']:.1e} rad/s per N/m "
                   f"({r['rate_on_grid']:.5f} on {r['nodes']} points)" for r in rows)
    agree = [r for r in rows if r["kind"] == "drift" and r["motion"] == "whirling"
             and abs(r["measured_rate"] / r["rate_on_grid"] - 1.0) < WHIRL_RATE_TOL]
    return Claim(
        "An initially twisted clamped rod has no rest state under a follower load: it whirls "
        "about its chord at the rate its statics predict", "- (PRE 2021 studies initially "
        "twisted filaments)", td, sp, "confirmed" if len(agree) == len(rows) else "refuted",
        f"{len(agree)} of {len(rows)} runs whirl at the statics' rate on their grid to "
        f"{WHIRL_RATE_TOL:.0%}: the rest states form a family turned about the chord, and the "
        f"load's moment about it (the Fredholm condition) turns the rod from the first increment")


def _spectral_row(cp: dict, run: dict) -> dict:
    return next(x for x in cp["spectral"] if x["end_to_end"] == run["end_to_end"]
                and x["pin"] == run["pin"])


def _pinned_claim(cp: dict) -> Claim:
    past = [r for r in cp["runs"] if r["F"] > _spectral_row(cp, r)["fold"]]
    planar = [r for r in past if r["planar"] and r["regime"] != "failed"]
    td = "; ".join(f"{r['pin']} {r['end_to_end']:g} at {r['F']:g} N/m: {r['regime']}"
                   + ("" if r["settled"] else " (not settled)")
                   + f", non-planarity {r['out_of_plane_max']:.3g} m"
                   for r in cp["runs"])
    sp = "; ".join(f"{r['pin']} {r['end_to_end']:g}: in-plane fold {r['fold']:.4f}"
                   + (f", out-of-plane {r['outplane_kind']} {r['outplane']:.4f} first"
                      if r["first_family"] == "out-of-plane" else ", first")
                   for r in cp["spectral"])
    first_out = {r["pin"] for r in cp["spectral"] if r["first_family"] == "out-of-plane"}
    verdict = "confirmed" if len(planar) == len(past) and not first_out else "refuted"
    return Claim(
        "Clamped-pinned rod, follower load towards the clamp: only planar flapping past the "
        "instability (no 3D motion)",
        "PRE 2021 (Fatehiboroujeni, Gopinath, Goyal): stable planar flapping only", td,
        sp + " (N/m)", verdict,
        f"{len(planar)} of {len(past)} runs at {PAST_FOLD} x the fold stay planar; the planar "
        f"state first loses stability out of its plane with "
        + (" and ".join(sorted(first_out)) or "neither") + " pin: a ball joint leaves the turn "
        "about the chord neutral (a drift), and a hinge, which holds that turn, makes the "
        "planar rod diverge out of its plane instead (a real eigenvalue through zero)")


def compute(quick: bool, workers: int = 2) -> dict:
    """Every number of the study (no files): both families' boundary and their crossover, the
    regime map, the thresholds, the clamped-pinned and clamped-hinged rods."""
    t_all = time.perf_counter()
    num = numerics(quick)
    bnd = boundary(sorted(set(num["boundary_end_to_end"]) | set(num["end_to_end"])),
                   num["chebyshev"], bisections=num["bisections"])
    all_rows = {r["end_to_end"]: r for r in bnd["rows"]}
    from .common import run_many
    cases = run_many(run_case, [(e, F, num) for e in num["end_to_end"] for F in num["F"]],
                     workers)
    return {"num": num, "boundary": bnd, "cross": bnd["crossover"],
            "swirls": swirls(cases, all_rows, max(num["F"])),
            "swing": _swing(cases, all_rows, num, quick),
            "curve_rows": [all_rows[e] for e in sorted(all_rows)],
            "thresholds": _as_thresholds([all_rows[e] for e in num["end_to_end"]]),
            "cases": cases, "clamped_pinned": clamped_pinned(num, num["chebyshev"], workers),
            "twisted": twisted_whirl(num), "branch": rest_branch(num),
            "filaments": filament_states(num["filaments"], workers, num["filament_periods"]),
            "runtime_s": time.perf_counter() - t_all}


def _swing(cases: list, rows: dict, num: dict, quick: bool) -> dict | None:
    """The swing about the chord as a cycle of the 3D rod, from the map's lowest non-planar
    periodic run at the swirl's slack (`rodstab.studies.swings`); the full study follows it
    along the load."""
    case = swing_case(cases, rows)
    return None if case is None else swing_of_case(case, num, follow=not quick)


def swirls(cases: list, rows: dict, top_load: float) -> list:
    """At each slack whose out-of-plane drift comes first, the swirl about the chord from the
    map's lowest-load whirling run (`rodstab.studies.whirls.swirl_of_case`)."""
    from .whirls import swirl_of_case
    out = []
    for e in sorted({c["end_to_end"] for c in cases}):
        row = rows.get(e)
        if row is None or row["outplane_kind"] != "drift" or row["first"] != "out-of-plane":
            continue
        whirling = sorted((c for c in cases if c["end_to_end"] == e
                           and c["regime"] == "whirling"), key=lambda c: c["F"])
        if whirling:
            out.append(swirl_of_case(whirling[0], row["outplane"], top_load))
    return out


def rest_branch(num: dict) -> dict:
    """The unloaded rod's non-planar rest states over L_ee/L beside the planar ones, with the
    stability of both (`rodstab.stability.branch3d`), and the spectral module's load-free
    out-of-plane limit where the non-planar branch should end."""
    from ..stability.branch3d import spatial_branch
    from ..stability.outofplane import load_free_stability
    t0 = time.perf_counter()
    sc = paper_scene(0.5, 0.0)
    limit = float(load_free_stability(sc, ratios=(sc.rod.GJ / sc.rod.EI1,))
                  .end_to_end_critical[0])
    b = spatial_branch(sc, "prestress.end_to_end", num["branch_end_to_end"])
    return {"branch": b, "limit": limit, "runtime_s": time.perf_counter() - t0}


def write(r: dict, out: Path) -> list[str]:
    """The study's tables: the boundary, the crossover, the map, the clamped-pinned runs."""
    cpin, b = r["clamped_pinned"], r["branch"]["branch"]
    paths = [
        write_csv(out / "regimes3d_boundary.csv",
                  ["L_ee_over_L", "F_inplane_N_per_m", "inplane_kind", "inplane_error",
                   "F_outplane_N_per_m", "outplane_kind", "outplane_error",
                   "first_family", "F_first_N_per_m", "first_kind", "state",
                   "drift_rate_rad_s_per_N_m", "drift_rate_error", "runtime_s"],
                  [(c["end_to_end"], c["inplane"], c["inplane_kind"], _blank(c["inplane_error"]),
                    _blank(c["outplane"]), c["outplane_kind"] or "", _blank(c["outplane_error"]),
                    c["first"], c["value"], c["kind"], c["state"], _blank(c["drift_rate"]),
                    _blank(c["drift_rate_error"]), c["runtime_s"]) for c in r["curve_rows"]]),
        write_csv(out / "regimes3d_crossover.csv",
                  ["L_ee_over_L", "F_fold_N_per_m", "outplane_growth_at_fold_per_s",
                   "first_family"],
                  [(e, F, g, "out-of-plane" if g > 0 else "in-plane")
                   for e, F, g in r["cross"].get("points", [])]),
        write_csv(out / "regimes3d.csv",
                  ["L_ee_over_L", "F_N_per_m", "regime", "planar", "settled", "frequency_hz",
                   "rotation_hz", "rotation_turns", "flips", "flip_interval_s",
                   "out_of_plane_max_m", "amplitude_m", "amplitude_ratio", "closure_max",
                   "t_end_s", "settled_at_s", "runtime_s", "failure"],
                  [(c["end_to_end"], c["F"], c["regime"], c["planar"], c["settled"],
                    _blank(c["frequency_hz"]), c["rotation_hz"], c["rotation_turns"], c["flips"],
                    _blank(c["flip_interval_s"]), c["out_of_plane_max"], c["amplitude"],
                    c["amplitude_ratio"], c.get("closure_max", float("nan")), c["t_end"],
                    _blank(c["settled_at"]), c["runtime_s"], c["failure"] or "")
                   for c in r["cases"]]),
        write_csv(out / "regimes3d_clamped_pinned.csv",
                  ["pin", "L_ee_over_L", "F_N_per_m", "F_fold_N_per_m", "F_first_N_per_m",
                   "first_family", "first_kind", "regime", "planar", "settled", "frequency_hz",
                   "rotation_turns", "out_of_plane_max_m", "runtime_s", "failure"],
                  [(c["pin"], c["end_to_end"], c["F"], sp["fold"], sp["first"],
                    sp["first_family"], sp["first_kind"], c["regime"], c["planar"], c["settled"],
                    _blank(c["frequency_hz"]), c["rotation_turns"], c["out_of_plane_max"],
                    c["runtime_s"], c["failure"] or "")
                   for c in cpin["runs"] for sp in [_spectral_row(cpin, c)]]),
        write_csv(out / "regimes3d_reversed.csv",
                  ["pin_at_s0", "L_ee_over_L", "F_first_N_per_m", "first_family", "first_kind",
                   "note"],
                  [(c["pin"], c["end_to_end"], _blank(c["first"]), c["first_family"] or "",
                    c["first_kind"] or "", c["note"]) for c in cpin["reversed"]["spectral"]]),
        write_csv(out / "regimes3d_branch.csv",
                  ["L_ee_over_L", "nonplanar_compression_N", "nonplanar_torque_N_m",
                   "non_planarity_m", "nonplanar_growth_per_s", "planar_compression_N",
                   "planar_growth_per_s"],
                  [(v, _blank_nan(c), _blank_nan(t), _blank_nan(n), _blank_nan(g), pc, pg)
                   for v, c, t, n, g, pc, pg in zip(
                       b.values, b.compression, b.torque, b.non_planarity, b.growth,
                       b.planar_compression, b.planar_growth)]),
        write_csv(out / "regimes3d_filaments.csv",
                  ["rod", "load_param", "multiple_of_onset", "load", "units", "onset_kind",
                   "hopf_rad_s", "motion", "settled", "rotation_hz", "shape_hz",
                   "rotation_over_hopf", "tip_extent_over_L", "nodes", "dt", "t_end",
                   "runtime_s", "failure"],
                  [(c["rod"], c["param"], c["multiple"], c["load"], c["units"], c["onset_kind"],
                    c["hopf_rad_s"], c["motion"], c["settled"], _blank(c["rotation_hz"]),
                    _blank(c["shape_hz"]), _blank(c["rotation_over_hopf"]), c["tip_extent"],
                    c["nodes"], c["dt"], c["t_end"], c["runtime_s"], c["failure"] or "")
                   for c in r["filaments"]["runs"]]),
        write_csv(out / "regimes3d_whirls.csv",
                  *whirl_rows(r["filaments"]["whirls"] + r["swirls"])),
        write_csv(out / "regimes3d_swing.csv", *swing_rows(r["swing"])),
        write_csv(out / "regimes3d_twisted.csv",
                  ["L_ee_over_L", "turns", "F_N_per_m", "kind", "drift_rate_rad_s_per_N_m",
                   "drift_rate_error", "rate_on_grid", "motion", "measured_rate", "nodes",
                   "runtime_s"],
                  [(c["end_to_end"], c["turns"], c["F"], c["kind"], c["drift_rate"],
                    c["drift_rate_error"], c["rate_on_grid"], c["motion"], c["measured_rate"],
                    c["nodes"], c["runtime_s"]) for c in r["twisted"]])]
    return [str(p) for p in paths]


def plot(r: dict, out: Path) -> list[str]:
    """The boundary, the map, one 3D shape per regime, the widest clamped-pinned motion and an
    animation of the first moving regime."""
    from ..plots.threed import animate_3d, plot_boundary_3d, plot_regime_map, plot_shapes_3d
    cases, cpin = r["cases"], r["clamped_pinned"]
    from ..plots.threed import plot_filament_tracks, plot_rest_branch, plot_swirls, plot_whirls
    outputs = [str(plot_boundary_3d(r["curve_rows"], r["cross"], out / "regimes3d_boundary.png")),
               str(plot_rest_branch(r["branch"]["branch"], r["branch"]["limit"],
                                    out / "regimes3d_branch.png")),
               str(plot_filament_tracks(r["filaments"]["runs"], out / "regimes3d_filaments.png")),
               str(plot_whirls(r["filaments"]["whirls"], out / "regimes3d_whirls.png")),
               str(plot_swirls(r["swirls"], cases, out / "regimes3d_swirl.png")),
               str(plot_regime_map(cases, r["thresholds"], out / "regimes3d_map.png"))]
    if r["swing"] and not r["swing"]["failure"]:
        from ..plots.orbit import plot_spatial_branch, plot_spatial_orbit
        sw = r["swing"]
        outputs.append(str(plot_spatial_orbit(
            sw["orbit"], out / "regimes3d_swing.png",
            f"{sw['rod']}, {sw['F']:g} N/m: the swing about the chord")))
        if sw.get("branch"):
            outputs.append(str(plot_spatial_branch(
                sw["branch"], sw["orbit"].fine, sw["F"], out / "regimes3d_swing_branch.png")))
    reps = {}
    for c in cases:
        reps.setdefault(c["regime"], c)
    for regime, c in reps.items():
        if c.get("_shapes") is not None and len(c["_shapes"]):
            outputs.append(str(plot_shapes_3d(
                c["_shapes"][::5], out / f"regimes3d_{regime.replace(' ', '_')}.png",
                f"{regime}: L_ee/L = {c['end_to_end']}, F = {c['F']} N/m")))
    flap = max(cpin["runs"], key=lambda c: c["out_of_plane_max"]
               if np.isfinite(c["out_of_plane_max"]) else -1.0)
    if flap.get("_shapes") is not None and len(flap["_shapes"]):
        outputs.append(str(plot_shapes_3d(
            flap["_shapes"][::5], out / "regimes3d_clamped_pinned.png",
            f"clamped-{flap['pin']}, {flap['regime']}: L_ee/L = {flap['end_to_end']}, "
            f"F = {flap['F']} N/m")))
    moving = [reps[g] for g in ANIMATION_ORDER if g in reps and len(reps[g]["_shapes"])]
    if moving:
        # quick: every third frame (21 frames, ~3 s to write); full: 61 frames at 0.1 s
        c, k = moving[0], r["num"]["animation_every"]
        outputs.append(str(animate_3d(
            c["_shapes"][::k], c["_shape_times"][::k], out / "regimes3d_motion.gif",
            f"{c['regime']}: L_ee/L = {c['end_to_end']}, F = {c['F']} N/m")))
    return outputs


def claims(r: dict) -> list:
    """The claims against the numbers of `compute`; every verdict computed from them."""
    return _claims(r["cases"], r["thresholds"]) + [
        _crossover_claim(r["curve_rows"], r["cross"]), _pinned_claim(r["clamped_pinned"]),
        _reversed_claim(r["clamped_pinned"]), _twisted_claim(r["twisted"]),
        _branch_claim(r["branch"]), whirl_claim(r["filaments"])] + whirl_claims(
            r["filaments"]["whirls"]) + swirl_claims(r["swirls"], r["cases"]) + swing_claims(
                r["swing"])


def _branch_claim(rb: dict) -> Claim:
    """The pitchfork: the non-planar branch ends at the spectral limit, stable where it exists,
    with the planar state unstable there and stable past it."""
    b, limit = rb["branch"], rb["limit"]
    exists = np.isfinite(b.non_planarity)
    last = float(b.values[exists].max()) if exists.any() else None
    ends_at_limit = (last is not None and b.ended_at is not None
                     and last < limit <= b.ended_at)
    stable = bool(np.all(b.growth[exists] < 0.0))
    planar_unstable = bool(np.all(b.planar_growth[exists] > 0.0))
    past = b.values > limit
    planar_stable_past = bool(np.all(b.planar_growth[past] < 0.0))
    ok = ends_at_limit and stable and planar_unstable and planar_stable_past
    numbers = (f"non-planar branch from {b.values.min():g} to {last:g}, merged by "
               f"{b.ended_at}; spectral limit {limit:.5f}; its largest resolved growth "
               f"{np.nanmax(b.growth):.3g} 1/s, the planar one's {np.min(b.planar_growth[exists]):.3g}"
               f" 1/s or more below the limit and {np.max(b.planar_growth[past]):.3g} or less "
               f"above; non-planarity {b.non_planarity[0]:.3f} m at {b.values[0]:g}"
               if last is not None else "no non-planar state found")
    return Claim(
        "The unloaded clamped rod's rest states over L_ee/L form a supercritical pitchfork: "
        "below the load-free out-of-plane limit the planar state is unstable and a stable "
        "non-planar state exists; above it the planar state is stable",
        "not in the paper (planar states only)", "-",
        numbers + f" (Chebyshev degree {b.degree}, stability on {b.nodes} points, "
        f"{rb['runtime_s']:.1f} s)", "confirmed" if ok else "refuted",
        "followed by the Chebyshev 3D statics from the lowest slack up; the stability is the "
        "Chebyshev 3D pencil about each state, its neutral turn about the chord left out")


def _numbers(r: dict) -> dict:
    def plain(row):
        return {k: v for k, v in row.items() if not k.startswith("_")}
    cpin = r["clamped_pinned"]
    return {"map": [plain(c) for c in r["cases"]], "thresholds": r["thresholds"],
            "numerics": r["num"],
            "boundary": {"rows": r["curve_rows"],
                         "crossover": {k: v for k, v in r["cross"].items() if k != "rows"},
                         "runtime_s": r["boundary"]["runtime_s"]},
            "clamped_pinned": {"spectral": cpin["spectral"],
                               "runs": [plain(c) for c in cpin["runs"]],
                               "reversed": {"spectral": cpin["reversed"]["spectral"],
                                            "runs": [plain(c) for c in
                                                     cpin["reversed"]["runs"]]},
                               "runtime_s": cpin["runtime_s"]},
            "twisted": r["twisted"], "swirls": r["swirls"], "swing": _swing_numbers(r["swing"]),
            "branch": {**r["branch"]["branch"].to_dict(), "limit": r["branch"]["limit"],
                       "runtime_s": r["branch"]["runtime_s"]},
            "filaments": {"onsets": r["filaments"]["onsets"],
                          "runs": [plain(c) for c in r["filaments"]["runs"]],
                          "cycles": r["filaments"]["cycles"],
                          "whirls": r["filaments"]["whirls"],
                          "runtime_s": r["filaments"]["runtime_s"]}}


def _swing_numbers(swing: dict | None) -> dict | None:
    """The swing's JSON: the cycle's numbers (`SpatialOrbit.to_dict`) and its branch rows."""
    if not swing:
        return None
    out = {k: v for k, v in swing.items() if k not in ("orbit", "branch")}
    if "orbit" in swing:
        out["orbit"] = swing["orbit"].to_dict()
    cols, rows = swing_rows(swing)
    out["rows"] = [dict(zip(cols, (float(x) for x in row))) for row in rows]
    if swing.get("branch"):
        out["stopped"] = {k: b.stopped for k, b in swing["branch"].items()}
    return out


def run(quick: bool, out: Path, workers: int = 2) -> dict:
    """Stability boundary of both families, regime map, thresholds, representative 3D shapes
    (and, in full mode, an animation); returns numbers and claims."""
    t_all = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    r = compute(quick, workers)
    return {"name": NAME, "claims": claims(r), "numbers": _numbers(r),
            "outputs": write(r, out) + plot(r, out), "notes": [],
            "runtime_s": time.perf_counter() - t_all}


def _blank(v):
    """CSV cell: empty for a missing number (e.g. no error estimate of the second family)."""
    return "" if v is None else v


def _blank_nan(v):
    """CSV cell: empty past the end of a branch."""
    return "" if not np.isfinite(v) else float(v)


# the animated motion: the most three-dimensional regime the map shows
ANIMATION_ORDER = ("swirl-flip", "swirling", "whirling", "non-planar-periodic",
                   "quasi-periodic", "irregular", "planar-beating")


def _crossover_claim(rows, cross) -> Claim:
    pts = "; ".join(f"{r['end_to_end']:g}: {r['first']} {r['kind']} {r['value']:.4f}"
                    for r in rows)
    if cross.get("end_to_end") is None:
        return Claim("Which family loses stability first changes at one L_ee/L",
                     "not in the paper (planar perturbations only)", "-", pts, "not checked",
                     cross.get("error", ""))
    return Claim(
        "Which family loses stability first changes at one L_ee/L: out of plane (drift) below "
        "it, in plane (fold) above it",
        "not in the paper (planar perturbations only)", "-",
        f"crossover L_ee/L = {cross['end_to_end']:.4f} +- {cross['half_width']:.1e} at "
        f"F = {cross['F']:.3f} N/m (bisection of the sign of F_out - F_in, i.e. of the slow "
        f"out-of-plane growth at the fold, in "
        f"[{cross['bracket'][0]:.5g}, {cross['bracket'][1]:.5g}]); first losses: {pts}",
        "confirmed", "the out-of-plane drift curve ends on the fold curve at the crossover: "
        "above it the planar branch folds before any out-of-plane eigenvalue crosses.  The sign "
        f"is taken {FOLD_GAP:g} N/m below the fold (closer, the branch continuation is not "
        "reliable); the drift approaches the fold steeply, so the exact coincidence lies "
        "slightly above (at 0.7548 the drift is still 3e-4 to 1e-3 N/m below the fold)")


def _claims(cases, crit) -> list:
    by_e = {}
    for c in cases:
        by_e.setdefault(c["end_to_end"], []).append(c)
    agree, total, text = 0, 0, []
    for row in crit:
        e, v = row["end_to_end"], row["value"]
        if v is None:
            continue
        for c in by_e.get(e, []):
            if c["regime"] == "failed":
                continue
            total += 1
            # below the first loss (either family) the planar state is expected to survive
            expected_still = c["F"] < v
            still = at_rest(c)
            swirl_expected = row["family"] == "out-of-plane" and row["kind"] == "drift" \
                and c["F"] > v and c["F"] < (row["other"].get("value") or np.inf)
            ok = (still == expected_still) and (not swirl_expected or c["regime"] in ROTATING)
            agree += ok
        text.append(f"{e}: first loss {row['family']} {row['kind']} at {v:.4f} N/m")
    swirls = [f"({c['end_to_end']}, {c['F']}): {c['regime']} at {c['frequency_hz']:.3f} Hz"
              for c in cases if c["regime"] in ROTATING]
    return [
        Claim("The planar buckled state first loses stability out of its plane at large slack "
              "(a drift: steady rotation about the chord), in its plane (fold) at small slack",
              "not in the paper (planar perturbations only); PRE 2021 reports swirling",
              "; ".join(swirls) or "no swirling run", "; ".join(text),
              "confirmed" if total and agree == total else "partly",
              f"{agree}/{total} runs match the spectral prediction (at rest below the first "
              f"loss, turning about the chord between an out-of-plane drift and the in-plane "
              f"fold)"),
    ]


if __name__ == "__main__":  # pragma: no cover
    import argparse
    import json
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", default="out/regimes3d")
    a = ap.parse_args()
    res = run(a.quick, Path(a.out))
    print(json.dumps({k: v for k, v in res.items() if k != "claims"}, indent=1, default=str))
    print(json.dumps(res["claims"], indent=1, default=str))
