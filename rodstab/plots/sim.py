"""Figures of time runs and static states."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .style import save, style as _plt


def plot_trajectory(traj, path: str | Path, title: str = "") -> Path:
    """Beating shapes (e1-e3 plane) over the last recorded shapes and the mid-span shear force."""
    plt = _plt()
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
    rec = traj.records
    if "shapes" in rec:
        shapes = rec["shapes"]
        times = np.asarray(rec["shape_times"])
        norm = plt.Normalize(times.min(), max(times.max(), times.min() + 1e-12))
        for shape, tt in zip(shapes, times):
            ax1.plot(shape[:, 2], shape[:, 0], color=plt.cm.viridis(norm(tt)), lw=1.2)
        ax1.set_aspect("equal")
        bar = fig.colorbar(plt.cm.ScalarMappable(norm=norm, cmap="viridis"), ax=ax1,
                           shrink=0.7, pad=0.02)
        bar.set_label("t (s)")
    ax1.set_xlabel("$R_3$ (m)")
    ax1.set_ylabel("$R_1$ (m)")
    ax1.set_title("centreline shapes")
    if "shear_midspan" in rec:
        ax2.plot(traj.t, rec["shear_midspan"], lw=0.8)
        ax2.set_xlabel("t (s)")
        ax2.set_ylabel("$f_1(L/2)$ (N)")
        ax2.set_title("mid-span shear force")
    fig.suptitle(title)
    return save(fig, path)


def plot_static(state, path: str | Path, title: str = "") -> Path:
    """Static shape and the tangential internal force f3 along s (a `rodstab.accuracy.RestState`)."""
    plt = _plt()
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 3.6))
    ax1.plot(state.z, state.x)
    ax1.set_aspect("equal")
    ax1.set_xlabel("$R_3$ (m)")
    ax1.set_ylabel("$R_1$ (m)")
    ax2.plot(state.s, state.f3)
    ax2.set_xlabel("s (m)")
    ax2.set_ylabel("$f_3$ (N)")
    fig.suptitle(title)
    return save(fig, path)
