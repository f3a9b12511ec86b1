"""The one matplotlib set-up every rodstab figure uses (non-interactive backend)."""
from __future__ import annotations


def style():
    """Select the Agg backend, apply rodstab's rc settings and return ``matplotlib.pyplot``."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    plt.rcParams.update({"figure.dpi": 120, "axes.grid": True, "grid.alpha": 0.3,
                         "font.size": 9, "savefig.bbox": "tight"})
    return plt
