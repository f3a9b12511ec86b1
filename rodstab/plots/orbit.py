"""Figures of periodic orbits: the cycle's shapes and its Floquet multipliers; branch diagrams."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .style import save, style as _plt

FAMILY_MARKERS = {"in-plane": ("o", "C0"), "out-of-plane": ("s", "C3")}


def plot_orbit(orbit, path: str | Path, title: str = "") -> Path:
    """Centrelines over one period (coloured by phase) and the multipliers with the unit circle
    (a `rodstab.orbit.PeriodicOrbit`)."""
    plt = _plt()
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4.2))
    shapes = orbit.fine.shapes
    n = shapes.shape[0] - 1
    for j in range(0, n, max(1, n // 16)):
        ax1.plot(shapes[j, :, 2], shapes[j, :, 0], color=plt.cm.twilight(j / n), lw=1.1)
    ax1.set_aspect("equal")
    ax1.set_xlabel("$R_3$ (m)")
    ax1.set_ylabel("$R_1$ (m)")
    ax1.set_title(f"one period, T = {orbit.period:.5g} s ({orbit.frequency_hz:.5g} Hz)")
    phi = np.linspace(0, 2 * np.pi, 400)
    ax2.plot(np.cos(phi), np.sin(phi), color="0.5", lw=0.8)
    for i, (value, family) in enumerate(orbit.multipliers):
        marker, color = FAMILY_MARKERS[family]
        face = "none" if i in orbit.trivial else color
        ax2.plot(value.real, value.imag, marker, mfc=face, mec=color, ms=6,
                 label=family if i == min(j for j, (_, f) in enumerate(orbit.multipliers)
                                          if f == family) else None)
    ax2.set_aspect("equal")
    ax2.set_xlabel("Re $\\mu$")
    ax2.set_ylabel("Im $\\mu$")
    ax2.set_title("Floquet multipliers (open: symmetry)")
    ax2.legend(loc="lower left", fontsize=8)
    fig.suptitle(title)
    return save(fig, path)
