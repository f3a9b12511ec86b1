"""The one matplotlib set-up every rodstab figure uses (non-interactive backend)."""
from __future__ import annotations

from pathlib import Path


def style():
    """Select the Agg backend, apply rodstab's rc settings and return ``matplotlib.pyplot``."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    plt.rcParams.update({"figure.dpi": 120, "axes.grid": True, "grid.alpha": 0.3,
                         "font.size": 9, "savefig.bbox": "tight"})
    return plt


def save(fig, path) -> Path:
    """Lay out, write and close a figure; returns the path written."""
    import matplotlib.pyplot as plt
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path)
    plt.close(fig)
    return path
