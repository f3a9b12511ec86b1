"""Figures of the out-of-plane study: the 3D regime map with both stability curves, 3D shapes."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .style import style as _plt

MARKERS = {"planar static": ("o", "0.5"), "planar beating": ("s", "tab:blue"),
           "swirling": ("*", "tab:red"), "flipping": ("D", "tab:green"),
           "non-planar steady": ("^", "tab:purple"), "non-planar oscillation": ("v", "tab:orange"),
           "failed": ("x", "k")}


def plot_regime_map(cases, thresholds, path: str | Path) -> Path:
    """Regimes over (L_ee/L, F) with the spectral first-loss loads of both families."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6, 4.2))
    for regime, (m, c) in MARKERS.items():
        pts = [(k["end_to_end"], k["F"]) for k in cases if k["regime"] == regime]
        if pts:
            e, F = zip(*pts)
            ax.scatter(e, F, marker=m, color=c, s=60, label=regime, zorder=3)
    rows = [r for r in thresholds if r["value"] is not None]
    inplane, outplane = [], []
    for r in rows:
        mine = (r["end_to_end"], r["value"])
        other = r["other"].get("value")
        (inplane if r["family"] == "in-plane" else outplane).append(mine)
        if other is not None:
            (outplane if r["family"] == "in-plane" else inplane).append((r["end_to_end"], other))
    for pts, style, lab in ((sorted(inplane), "-", "in-plane first loss (fold)"),
                            (sorted(outplane), "--", "out-of-plane first loss (drift)")):
        if pts:
            e, F = zip(*pts)
            ax.plot(e, F, style, color="k", lw=1.2, label=lab)
    ax.set_xlabel("$L_{ee}/L$")
    ax.set_ylabel("$F$ (N/m)")
    ax.set_title("3D regimes from a small 3D disturbance (Stokes)")
    ax.legend(fontsize=6, loc="best")
    path = Path(path)
    fig.savefig(path)
    plt.close(fig)
    return path


def plot_shapes_3d(shapes: np.ndarray, path: str | Path, title: str = "") -> Path:
    """Centrelines (n, N + 1, 3) in 3D, coloured by time, and their end view along the chord."""
    plt = _plt()
    fig = plt.figure(figsize=(9, 4))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    ax2 = fig.add_subplot(1, 2, 2)
    colors = plt.cm.viridis(np.linspace(0, 1, len(shapes)))
    for shape, c in zip(shapes, colors):
        ax.plot(shape[:, 2], shape[:, 0], shape[:, 1], color=c, lw=1.2)
        ax2.plot(shape[:, 0], shape[:, 1], color=c, lw=1.0)
    ax.set_xlabel("$R_3$ (m)")
    ax.set_ylabel("$R_1$ (m)")
    ax.set_zlabel("$R_2$ (m)")
    ax2.set_aspect("equal")
    ax2.set_xlabel("$R_1$ (m)")
    ax2.set_ylabel("$R_2$ (m)")
    ax2.set_title("view along the chord")
    fig.suptitle(title)
    path = Path(path)
    fig.savefig(path)
    plt.close(fig)
    return path
