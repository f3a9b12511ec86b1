"""Figures of the reproduction studies (`rodstab.studies`); one function per figure."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..drag import DRAG_LAWS
from .style import style as _plt

#: one colour per drag law across the studies' figures
DRAG_COLORS = {"stokes": "C3", "morrison": "C2", "none": "C0"}


def _save(fig, path) -> Path:
    path = Path(path)
    fig.tight_layout()
    fig.savefig(path)
    import matplotlib.pyplot as plt
    plt.close(fig)
    return path


def plot_beck(td: dict, k: float, exact: float, ramp: dict, path) -> Path:
    """Growth rate^2 of the probes against P (EI/L^2) per grid, and the ramp's sliding rates."""
    plt = _plt()
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.8))
    for n, o in td.items():
        p = np.array([pr.value / k for pr in o.probes])
        s = np.array([pr.growth_rate for pr in o.probes])
        ax[0].plot(p, np.sign(s) * s ** 2, "o", label=f"{n} nodes: P_cr = {o.value / k:.4f}")
    ax[0].axvline(exact, color="k", lw=0.8, label=f"exact {exact:.4f}")
    ax[0].set_xlabel("$P L^2/EI$")
    ax[0].set_ylabel(r"sign($\sigma$) $\sigma^2$ (1/s$^2$)")
    ax[0].legend(fontsize=7)
    ax[0].set_title("fixed-load probes")
    rows = ramp["rows"]
    if rows.size:
        ax[1].plot(rows[:, 0], rows[:, 1], ".-", label="sliding-window rate")
    ax[1].axvline(exact, color="k", lw=0.8)
    if ramp["value"] is not None:
        ax[1].axvline(ramp["value"], color="C3", ls="--", label=f"ramp estimate {ramp['value']:.3f}")
    ax[1].set_xlabel("$P(t) L^2/EI$")
    ax[1].set_ylabel(r"$\sigma$ (1/s)")
    ax[1].legend(fontsize=7)
    ax[1].set_title("slowly ramped load (paper's protocol)")
    return _save(fig, path)


def plot_boundary(curve_x, curves: dict, points: list, path) -> Path:
    """F_cr against L_ee/L: spectral curves, time-domain points, and relative differences."""
    plt = _plt()
    fig, ax = plt.subplots(1, 2, figsize=(10, 3.8))
    for (label, y), st in zip(curves.items(), ("-", "--")):
        ax[0].plot(curve_x, y, st, label=f"spectral {label}")
    marks = {"stokes": "o", "morrison": "s"}
    for p in points:
        color = DRAG_COLORS[p["drag"]]
        ax[0].errorbar(p["end_to_end"], p["time_domain"],
                       yerr=0.5 * (p["hi"] - p["lo"]),
                       fmt=marks[p["drag"]], mfc="none", color=color,
                       label=f"time domain [{p['drag'][0].upper()}]")
        ax[1].plot(p["end_to_end"], 100 * (p["time_domain"] / p["spectral"] - 1), marks[p["drag"]],
                   mfc="none", color=color)
    h, l = ax[0].get_legend_handles_labels()
    keep = dict(zip(l, h))
    ax[0].legend(keep.values(), keep.keys(), fontsize=7)
    ax[0].set_xlabel("$L_{ee}/L$")
    ax[0].set_ylabel("$F_{cr}$ (N/m)")
    ax[1].axhspan(-0.5, 0.5, color="0.9")
    ax[1].set_xlabel("$L_{ee}/L$")
    ax[1].set_ylabel("time domain / spectral - 1 (%)")
    return _save(fig, path)


def plot_shapes(runs: list, path) -> Path:
    """Ten configurations over one period per slack; Stokes top row, Morrison bottom row."""
    plt = _plt()
    slacks = sorted({r["end_to_end"] for r in runs}, reverse=True)
    fig, ax = plt.subplots(2, len(slacks), figsize=(3.2 * len(slacks), 5.5), squeeze=False)
    for r in runs:
        i = {"stokes": 0, "morrison": 1}[r["drag"]]  # Stokes top row
        j = slacks.index(r["end_to_end"])
        a = ax[i, j]
        colors = plt.cm.viridis(np.linspace(0, 1, len(r["shapes"])))
        for k, (sh, c) in enumerate(zip(r["shapes"], colors)):
            a.plot(sh[:, 2], sh[:, 0], color=c, lw=1)
            a.text(sh[len(sh) // 2, 2], sh[len(sh) // 2, 0], str(k + 1), fontsize=6, color=c)
        a.set_aspect("equal")
        f = r["frequency_hz"]
        a.set_title(f"[{r['drag'][0].upper()}] $(L-L_{{ee}})/L$ = {1 - r['end_to_end']:.2f}, "
                    f"{f:.3f} Hz" if f else "not steady", fontsize=8)
    return _save(fig, path)


def animate_beat(shapes: np.ndarray, path, title: str = "") -> Path | None:
    """GIF of one beat (PillowWriter); None when pillow is not installed."""
    try:
        import PIL  # noqa: F401
    except ImportError:
        return None
    plt = _plt()
    from matplotlib.animation import FuncAnimation, PillowWriter
    fig, a = plt.subplots(figsize=(5, 3))
    lo, hi = shapes[..., 0].min(), shapes[..., 0].max()
    a.set_xlim(shapes[..., 2].min() - 0.2, shapes[..., 2].max() + 0.2)
    a.set_ylim(lo - 0.2, hi + 0.2)
    a.set_aspect("equal")
    a.set_title(title, fontsize=8)
    (line,) = a.plot([], [], lw=2)

    def frame(i):
        line.set_data(shapes[i, :, 2], shapes[i, :, 0])
        return (line,)

    anim = FuncAnimation(fig, frame, frames=len(shapes), blit=True)
    path = Path(path)
    anim.save(path, writer=PillowWriter(fps=20))
    plt.close(fig)
    return path


def plot_harmonics(cases: list, path) -> Path:
    """FFT magnitude of the mid-span shear force; raw signal as an inset. Rows: Morrison top,
    Stokes bottom (as the paper's Fig. 4); columns: L_ee/L = 0.7 (left), 0.9 (right)."""
    plt = _plt()
    fig, ax = plt.subplots(2, 2, figsize=(10, 6), squeeze=False)
    for c in cases:
        i = {"morrison": 0, "stokes": 1}[c["drag"]]  # Morrison top row, as the paper's Fig. 4
        j = 0 if c["end_to_end"] < 0.8 else 1
        a = ax[i, j]
        a.semilogy(c["freq"], c["mag"], lw=0.8)
        a.set_xlim(0, min(c["freq"][-1], 8 * (c["f0"] or 1.0)))
        a.set_xlabel("frequency (Hz)")
        a.set_ylabel("|FFT f1(L/2)|")
        a.set_title(f"[{c['drag'][0].upper()}] $L_{{ee}}/L$ = {c['end_to_end']}", fontsize=8)
        ins = a.inset_axes([0.6, 0.6, 0.38, 0.36])
        ins.plot(c["t"], c["sig"], lw=0.5)
        ins.tick_params(labelsize=5)
    return _save(fig, path)


def plot_frequency(rows: list, fits: dict, path, scan: list | None = None,
                   dense: list | None = None) -> Path:
    """(a) beating frequency against F, both drags; (b) Morrison on log-log with the fitted law.

    ``scan`` (Stokes second-limit scan, finer dt) is drawn with crosses in (a), labelled by the
    dominant mode number when the rows carry ``mode``; ``dense`` (Morrison grid of the alpha
    fit) with filled squares in (b)."""
    plt = _plt()
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    for j, e in enumerate(sorted({r["end_to_end"] for r in scan or []})):
        pts = sorted([(r["F"], r["frequency_hz"], r.get("mode")) for r in scan
                      if r["end_to_end"] == e and r["frequency_hz"]])
        if pts:
            F, f = np.array([p[:2] for p in pts]).T
            ax[0].plot(F, f, "x:", color=f"C{j + 4}", ms=5, label=f"[S] {e} scan")
            for Fi, fi, m in pts:
                if m is not None:
                    ax[0].annotate(str(m), (Fi, fi), fontsize=6, xytext=(2, 2),
                                   textcoords="offset points")
    for j, e in enumerate(sorted({r["end_to_end"] for r in dense or []})):
        pts = sorted([(r["F"], r["frequency_hz"]) for r in dense
                      if r["end_to_end"] == e and r["frequency_hz"]])
        if pts:
            F, f = np.array(pts).T
            ax[1].loglog(F, f, "s", color=f"C{j + 4}", ms=3, label=f"{e} (fit grid)")
    slacks = sorted({r["end_to_end"] for r in rows})
    for j, e in enumerate(slacks):
        for drag, st in (("stokes", "o-"), ("morrison", "s--")):
            pts = sorted([(r["F"], r["frequency_hz"]) for r in rows
                          if r["end_to_end"] == e and r["drag"] == drag and r["frequency_hz"]])
            if not pts:
                continue
            F, f = np.array(pts).T
            ax[0].plot(F, f, st, color=f"C{j}", mfc="none", ms=4,
                       label=f"[{drag[0].upper()}] {e}")
            if not DRAG_LAWS[drag].linear:  # the power law of the quadratic drag
                ax[1].loglog(F, f, "s", color=f"C{j}", mfc="none", ms=4, label=f"{e}")
    for e, fit in fits.items():
        F = np.array(fit["F"])
        ax[1].loglog(F, np.exp(fit["c"]) * F ** fit["alpha"], "k-", lw=0.6)
    if fits:
        a = next(iter(fits.values()))
        ax[1].set_title(rf"Morrison, $f \propto F^\alpha$, $\alpha$ = "
                        rf"{a.get('alpha_all', a['alpha']):.3f} $\pm$ "
                        rf"{a.get('alpha_all_err', a['alpha_err']):.3f}", fontsize=8)
    ax[0].set_xlabel("|F| (N/m)")
    ax[0].set_ylabel("beating frequency (Hz)")
    ax[0].legend(fontsize=6, ncol=2)
    ax[1].set_xlabel("|F| (N/m)")
    ax[1].set_ylabel("frequency (Hz)")
    ax[1].legend(fontsize=6, title="$L_{ee}/L$")
    return _save(fig, path)


def plot_scaling(F, f, fit, path, xlabel: str, title: str) -> Path:
    """Frequency against load on log-log axes with a fitted power law."""
    plt = _plt()
    fig, a = plt.subplots(figsize=(5, 4))
    a.loglog(F, f, "o", mfc="none")
    if fit is not None:
        F = np.asarray(F)
        a.loglog(F, np.exp(fit[1]) * F ** fit[0], "k-", lw=0.7,
                 label=rf"slope {fit[0]:.3f} $\pm$ {fit[2]:.3f}")
        a.legend(fontsize=7)
    a.set_xlabel(xlabel)
    a.set_ylabel("frequency")
    a.set_title(title, fontsize=8)
    return _save(fig, path)


def plot_work_precision(rows: list, path) -> Path:
    """Error against run time, one line per (quantity, knob)."""
    plt = _plt()
    fig, a = plt.subplots(figsize=(6, 4.5))
    groups = {}
    for r in rows:
        if r["error"] and r["error"] > 0:
            groups.setdefault(f"{r['quantity']} vs {r['knob']}", []).append((r["runtime_s"], r["error"], r["value"]))
    for label, pts in groups.items():
        pts = sorted(pts)
        x, y, _ = np.array(pts).T
        a.loglog(x, y, "o-", mfc="none", label=label)
    a.set_xlabel("run time (s)")
    a.set_ylabel("relative error")
    a.legend(fontsize=6)
    return _save(fig, path)


def plot_calibration(rows: list, path) -> Path:
    """Actual error against the reported estimate, one marker per calibration case (by
    command); below the diagonal the estimate bounds the error, above the 3x line it fails."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(5.2, 4.4))
    floor = 1e-16
    est = np.array([max(r.estimate, floor) for r in rows])
    err = np.array([max(r.error, floor) for r in rows])
    lo, hi = min(est.min(), err.min()) / 3, max(est.max(), err.max()) * 3
    ax.loglog([lo, hi], [lo, hi], "k-", lw=0.8, label="error = estimate")
    ax.loglog([lo, hi], [3 * lo, 3 * hi], "k:", lw=0.8, label="error = 3 x estimate")
    for command, marker in (("critical", "o"), ("static", "s"), ("simulate", "^")):
        sel = [i for i, r in enumerate(rows) if r.command == command]
        if sel:
            ax.loglog(est[sel], err[sel], marker, ls="none", label=command)
    ax.set_xlabel("reported error estimate")
    ax.set_ylabel("actual error (independent reference)")
    ax.legend(fontsize=8)
    return _save(fig, path)
