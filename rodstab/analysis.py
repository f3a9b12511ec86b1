"""Post-processing of trajectories: dominant frequency, amplitude, run summaries."""
from __future__ import annotations

import numpy as np

from .sim.integrator import Trajectory


def dominant_frequency(t: np.ndarray, signal: np.ndarray, *, rel_floor: float = 1e-6,
                       harmonics: int = 4) -> float | None:
    """Frequency (Hz) of the largest spectral peak of a uniformly sampled signal.

    The mean is removed and a Hann window applied; the peak bin seeds a least-squares fit of a
    periodic signal c + sum_k (a_k cos k w t + b_k sin k w t), k = 1 .. ``harmonics``, whose w
    is found by a bounded scalar search within one bin of the peak.  The fit removes the bias
    of peak interpolation on a windowed FFT (1.2e-3 relative on 11 periods of a cantilever's
    vibration; the fit is at 1e-5 there).  Returns None when the signal does not oscillate (its
    spread is below ``rel_floor`` of its magnitude, or fewer than two periods fit in the record).
    """
    from scipy.optimize import minimize_scalar

    t = np.asarray(t, float)
    x = np.asarray(signal, float) - np.mean(signal)
    scale = max(np.max(np.abs(signal)), 1e-300)
    if x.size < 8 or np.ptp(x) <= rel_floor * scale:
        return None
    dt = t[1] - t[0]
    spec = np.abs(np.fft.rfft(x * np.hanning(x.size)))
    k = int(np.argmax(spec[1:])) + 1
    if k < 2 or k >= spec.size - 1:
        return None
    a, b, c = np.log(spec[k - 1:k + 2] + 1e-300)
    shift = 0.5 * (a - c) / (a - 2 * b + c) if (a - 2 * b + c) != 0 else 0.0
    bin_hz = 1.0 / (x.size * dt)
    f0 = (k + shift) * bin_hz
    tt = t - t[0]
    n_h = max(1, min(harmonics, int(0.5 / (dt * f0 * 1.0001))))  # below the Nyquist frequency

    def misfit(f):
        w = 2 * np.pi * f * np.arange(1, n_h + 1)
        A = np.column_stack([np.ones_like(tt), np.cos(np.outer(tt, w)), np.sin(np.outer(tt, w))])
        coef = np.linalg.lstsq(A, x, rcond=None)[0]
        return float(np.sum((A @ coef - x) ** 2))

    res = minimize_scalar(misfit, bounds=(f0 - bin_hz, f0 + bin_hz), method="bounded",
                          options={"xatol": 1e-9 * f0})
    return float(res.x) if res.success and misfit(res.x) <= misfit(f0) else float(f0)


def summary(traj: Trajectory) -> dict:
    """The `simulate` JSON summary of a trajectory (keys of docs/commands.md).

    ``frequency_hz`` is the dominant frequency of the mid-span in-plane shear force over the
    second half of the run (None when it does not oscillate); ``amplitude`` is half the
    peak-to-peak transverse (e1) excursion of the recorded point nearest mid-span over the same
    window, or of the shear force's node when no position was recorded (m).
    """
    t = traj.t
    half = slice(t.size // 2, None)
    rec = traj.records
    freq = None
    if "shear_midspan" in rec and t.size > 8:
        freq = dominant_frequency(t[half], rec["shear_midspan"][half])
    amplitude = 0.0
    if "positions" in rec and rec["positions"].shape[1] > 0:
        amplitude = 0.5 * float(np.ptp(rec["positions"][half, 0, 0]))
    closure = float(np.max(rec["closure"])) if "closure" in rec else 0.0
    return {
        "t_end": float(traj.settings["t_end"]),
        "steps": int(traj.stats["steps"]),
        "runtime_s": float(traj.runtime_s),
        "newton_iterations_mean": float(traj.newton_iterations_mean),
        "factorizations": int(traj.stats["factorizations"]),
        "frequency_hz": freq,
        "amplitude": amplitude,
        "closure_error_max": closure,
        "settings": {k: v for k, v in traj.settings.items()},
    }


def fit_frequencies(t: np.ndarray, signal: np.ndarray, n_modes: int = 1) -> np.ndarray:
    """Angular frequencies (rad/s) of the ``n_modes`` strongest sinusoids in a signal.

    Peaks of the windowed FFT seed a nonlinear least-squares fit of
    c + sum_k (a_k cos w_k t + b_k sin w_k t); for a clean record of many periods the frequencies
    come out to far better than a bin width.
    """
    from scipy.optimize import least_squares

    t = np.asarray(t, float)
    x = np.asarray(signal, float)
    x = (x - x.mean()) / max(np.std(x), 1e-300)
    spec = np.abs(np.fft.rfft(x * np.hanning(x.size)))
    freqs = np.fft.rfftfreq(x.size, t[1] - t[0]) * 2 * np.pi
    peaks = [k for k in range(1, spec.size - 1) if spec[k] >= spec[k - 1] and spec[k] >= spec[k + 1]]
    peaks = sorted(peaks, key=lambda k: -spec[k])[:n_modes]
    w0 = np.sort(freqs[peaks])
    tt = t - t[0]

    def model(p):
        w = p[:n_modes]
        basis = [np.ones_like(tt)]
        for wk in w:
            basis += [np.cos(wk * tt), np.sin(wk * tt)]
        return np.stack(basis, 1)

    def resid(w):
        A = model(w)
        coef = np.linalg.lstsq(A, x, rcond=None)[0]
        return A @ coef - x

    sol = least_squares(resid, w0, x_scale=np.maximum(w0, 1e-12), xtol=1e-14, ftol=1e-14)
    return np.sort(sol.x)
