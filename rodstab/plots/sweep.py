"""Figure of a sweep: the swept quantity over the swept values."""
from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np

from .style import style as _plt


def _positions(values):
    """Plot coordinates of one axis' values: numbers as they are, anything else by category."""
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        return np.asarray(values, float), None
    cats = list(dict.fromkeys(values))
    return np.array([cats.index(v) for v in values], float), cats


def plot_sweep(result, path: str | Path, column: str | None = None) -> Path:
    """Plot a `rodstab.sweep.SweepResult`.

    One swept key: the quantity against it.  Two: a scatter map of the plane coloured by the
    quantity.  More: the quantity against the first key, one line per combination of the others
    (at most 12).  Points whose solver failed are marked with a red x; points that did not
    oscillate (no frequency) with an open circle.

    Parameters
    ----------
    result : SweepResult
    path : str or Path
        Output image file.
    column : str, optional
        Result column to plot (default: the spec's ``plot``, else the quantity's primary one).
    """
    plt = _plt()
    spec = result.spec
    column = column or result.plot_column
    keys = list(spec.axis_keys)
    y = result.column(column)
    bad = np.array([p.status != "ok" for p in result.points])
    fig, ax = plt.subplots(figsize=(6, 4))
    if len(keys) == 2:
        x0, c0 = _positions([p.values[keys[0]] for p in result.points])
        x1, c1 = _positions([p.values[keys[1]] for p in result.points])
        ok = np.isfinite(y) & ~bad
        sc = ax.scatter(x0[ok], x1[ok], c=y[ok], cmap="viridis", s=60, marker="s")
        if ok.any():
            fig.colorbar(sc, ax=ax, label=column)
        none = ~np.isfinite(y) & ~bad
        if none.any():
            ax.scatter(x0[none], x1[none], facecolors="none", edgecolors="0.5", s=40,
                       label=f"no {column}")
        if bad.any():
            ax.scatter(x0[bad], x1[bad], marker="x", color="tab:red", s=50, label="failed")
        ax.set_xlabel(keys[0])
        ax.set_ylabel(keys[1])
        for axis, cats in ((ax.xaxis, c0), (ax.yaxis, c1)):
            if cats:
                axis.set_ticks(range(len(cats)), [str(c) for c in cats])
        if none.any() or bad.any():
            ax.legend(fontsize=7, loc="best")
    else:
        if keys:
            x, cats = _positions([p.values[keys[0]] for p in result.points])
            ax.set_xlabel(keys[0])
        else:
            x, cats = np.arange(len(result.points), dtype=float), None
            ax.set_xlabel("point")
        rest = keys[1:]
        groups: dict = {}
        for i, p in enumerate(result.points):
            groups.setdefault(tuple(p.values[k] for k in rest), []).append(i)
        for label, idx in itertools.islice(groups.items(), 12):
            idx = np.array(idx)
            order = idx[np.argsort(x[idx], kind="stable")]
            name = ", ".join(f"{k} = {v}" for k, v in zip(rest, label)) or None
            ax.plot(x[order], y[order], "o-", ms=4, lw=1.2, label=name)
        if bad.any():
            lo = np.nanmin(y) if np.isfinite(y).any() else 0.0
            ax.plot(x[bad], np.full(bad.sum(), lo), "x", color="tab:red", ms=7, label="failed")
        if cats:
            ax.set_xticks(range(len(cats)), [str(c) for c in cats])
        ax.set_ylabel(column)
        if rest or bad.any():
            ax.legend(fontsize=7, loc="best")
    ax.set_title(f"{spec.name}: {spec.quantity}")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return path
