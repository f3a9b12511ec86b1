"""Figures of periodic orbits: the cycle's shapes and its Floquet multipliers; branch diagrams."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from ..model import load
from .style import save, style as _plt

FAMILY_MARKERS = {"in-plane": ("o", "C0"), "out-of-plane": ("s", "C3"), "spatial": ("s", "C3")}


def _multipliers_panel(ax, orbit) -> None:
    """An orbit's multipliers with the unit circle, one marker per family, symmetry ones
    open."""
    phi = np.linspace(0, 2 * np.pi, 400)
    ax.plot(np.cos(phi), np.sin(phi), color="0.5", lw=0.8)
    for i, (value, family) in enumerate(orbit.multipliers):
        marker, color = FAMILY_MARKERS[family]
        face = "none" if i in orbit.trivial else color
        ax.plot(value.real, value.imag, marker, mfc=face, mec=color, ms=6,
                label=family if i == min(j for j, (_, f) in enumerate(orbit.multipliers)
                                         if f == family) else None)
    ax.set_aspect("equal")
    ax.set_xlabel("Re $\\mu$")
    ax.set_ylabel("Im $\\mu$")
    ax.set_title("Floquet multipliers (open: symmetry)")
    ax.legend(loc="lower left", fontsize=8)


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
    _multipliers_panel(ax2, orbit)
    fig.suptitle(title)
    return save(fig, path)


def plot_spatial_orbit(orbit, path: str | Path, title: str = "") -> Path:
    """A non-planar cycle (a `rodstab.orbit.spatial.SpatialOrbit`): the centrelines over one
    period seen along the chord, the mid-span's angle about the chord over the period, and the
    multipliers with the unit circle."""
    plt = _plt()
    fig, (ax1, ax2, ax3) = plt.subplots(1, 3, figsize=(13, 4.2))
    fine = orbit.fine
    shapes = fine.shapes
    n = shapes.shape[0] - 1
    for j in range(0, n, max(1, n // 16)):
        ax1.plot(shapes[j, :, 0], shapes[j, :, 1], color=plt.cm.twilight(j / n), lw=1.0)
    mid = fine.mid_span()
    ax1.plot(mid[:, 0], mid[:, 1], color="k", lw=1.6, label="mid-span")
    ax1.plot(0, 0, "k+", ms=10)
    ax1.set_aspect("equal")
    ax1.set_xlabel("$R_1$ (m)")
    ax1.set_ylabel("$R_2$ (m)")
    ax1.set_title("one period seen along the chord")
    ax1.legend(loc="lower left", fontsize=8)
    t = np.linspace(0.0, orbit.period, n + 1)
    ax2.plot(t, fine.azimuth(), color="C0")
    ax2.set_xlabel("t (s)")
    ax2.set_ylabel("mid-span angle about the chord (rad)")
    ax2.set_title(f"{orbit.kind}: T = {orbit.period:.5g} s, drift {orbit.drift:.3g} rad")
    _multipliers_panel(ax3, orbit)
    fig.suptitle(title)
    return save(fig, path)


def plot_spatial_branch(branch: dict, start, start_load: float, path: str | Path) -> Path:
    """A non-planar cycle followed down and up a load (``branch``: {"down", "up"}
    `rodstab.orbit.spatial.SpatialBranch`, and ``"low_branch"``, ``"low_fold"`` its branch in
    the period and the `PeriodFold` there, or None; ``start`` the cycle at ``start_load``): its
    period and its largest non-trivial multiplier's modulus against the load, the fold
    starred."""
    plt = _plt()
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
    down, up = branch["down"], branch["up"]
    loads = down.values[::-1] + [start_load] + up.values
    cycles = down.cycles[::-1] + [start] + up.cycles
    lead = [max(abs(v) for v in c.multipliers.nontrivial()) for c in cycles]
    ax1.plot(loads, [c.period for c in cycles], "o-", color="C0", ms=3)
    ax1.set_ylabel("period (s)")
    ax2.plot(loads, lead, "s-", color="C3", ms=3)
    _unit_modulus(ax2, lead)
    ax2.set_ylabel("largest non-trivial |multiplier|")
    low = branch.get("low_branch")
    if low is not None:
        ax1.plot(low.values, [c.period for c in low.cycles], "--", color="C2", lw=1.2,
                 label="followed in its period")
        ax2.plot(low.values, [abs(low.leading(k)) for k in range(len(low.cycles))], "--",
                 color="C2", lw=1.2)
    fold = branch.get("low_fold")
    if fold is not None:
        label = f"fold of cycles, {fold.value:.6g} N/m"
        ax1.plot([fold.value], [fold.period], "*", color="k", ms=10, label=label)
        ax2.plot([fold.value], [abs(fold.critical_multiplier)], "*", color="k", ms=10)
    if low is not None or fold is not None:
        ax1.legend(fontsize=8)
    for ax in (ax1, ax2):
        ax.set_xlabel(f"{down.param} (N/m)")
        for x in (loads[0], loads[-1]):
            ax.axvline(x, color="0.7", lw=0.8, ls=":")
    ax1.set_title(f"followed from {loads[0]:.4g} to {loads[-1]:.4g} N/m (dotted)")
    return save(fig, path)


BIFURCATION_MARKERS = {"fold": "v", "period-doubling": "D", "torus": "*",
                       "out-of-plane": "s", "branch-point": "^"}


def plot_spatial_continuation(result, path: str | Path, title: str = "") -> Path:
    """A non-planar cycle branch followed in its period (a
    `rodstab.orbit.spatial_continuation.SpatialContinuation`): its frequency and its largest
    non-trivial multiplier's modulus against the load (filled: stable, open: unstable), the
    located bifurcations marked; and the node speed over one period of the first cycle, of
    each located fold's and of the last (a cycle that lingers near a rest state shows it as
    a deep dip)."""
    plt = _plt()
    fig, (ax1, ax2, ax3) = plt.subplots(1, 3, figsize=(15, 4))
    b = result.branch
    p = np.array(b.values)
    freq = np.array([1.0 / c.period for c in b.cycles])
    lead = np.array([abs(b.leading(k)) for k in range(len(b.cycles))])
    stable = lead < 1.0
    for ax, y in ((ax1, freq), (ax2, lead)):
        ax.plot(p, y, "-", color="C0", lw=1.0)
        ax.plot(p[stable], y[stable], "o", color="C0", ms=3, label="stable cycle")
        ax.plot(p[~stable], y[~stable], "o", mfc="none", color="C0", ms=3,
                label="unstable cycle")
    _unit_modulus(ax2, lead)
    for f in result.bifurcations:
        label = f"{f.kind}, {f.value:.6g}" + ("" if f.error_estimate is None
                                              else f" +- {f.error_estimate:.2g}")
        ax1.plot(f.value, 1.0 / f.period, BIFURCATION_MARKERS[f.kind], color="C3", ms=8,
                 label=label)
        ax2.plot(f.value, abs(f.multiplier), BIFURCATION_MARKERS[f.kind], color="C3", ms=8)
    unit = load(result.param).units
    for ax, lab in ((ax1, "frequency (Hz)"), (ax2, "largest non-trivial |multiplier|")):
        ax.set_xlabel(f"{result.param} ({unit})")
        ax.set_ylabel(lab)
    ax1.legend(fontsize=7)
    first = b.cycles[0]
    ax1.set_title(f"followed in its period: {first.nodes} nodes, {first.steps} steps")
    ax2.set_title(f"stopped: {result.stopped[:50]}")
    _node_speeds(ax3, [("first", b.cycles[0])]
                 + [(f.label, f.cycle) for f in result.bifurcations if f.kind == "fold"]
                 + [("last", b.cycles[-1])], result.param)
    fig.suptitle(title)
    return save(fig, path)


def _unit_modulus(ax, moduli: np.ndarray) -> None:
    """The unit circle's modulus as a line; a log axis where a modulus passes 10."""
    ax.axhline(1.0, color="0.5", lw=0.8)
    if np.max(moduli) > 10.0:
        ax.set_yscale("log")


def _node_speeds(ax, cycles, param: str) -> None:
    """RMS node speed against the fraction of the period, one line per (label, cycle)."""
    for label, c in cycles:
        v = c.node_speed()
        ax.semilogy((np.arange(v.size) + 0.5) / v.size, v,
                    label=f"{label}: {c.shooting.load:.6g}, T {c.period:.4g} s")
    ax.set_xlabel("t / T")
    ax.set_ylabel("RMS node speed (m/s)")
    ax.set_title(f"over one period (the load: {param})")
    ax.legend(fontsize=6)


def plot_branch(branch, path: str | Path, title: str = "", rest_critical=None) -> Path:
    """Frequency and amplitude of the cycle against the load (solid: stable, dotted: unstable),
    the rest state (amplitude 0) with its first loss of stability, and the located bifurcations
    (a `rodstab.orbit.continuation.CycleBranch`)."""
    plt = _plt()
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
    p = np.array([q.value for q in branch.points])
    freq = np.array([1.0 / q.period for q in branch.points])
    amp = np.array([q.amplitude for q in branch.points])
    stable = np.array([q.stable for q in branch.points])
    for ax, y in ((ax1, freq), (ax2, amp)):
        for j in range(len(p) - 1):
            both = stable[j] and stable[j + 1]
            ax.plot(p[j:j + 2], y[j:j + 2], color="C0", lw=1.8 if both else 1.0,
                    ls="-" if both else ":")
        ax.plot(p[stable], y[stable], "o", color="C0", ms=3, label="stable cycle")
        ax.plot(p[~stable], y[~stable], "o", mfc="none", color="C0", ms=3,
                label="unstable cycle")
    markers = BIFURCATION_MARKERS
    for b in branch.bifurcations:
        k = int(np.argmin(np.abs(p - b.value)))
        ax1.plot(b.value, b.frequency_hz, markers[b.kind], color="C3", ms=8, label=b.kind)
        ax2.plot(b.value, amp[k], markers[b.kind], color="C3", ms=8)
    lo, hi = min(p.min(), p.max()), max(p.min(), p.max())
    if rest_critical is not None:
        crit = rest_critical.value
        lo, hi = min(lo, crit), max(hi, crit)
        ax2.plot([lo, crit], [0, 0], color="k", lw=1.8, label="rest state, stable")
        ax2.plot([crit, hi], [0, 0], color="k", lw=1.0, ls=":", label="rest state, unstable")
        ax2.axvline(crit, color="0.5", lw=0.8)
        ax2.annotate(f"rest: {rest_critical.kind} {crit:.4g}", (crit, 0), fontsize=8,
                     xytext=(4, 8), textcoords="offset points")
    unit = load(branch.param).units
    for ax, lab in ((ax1, "frequency (Hz)"), (ax2, "amplitude (m)")):
        ax.set_xlabel(f"{branch.param} ({unit})")
        ax.set_ylabel(lab)
    handles, labels = ax1.get_legend_handles_labels()
    seen = {}
    for h, l in zip(handles, labels):
        seen.setdefault(l, h)
    ax1.legend(seen.values(), seen.keys(), fontsize=7)
    ax2.legend(fontsize=7)
    ax1.set_title("cycle frequency")
    ax2.set_title("cycle amplitude (mid-span)")
    fig.suptitle(title)
    return save(fig, path)


def plot_window_end(window, path: str | Path, title: str = "") -> Path:
    """The end of the bistable window (a `rodstab.orbit.window.WindowEnd`): the time sweep's
    stages (filled: beating, with the shear's frequency; crosses: at rest, drawn at 0 Hz), the
    continued cycle branch (solid: stable, dotted: unstable), its fold, and the time runs either
    side of the fold; on the right the same near the fold."""
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for ax in axes:
        _draw_window(ax, window)
    near = [q for q in window.branch.points
            if abs(q.value - window.value) < 0.03 * abs(window.value)]
    checks = [s for s in (window.above, window.below) if s is not None]
    xs = [q.value for q in near] + [s.value for s in checks] + [window.value]
    ys = ([1.0 / q.period for q in near] + [s.frequency_hz or 0.0 for s in checks]
          + [window.frequency_hz])
    for lim, vals in ((axes[1].set_xlim, xs), (axes[1].set_ylim, ys)):
        pad = 0.1 * max(max(vals) - min(vals), 1e-3 * max(abs(v) for v in vals))
        lim(min(vals) - pad, max(vals) + pad)
    axes[1].set_title("near the fold")
    axes[0].legend(fontsize=7)
    axes[0].set_title("the sweep and the branch")
    fig.suptitle(title or "end of the bistable window")
    return save(fig, path)


def _draw_window(ax, window) -> None:
    moving = [s for s in window.sweep if s.moving and s.frequency_hz]
    ax.plot([s.value for s in moving], [s.frequency_hz for s in moving], "o", color="0.4",
            ms=5, label="time sweep, beating")
    rest = [s.value for s in window.sweep if not s.moving]
    ax.plot(rest, [0.0] * len(rest), "x", color="0.4", ms=7, label="time sweep, at rest")
    pts = window.branch.points
    p = np.array([q.value for q in pts])
    f = np.array([1.0 / q.period for q in pts])
    stable = np.array([q.stable for q in pts])
    for j in range(len(p) - 1):
        both = stable[j] and stable[j + 1]
        ax.plot(p[j:j + 2], f[j:j + 2], color="C0", lw=1.8 if both else 1.0,
                ls="-" if both else ":")
    ax.plot(p, f, ".", color="C0", ms=4, label="cycle branch (dotted: unstable)")
    ax.plot(window.value, window.frequency_hz, "v", color="C3", ms=9,
            label=f"fold of cycles {window.value:.5g} (located again at dt)")
    for s, mark, lab in ((window.above, "^", "run above the fold"),
                         (window.below, "s", "run below the fold")):
        if s is not None:
            ax.plot(s.value, s.frequency_hz if s.moving and s.frequency_hz else 0.0, mark,
                    color="C2", ms=7, mfc="none", label=lab)
    ax.set_xlabel(f"{window.param} ({load(window.param).units})")
    ax.set_ylabel("frequency (Hz)")


def plot_connection(connection, motions: dict, path: str | Path, title: str = "") -> Path:
    """A located connection (a `rodstab.orbit.heteroclinic.Connection`): the splitting at
    every load run, and the distance from the turned rest state over time of the motions
    ``motions`` (load -> `motion_from_rest`), the located one among them."""
    plt = _plt()
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.2))
    loads = np.array([e.load for e in connection.evaluations])
    values = np.array([e.value for e in connection.evaluations])
    order = np.argsort(loads)
    ax1.plot(loads[order], values[order], "o-", ms=3, lw=0.8)
    ax1.set_yscale("symlog", linthresh=1.0)
    ax1.axhline(0.0, color="0.5", lw=0.8)
    ax1.axvline(connection.load, color="C3", ls="--", lw=0.8,
                label=f"connection {connection.load:.8g}")
    ax1.set_xlabel(connection.param)
    ax1.set_ylabel("splitting u / eps (> 0: turns on)")
    ax1.set_title(f"{connection.nodes} nodes, dt = {connection.dt:.3g} s")
    ax1.legend(fontsize=8)
    for value, m in sorted(motions.items()):
        located = abs(value - connection.load) < 1e-12 * max(1.0, abs(value))
        ax2.semilogy(m["t"], np.maximum(m["distance"], 1e-12), lw=1.6 if located else 0.8,
                     label=f"{value:.8g}" + (" (located)" if located else ""))
    ax2.set_xlabel("t (s)")
    ax2.set_ylabel("distance from the turned rest state / deflection")
    ax2.set_title(f"from the rest state to its copy turned by {connection.turn:.3f} rad")
    ax2.legend(fontsize=8)
    fig.suptitle(title)
    return save(fig, path)
