"""Study 4, harmonics of the beating (paper Fig. 4): FFT of the mid-span shear force.

Physics: at |F| = 15 N/m and L_ee/L = 0.7 and 0.9, with Stokes and Morrison drag, the spectrum of
the in-plane shear force f1(L/2, t) over the steady part of the run (Hann window).  The paper's
claim: higher harmonics are damped more by Morrison drag.  Measured here by the ratio of the
largest harmonic peak above the fundamental (k f0, k = 2..6, +-0.3 f0) to the fundamental's,
and by the fraction of the signal's power outside +-0.3 f0 of the fundamental.  Runs shared with
the shapes study (same numerics).
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ..files import write_csv
from .common import Claim, RunCache, beating_runs
from .shapes import numerics

NAME = "harmonics"


def harmonic_content(t, sig, f0):
    """(freq, |FFT|, ratio of the largest harmonic 2..6 to the fundamental, power fraction
    outside the fundamental's +-0.3 f0 band)."""
    x = sig - sig.mean()
    w = np.hanning(x.size)
    mag = np.abs(np.fft.rfft(x * w))
    freq = np.fft.rfftfreq(x.size, t[1] - t[0])
    band = lambda fc: (freq > fc - 0.3 * f0) & (freq < fc + 0.3 * f0)
    a1 = mag[band(f0)].max()
    harm = max(mag[band(k * f0)].max() for k in range(2, 7) if (k + 0.3) * f0 < freq[-1])
    p = mag ** 2
    outside = 1.0 - p[band(f0)].sum() / p[1:].sum()
    return freq, mag, float(harm / a1), float(outside)


SLACKS = (0.9, 0.7)


def compute(quick: bool, workers: int = 2, cache: RunCache | None = None) -> dict:
    """The harmonic content of the mid-span shear force of each steady beat at 15 N/m."""
    t_all = time.perf_counter()
    num = numerics(quick)
    cases = [(e, 15.0, d, num["nodes"], num["dt"], num["t_end"]) for d in ("stokes", "morrison")
             for e in SLACKS]
    content = []
    for r in beating_runs(cases, workers, cache):
        if r.steady_from is None:
            content.append({"end_to_end": r.end_to_end, "drag": r.drag, "f0": None})
            continue
        i0 = int(np.searchsorted(r.t, r.steady_from))
        t, sig = r.t[i0:], r.shear[i0:]
        freq, mag, ratio, outside = harmonic_content(t, sig, r.frequency_hz)
        content.append({"end_to_end": r.end_to_end, "drag": r.drag, "f0": r.frequency_hz,
                        "freq": freq, "mag": mag, "ratio": ratio, "outside": outside,
                        "t": t[-min(t.size, 300):], "sig": sig[-min(t.size, 300):]})
    return {"content": content, "runtime_s": time.perf_counter() - t_all}


def _outside(r: dict) -> dict:
    return {(c["end_to_end"], c["drag"]): c["outside"] for c in r["content"] if c["f0"]}


def claims(r: dict) -> list[dict]:
    """Morrison against Stokes harmonic power at each slack; the verdict computed from it."""
    out = _outside(r)
    both = [e for e in SLACKS if (e, "morrison") in out and (e, "stokes") in out]
    ok = [out[(e, "morrison")] < out[(e, "stokes")] for e in both]
    text = "; ".join(f"{e}: harmonic power S {out[(e, 'stokes')]:.3f}, "
                     f"M {out[(e, 'morrison')]:.3f}" for e in both)
    verdict = "confirmed" if ok and all(ok) else ("partly" if any(ok) else "refuted")
    return [Claim("Higher harmonics are damped more by Morrison than by Stokes drag",
                  "Fig. 4 (qualitative)", text, "-", verdict,
                  "fraction of the shear-force power outside the fundamental's band").as_dict()]


def write(r: dict, out: Path) -> list[str]:
    rows = [(c["end_to_end"], c["drag"], c["f0"], c.get("ratio"), c.get("outside"),
             "" if c["f0"] else "not steady") for c in r["content"]]
    return [str(write_csv(out / "harmonics.csv", ["L_ee_over_L", "drag", "f0_hz",
                                                  "max_harmonic_over_f0",
                                                  "power_fraction_outside_f0", "note"], rows))]


def run(quick: bool, out: Path, workers: int = 2, cache: RunCache | None = None) -> dict:
    t_all = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    r = compute(quick, workers, cache)
    from ..plots.studies import plot_harmonics
    png = plot_harmonics([c for c in r["content"] if c["f0"]], out / "harmonics.png")
    numbers = {str((c["end_to_end"], c["drag"])): (c["ratio"], c["outside"])
               for c in r["content"] if c["f0"]}
    return {"name": NAME, "claims": claims(r), "numbers": numbers,
            "outputs": write(r, out) + [str(png)], "runtime_s": time.perf_counter() - t_all}
