"""What a 3D motion is: rest, planar beating, whirling, swirling, swirl flips, quasi-periodic, irregular.

The classifier reads the track of a few material points of the centreline (the mid-span first)
over the last part of a run, in the frame whose e3 axis is the rod's axis: the chord of a rod
held at both ends, the clamp's tangent of a cantilever.  It uses the shape only, never a
body-frame force (the force at a material point is steady in a whirl).  Its decisions, in order:

1. **rest**: no coordinate of any point moves by more than `REST_TOL` L over the window; or
   (not settled) the excursion over the window's second half is below `DECAY_RATIO` of the
   first's: a motion decaying towards rest.
2. **planar**: every point stays in one plane through the axis; the plane is the principal
   direction of the points' cross-plane coordinates (the neutral rotation about the chord may
   have turned it), and the test is the largest distance from it against `PLANAR_TOL` times the
   largest distance from the axis.
3. **rotation about the axis**: the swirl angle Theta(t) sums the points' angle increments
   between samples, weighted by their distances from the axis (it stays defined when one point
   passes through the axis).  Its reversals are the turning points of Theta that are preceded and
   followed by at least `FLIP_ANGLE` (half a turn) of travel:

   * one reversal or more: **swirl-flip** (count, times, mean interval, the twist around a flip);
   * none, and at least half a net turn: **whirling** when the motion is a rigid rotation (each
     point's distance from the axis and the angular rate steady to `RIGID_TOL`: a relative
     equilibrium), else **swirling** (the shape changes while it turns);
4. otherwise, and for a planar motion, the regularity of the shape signal (its leading principal
   component, in the turning frame for a rotation) decides between periodic (**planar-beating**,
   or **non-planar-periodic** for a swing or flap out of one plane), **quasi-periodic** (two
   incommensurate frequencies and their combinations fit it) and **irregular**.

`settled` is False when the label may still change with a longer run: the out-of-plane part of a
planar motion grows between the window's halves, or the amplitude (or, out of the plane, the
distance from the principal plane) changes between them by more than `DRIFT_TOL`.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["MOTIONS", "Motion", "Flips", "classify_motion", "regularity"]

#: labels, in the order of the decisions above
MOTIONS = ("rest", "planar-beating", "non-planar-periodic", "whirling", "swirling", "swirl-flip",
           "quasi-periodic", "irregular")

#: motion smaller than this fraction of L over the window is rest
REST_TOL = 1e-6
#: out-of-plane distance, relative to the largest distance from the axis, of a planar motion
PLANAR_TOL = 1e-3
#: swirl-angle travel (rad) on both sides of a turning point that makes it a reversal
FLIP_ANGLE = np.pi
#: relative spread of the radii and of the angular rate of a rigid rotation (whirl)
RIGID_TOL = 2e-2
#: relative rms misfit of a periodic (or a two-frequency quasi-periodic) fit
PERIODIC_TOL = 2e-2
#: relative change of the amplitude between the halves of the window of a settled motion
DRIFT_TOL = 5e-2
#: excursion ratio (second half / first) below which a motion is decaying towards rest
DECAY_RATIO = 0.5


@dataclass(frozen=True)
class Flips:
    """Reversals of the swirl direction.

    Attributes
    ----------
    count : int
    times : ndarray
        Times (s) of the reversals (turning points of the swirl angle).
    mean_interval_s : float or None
        Mean time between reversals (None with a single one).
    interval_spread : float or None
        Standard deviation of the intervals over their mean (0 for periodic flips).
    turns_between : ndarray
        Swirl turns (signed) of each stretch between reversals.
    twist_t, twist : ndarray
        Time from the first reversal (s) and the twist rate k3 at mid-span (rad/m) within half
        a mean interval (or the window) of it; empty when no twist was recorded.
    """

    count: int
    times: np.ndarray
    mean_interval_s: float | None
    interval_spread: float | None
    turns_between: np.ndarray
    twist_t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    twist: np.ndarray = field(default_factory=lambda: np.zeros(0))

    def to_dict(self) -> dict:
        out = {"count": self.count, "times": [float(x) for x in self.times],
               "mean_interval_s": self.mean_interval_s, "interval_spread": self.interval_spread,
               "turns_between": [float(x) for x in self.turns_between]}
        if self.twist.size:
            out["twist_at_flip"] = float(np.interp(0.0, self.twist_t, self.twist))
            out["twist_range"] = [float(self.twist.min()), float(self.twist.max())]
        return out


@dataclass(frozen=True)
class Motion:
    """What a run's motion is (`classify_motion`).

    Attributes
    ----------
    label : str
        One of `MOTIONS`.
    planar : bool
        The points stay in one plane through the axis (a rest shape: it is planar).
    settled : bool
        False when a longer run may change the label (see the module's notes).
    frequencies : dict
        In Hz, from the shape: ``shape`` (the leading principal component; in the turning frame
        for a rotation), ``rotation`` (mean turning rate about the axis / 2 pi, signed: positive
        counter-clockwise seen from +e3), ``second`` (the other frequency of a quasi-periodic
        motion).  Absent where they do not apply.
    turns : float
        Net turns of the swirl angle over the window (signed).
    non_planarity : float
        Largest distance (m) of a point from the motion's principal plane through the axis.
    out_of_plane_growth : float
        Growth rate (1/s) of the out-of-plane distance between the window's halves (0 when it
        is at round-off).
    amplitude : float
        Half the largest peak-to-peak excursion of a point's coordinate (m).
    amplitude_ratio : float
        That excursion over the window's second half against its first: below 1 a motion that
        decays (towards rest, say), above 1 one that grows.
    misfit : float
        Relative rms misfit of the periodic fit of the shape signal (NaN where none was made).
    flips : Flips or None
    window : tuple of float
        Start and end time (s) of what was classified.
    """

    label: str
    planar: bool
    settled: bool
    frequencies: dict
    turns: float
    non_planarity: float
    out_of_plane_growth: float
    amplitude: float
    amplitude_ratio: float
    misfit: float
    flips: Flips | None
    window: tuple

    def to_dict(self) -> dict:
        """The ``motion_detail`` object of `rodstab simulate`'s JSON."""
        return {"label": self.label, "planar": self.planar, "settled": self.settled,
                "frequencies_hz": {k: float(v) for k, v in self.frequencies.items()},
                "turns": float(self.turns), "non_planarity": float(self.non_planarity),
                "out_of_plane_growth": float(self.out_of_plane_growth),
                "amplitude": float(self.amplitude),
                "amplitude_ratio": float(self.amplitude_ratio),
                "misfit": None if not np.isfinite(self.misfit) else float(self.misfit),
                "flips": None if self.flips is None else self.flips.to_dict(),
                "window": [float(w) for w in self.window]}


def classify_motion(t, points, length: float, *, twist=None, start: float = 0.5) -> Motion:
    """Classify the motion of a run from the track of a few centreline points.

    Parameters
    ----------
    t : array_like, shape (n,)
        Uniformly sampled times (s).
    points : array_like, shape (n, m, 3)
        Positions (m) of m material points in the frame whose e3 axis is the rod's axis
        (through the origin); more than one point lets a rigid rotation be told from a changing
        shape.
    length : float
        Rod length L (m), the scale of `REST_TOL`.
    twist : array_like, shape (n,), optional
        Twist rate k3 at mid-span (rad/m), kept around the first swirl reversal.
    start : float
        Fraction of the run before the classified window (default: its second half).

    Returns
    -------
    Motion
    """
    t = np.asarray(t, float)
    p = np.asarray(points, float)
    if p.ndim == 2:
        p = p[:, None, :]
    w = t >= t[0] + start * (t[-1] - t[0])
    t, p = t[w], p[w]
    if t.size < 16:
        raise ValueError("classify_motion: fewer than 16 samples in the window")
    window = (float(t[0]), float(t[-1]))
    excursion = float(np.max(np.ptp(p, axis=0)))
    cross = p[:, :, :2]
    offset, plane_growth = _out_of_plane(t, cross)
    reach = float(np.max(np.hypot(cross[..., 0], cross[..., 1])))
    planar = offset <= PLANAR_TOL * max(reach, 1e-300)
    ratio = _amplitude_ratio(p)
    base = dict(planar=bool(planar), non_planarity=offset, out_of_plane_growth=plane_growth,
                amplitude=0.5 * excursion, amplitude_ratio=ratio, window=window)
    if excursion < REST_TOL * length:
        return Motion(label="rest", settled=True, frequencies={}, turns=0.0, misfit=np.nan,
                      flips=None, **base)
    if ratio < DECAY_RATIO:
        return Motion(label="rest", settled=False, frequencies={}, turns=0.0, misfit=np.nan,
                      flips=None, **base)
    # a planar motion whose out-of-plane part grows will leave the plane; a non-planar one whose
    # distance from the plane changes is still on its way
    drift = max(abs(ratio - 1.0), 0.0 if planar else
                abs(np.expm1(plane_growth * 0.5 * (window[1] - window[0]))))
    theta = swirl_angle(t, cross)
    turns = float((theta[-1] - theta[0]) / (2 * np.pi))
    pivots = _reversals(theta, FLIP_ANGLE)
    if not planar and pivots.size:
        flips = _flips(t, theta, pivots, twist if twist is None else np.asarray(twist)[w])
        rate = (theta[-1] - theta[0]) / (2 * np.pi * (t[-1] - t[0]))
        return Motion(label="swirl-flip", settled=drift <= DRIFT_TOL, turns=turns,
                      frequencies={"rotation": float(rate)}, misfit=np.nan, flips=flips, **base)
    if not planar and abs(turns) >= 0.5:
        rate = (theta[-1] - theta[0]) / (2 * np.pi * (t[-1] - t[0]))
        turned = _turn(cross, -theta)
        freq = {"rotation": float(rate)}
        if _rigid(t, cross, theta):
            return Motion(label="whirling", settled=drift <= DRIFT_TOL, turns=turns,
                          frequencies=freq, misfit=0.0, flips=None, **base)
        signal = _leading_component(np.concatenate([turned, p[:, :, 2:]], axis=2))
        reg = regularity(t, signal)
        if reg["shape"] is not None:
            freq["shape"] = reg["shape"]
        return Motion(label="swirling", settled=drift <= DRIFT_TOL, turns=turns, frequencies=freq,
                      misfit=reg["misfit"] if reg["shape"] is not None else np.nan, flips=None,
                      **base)
    reg = regularity(t, _leading_component(p))
    freq = {k: reg[k] for k in ("shape", "second") if reg[k] is not None}
    label = reg["kind"]
    if label == "periodic":
        label = "planar-beating" if planar else "non-planar-periodic"
    settled = drift <= DRIFT_TOL and not (planar and plane_growth > 0)
    return Motion(label=label, settled=bool(settled), turns=turns, frequencies=freq,
                  misfit=reg["misfit"], flips=None, **base)


def swirl_angle(t: np.ndarray, cross: np.ndarray) -> np.ndarray:
    """Swirl angle (rad) about the axis from the cross-plane coordinates (n, m, 2): the sum of
    the points' angle increments between samples, each weighted by the product of its distances
    from the axis (a point passing through the axis weighs nothing), exact for a rigid turn."""
    a, b = cross[:-1], cross[1:]
    turn = np.arctan2(a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0],
                      a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1])
    weight = np.hypot(a[..., 0], a[..., 1]) * np.hypot(b[..., 0], b[..., 1])
    step = np.sum(weight * turn, axis=1) / np.maximum(np.sum(weight, axis=1), 1e-300)
    return np.concatenate([[0.0], np.cumsum(step)])


def regularity(t: np.ndarray, signal: np.ndarray, *, harmonics: int = 12) -> dict:
    """Whether a scalar signal is periodic, quasi-periodic or irregular.

    A sum of harmonics of its dominant frequency f1 is fitted by least squares; a relative rms
    misfit below `PERIODIC_TOL` makes it periodic.  Otherwise the residual's own dominant
    frequency f2 is tried: a ratio f2 / f1 near p / q with q <= 4 means a longer period (f1 / q:
    a period doubling, say), refitted as periodic; else the combinations m f1 + n f2 (|m|, |n|
    <= 4) are fitted, and a misfit below `PERIODIC_TOL` makes it quasi-periodic.

    Returns
    -------
    dict
        ``kind`` (``periodic``, ``quasi-periodic``, ``irregular``), ``shape`` (the base
        frequency, Hz; for a period doubling f1 / q), ``second`` (f2 of a quasi-periodic
        signal, else None), ``misfit``.
    """
    from .analysis import dominant_frequency
    x = np.asarray(signal, float) - np.mean(signal)
    tt = t - t[0]
    nyquist = 0.5 / (t[1] - t[0])
    f1 = dominant_frequency(t, x)
    if f1 is None:
        return {"kind": "irregular", "shape": None, "second": None, "misfit": 1.0}
    misfit = _fit(tt, x, [k * f1 for k in range(1, harmonics + 1) if k * f1 < nyquist])[0]
    if misfit <= PERIODIC_TOL:
        return {"kind": "periodic", "shape": f1, "second": None, "misfit": misfit}
    residual = _fit(tt, x, [k * f1 for k in range(1, harmonics + 1) if k * f1 < nyquist])[1]
    f2 = dominant_frequency(t, residual)
    if f2 is None:
        return {"kind": "irregular", "shape": f1, "second": None, "misfit": misfit}
    for q in (2, 3, 4):
        if abs(q * f2 / f1 - round(q * f2 / f1)) < 2e-2:
            base, sub = _refined(tt, x, f1 / q, q * harmonics, nyquist)
            if sub <= PERIODIC_TOL:
                return {"kind": "periodic", "shape": base, "second": None, "misfit": sub}
    combos = sorted({abs(m * f1 + n * f2) for m in range(0, 5) for n in range(-4, 5)
                     if (m, n) != (0, 0)} - {0.0})
    qp = _fit(tt, x, [f for f in combos if f < nyquist and f > 0.25 / tt[-1]])[0]
    if qp <= PERIODIC_TOL:
        return {"kind": "quasi-periodic", "shape": f1, "second": f2, "misfit": qp}
    return {"kind": "irregular", "shape": f1, "second": None, "misfit": min(misfit, qp)}


def _refined(tt, x, guess: float, harmonics: int, nyquist: float) -> tuple[float, float]:
    """Base frequency near ``guess`` (within 1 %) that minimises the misfit of its harmonics,
    and that misfit: the dominant frequency of a period-doubled signal is biased by the
    subharmonic its fit leaves out."""
    from scipy.optimize import minimize_scalar

    def misfit(f):
        return _fit(tt, x, [k * f for k in range(1, harmonics + 1) if k * f < nyquist])[0]

    res = minimize_scalar(misfit, bounds=(0.99 * guess, 1.01 * guess), method="bounded",
                          options={"xatol": 1e-10 * guess})
    return (float(res.x), float(res.fun)) if res.fun < misfit(guess) else (guess, misfit(guess))


def _fit(tt: np.ndarray, x: np.ndarray, freqs) -> tuple[float, np.ndarray]:
    """Relative rms misfit and residual of a least-squares fit of a constant and cos/sin at
    ``freqs`` (Hz)."""
    w = 2 * np.pi * np.asarray(list(freqs), float)
    A = np.column_stack([np.ones_like(tt), np.cos(np.outer(tt, w)), np.sin(np.outer(tt, w))])
    coef = np.linalg.lstsq(A, x, rcond=None)[0]
    res = x - A @ coef
    return float(np.linalg.norm(res) / max(np.linalg.norm(x), 1e-300)), res


def _out_of_plane(t: np.ndarray, cross: np.ndarray) -> tuple[float, float]:
    """Largest distance (m) of the points from their principal plane through the axis, and its
    growth rate (1/s) between the window's halves."""
    from .sim.kinematics import principal_plane
    minor = cross @ principal_plane(cross)[0]        # (n, m) distances from the plane
    dist = np.max(np.abs(minor), axis=1)
    n = dist.size
    a, b = float(np.max(dist[: n // 2])), float(np.max(dist[n // 2:]))
    scale = float(np.max(np.abs(cross)))
    growth = 0.0
    if min(a, b) > 1e-12 * max(scale, 1e-300):
        growth = float(np.log(b / a) / (0.5 * (t[-1] - t[0])))
    return float(dist.max()), growth


def _amplitude_ratio(p: np.ndarray) -> float:
    """Largest peak-to-peak excursion of a coordinate over the window's second half against its
    first."""
    n = p.shape[0]
    a = float(np.max(np.ptp(p[: n // 2], axis=0)))
    b = float(np.max(np.ptp(p[n // 2:], axis=0)))
    return b / max(a, 1e-300)


def _reversals(theta: np.ndarray, threshold: float) -> np.ndarray:
    """Indices of the turning points of ``theta`` with at least ``threshold`` of travel before
    and after them (a zigzag filter: the window's start is not a turning point)."""
    pivots = []
    direction, lo, hi = 0, 0, 0         # direction of travel; running extremes since the last pivot
    for i in range(1, theta.size):
        if theta[i] > theta[hi]:
            hi = i
        if theta[i] < theta[lo]:
            lo = i
        if direction >= 0 and theta[hi] - theta[i] >= threshold:
            if direction > 0:
                pivots.append(hi)
            direction, lo = -1, i
        elif direction <= 0 and theta[i] - theta[lo] >= threshold:
            if direction < 0:
                pivots.append(lo)
            direction, hi = 1, i
    return np.asarray(pivots, int)


def _flips(t, theta, pivots, twist) -> Flips:
    times = t[pivots]
    gaps = np.diff(times)
    mean = float(np.mean(gaps)) if gaps.size else None
    spread = float(np.std(gaps) / np.mean(gaps)) if gaps.size > 1 else (0.0 if gaps.size else None)
    marks = np.concatenate([[0], pivots, [theta.size - 1]])
    between = np.diff(theta[marks]) / (2 * np.pi)
    tw_t, tw = np.zeros(0), np.zeros(0)
    if twist is not None:
        half = 0.5 * (mean if mean is not None else t[-1] - t[0])
        near = np.abs(t - times[0]) <= half
        tw_t, tw = t[near] - times[0], np.asarray(twist, float)[near]
    return Flips(count=int(pivots.size), times=times, mean_interval_s=mean,
                 interval_spread=spread, turns_between=between, twist_t=tw_t, twist=tw)


def _turn(cross: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Cross-plane coordinates (n, m, 2) turned by ``angle`` (n,) about the axis."""
    c, s = np.cos(angle)[:, None], np.sin(angle)[:, None]
    x, y = cross[..., 0], cross[..., 1]
    return np.stack([c * x - s * y, s * x + c * y], axis=2)


def _rigid(t: np.ndarray, cross: np.ndarray, theta: np.ndarray) -> bool:
    """A rigid rotation: every point's distance from the axis and the angular rate steady."""
    r = np.hypot(cross[..., 0], cross[..., 1])
    big = r.mean(axis=0) > 1e-3 * r.max()
    radii = np.max(np.std(r[:, big], axis=0) / r[:, big].mean(axis=0))
    omega = np.gradient(theta, t)
    return bool(radii <= RIGID_TOL and np.std(omega) <= RIGID_TOL * abs(np.mean(omega)))


def _leading_component(p: np.ndarray) -> np.ndarray:
    """Time coefficient of the leading principal component of the points' coordinates."""
    flat = p.reshape(p.shape[0], -1)
    flat = flat - flat.mean(axis=0)
    u, s, _ = np.linalg.svd(flat, full_matrices=False)
    return u[:, 0] * s[0]
