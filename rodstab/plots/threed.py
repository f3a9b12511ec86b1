"""Figures of the out-of-plane study: the 3D regime map with both stability curves, 3D shapes."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .style import style as _plt

MARKERS = {"rest": ("o", "0.5"), "planar-beating": ("s", "tab:blue"),
           "non-planar-periodic": ("v", "tab:orange"), "whirling": ("P", "tab:brown"),
           "swirling": ("*", "tab:red"), "swirl-flip": ("D", "tab:green"),
           "quasi-periodic": ("^", "tab:purple"), "irregular": ("h", "tab:pink"),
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


def plot_boundary_3d(rows, cross, path: str | Path) -> Path:
    """Both first-loss curves over L_ee/L (in-plane fold, out-of-plane drift), which comes
    first at each slack, and their crossover.

    ``rows``: dicts with ``end_to_end``, ``inplane``, ``outplane`` (None: no out-of-plane loss
    on the planar branch before the fold), their ``*_kind`` and ``first``; ``cross``: dict with
    ``end_to_end``, ``F`` and ``half_width`` (or ``end_to_end`` None).
    """
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6, 4.2))
    rows = sorted(rows, key=lambda r: r["end_to_end"])
    e_in = [r["end_to_end"] for r in rows if r["inplane"] is not None]
    F_in = [r["inplane"] for r in rows if r["inplane"] is not None]
    kinds_in = sorted({r["inplane_kind"] for r in rows if r["inplane"] is not None})
    e_out = [r["end_to_end"] for r in rows if r["outplane"] is not None]
    F_out = [r["outplane"] for r in rows if r["outplane"] is not None]
    kinds_out = sorted({r["outplane_kind"] for r in rows if r["outplane"] is not None})
    have_cross = cross.get("end_to_end") is not None
    if have_cross:
        # the drift curve ends on the fold curve at the crossover
        e_out, F_out = e_out + [cross["end_to_end"]], F_out + [cross["F"]]
    ax.plot(e_in, F_in, "-o", color="tab:blue", ms=4,
            label=f"in-plane ({', '.join(kinds_in)})")
    if e_out:
        ax.plot(e_out, F_out, "--s", color="tab:red", ms=4,
                label=f"out-of-plane ({', '.join(kinds_out)})")
    three = [r for r in rows if r.get("state") == "non-planar"]
    if three:
        # below the load-free out-of-plane limit: the non-planar rest state, turned by any load
        ax.plot([r["end_to_end"] for r in three], [0.0] * len(three), "D", color="tab:green",
                ms=5, label="non-planar rest state: drift at F = 0")
    for r in rows:
        ax.plot(r["end_to_end"], r["value"], "o", mfc="none", mec="k", ms=10)
    ax.plot([], [], "o", mfc="none", mec="k", ms=10, label="first loss of stability")
    if have_cross:
        ax.axvline(cross["end_to_end"], color="0.6", lw=0.8)
        ax.annotate(f"crossover $L_{{ee}}/L$ = {cross['end_to_end']:.4f}\n"
                    f"F = {cross['F']:.3f} N/m", (cross["end_to_end"], cross["F"]),
                    xytext=(10, -40), textcoords="offset points", fontsize=7,
                    arrowprops={"arrowstyle": "->", "lw": 0.6})
        # which family comes first, on either side of the crossover
        ax.text(cross["end_to_end"] - 0.005, 0.5, "out of plane first  ", fontsize=7,
                ha="right", transform=ax.get_xaxis_transform())
        ax.text(cross["end_to_end"] + 0.005, 0.5, "  in plane first", fontsize=7, ha="left",
                transform=ax.get_xaxis_transform())
    ax.set_xlabel("$L_{ee}/L$")
    ax.set_ylabel("critical follower density $F$ (N/m)")
    ax.set_title("First loss of stability of the buckled rod's rest state (Stokes)")
    ax.legend(fontsize=7, loc="lower center")
    path = Path(path)
    fig.savefig(path)
    plt.close(fig)
    return path


def animate_3d(shapes: np.ndarray, times: np.ndarray, path: str | Path, title: str = "",
               fps: int = 10) -> Path:
    """GIF of centrelines (n, N + 1, 3) at ``times`` (s): a 3D view and the view along the
    chord (PillowWriter)."""
    plt = _plt()
    from matplotlib.animation import FuncAnimation, PillowWriter
    fig = plt.figure(figsize=(8, 4))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    ax2 = fig.add_subplot(1, 2, 2)
    lim = float(np.max(np.abs(shapes[:, :, :2]))) * 1.05
    zmax = float(np.max(shapes[:, :, 2]))
    ax.set_xlim(0, zmax)
    ax.set_ylim(-lim, lim)
    ax.set_zlim(-lim, lim)
    ax.set_xlabel("$R_3$ (m)")
    ax.set_ylabel("$R_1$ (m)")
    ax.set_zlabel("$R_2$ (m)")
    ax2.set_xlim(-lim, lim)
    ax2.set_ylim(-lim, lim)
    ax2.set_aspect("equal")
    ax2.set_xlabel("$R_1$ (m)")
    ax2.set_ylabel("$R_2$ (m)")
    ax2.set_title("view along the chord", fontsize=8)
    line, = ax.plot([], [], [], color="tab:blue", lw=2)
    end, = ax2.plot([], [], color="tab:blue", lw=1.5)
    trail, = ax2.plot([], [], ".", color="tab:red", ms=2)
    mid = shapes.shape[1] // 2
    label = fig.suptitle(title)

    def draw(k):
        sh = shapes[k]
        line.set_data(sh[:, 2], sh[:, 0])
        line.set_3d_properties(sh[:, 1])
        end.set_data(sh[:, 0], sh[:, 1])
        trail.set_data(shapes[:k + 1, mid, 0], shapes[:k + 1, mid, 1])
        label.set_text(f"{title}  t = {times[k]:.2f} s")
        return line, end, trail

    anim = FuncAnimation(fig, draw, frames=len(shapes), blit=False)
    path = Path(path)
    anim.save(path, writer=PillowWriter(fps=fps))
    plt.close(fig)
    return path


def plot_rest_branch(branch, limit: float, path: str | Path) -> Path:
    """The unloaded rod's rest states over L_ee/L: the non-planar branch's distance from its
    plane and both branches' compressions, filled markers where stable (the least stable
    resolved eigenvalue in the left half-plane), open where unstable; the spectral limit."""
    plt = _plt()
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(6, 5.6), sharex=True)
    v = branch.values
    exists = np.isfinite(branch.non_planarity)
    for ax, y_np, y_p, label in (
            (top, branch.non_planarity, np.zeros_like(v), "distance from its plane (m)"),
            (bottom, branch.compression, branch.planar_compression, "compression (N)")):
        ax.plot(v[exists], y_np[exists], "-", color="tab:green", lw=1)
        ax.plot(v, y_p, "-", color="tab:blue", lw=1)
        for x, y, g in zip(v[exists], y_np[exists], branch.growth[exists]):
            ax.plot(x, y, "D", color="tab:green", mfc="tab:green" if g < 0 else "none", ms=5)
        for x, y, g in zip(v, y_p, branch.planar_growth):
            ax.plot(x, y, "o", color="tab:blue", mfc="tab:blue" if g < 0 else "none", ms=5)
        ax.axvline(limit, color="0.6", lw=0.8)
        ax.set_ylabel(label)
    top.plot([], [], "D", color="tab:green", label="non-planar state")
    top.plot([], [], "o", color="tab:blue", label="planar state")
    top.plot([], [], "o", color="k", mfc="none", label="open: unstable")
    top.legend(fontsize=7)
    top.annotate(f"load-free out-of-plane limit {limit:.4f}", (limit, 0.0), xytext=(-150, 60),
                 textcoords="offset points", fontsize=7,
                 arrowprops={"arrowstyle": "->", "lw": 0.6})
    bottom.set_xlabel("$L_{ee}/L$")
    top.set_title("Rest states of the unloaded clamped rod (Chebyshev statics; "
                  f"stability on {branch.nodes} points)", fontsize=9)
    path = Path(path)
    fig.savefig(path)
    plt.close(fig)
    return path


def plot_filament_tracks(runs, path: str | Path) -> Path:
    """Each filament run's tip seen along the rod's axis over the run's second half (a circle
    for a whirl, a line for planar beating), titled with its motion."""
    plt = _plt()
    n = max(len(runs), 1)
    cols = min(n, 4)
    rows = -(-n // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(2.6 * cols, 2.8 * rows), squeeze=False)
    for ax in axes.ravel()[n:]:
        ax.axis("off")
    for ax, r in zip(axes.ravel(), runs):
        xy = r["_tip_track"]
        ax.plot(xy[:, 0], xy[:, 1], lw=0.6)
        lim = max(float(np.max(np.abs(xy))), 1e-6) * 1.1
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
        ax.set_aspect("equal")
        ax.set_title(f"{r['rod'].replace(', ', chr(10), 1)}\n{r['multiple']:g} x onset: "
                     f"{r['motion']}", fontsize=6)
        ax.tick_params(labelsize=5)
    fig.suptitle("Filament tips seen along the axis (x/L, y/L), second half of each 3D run",
                 fontsize=8)
    path = Path(path)
    fig.savefig(path)
    plt.close(fig)
    return path


def plot_whirls(whirls, path: str | Path) -> Path:
    """Each whirl branch's rate over the Hopf frequency against the load over the onset
    (log-log; solid where the whirl is stable, dashed where not, the loss of stability marked),
    with the boundary layer's law through its last point; and the leading exponent's real part
    over the rate."""
    plt = _plt()
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(9, 3.6))
    for w in whirls:
        if not w["rows"]:
            continue
        m = np.array([r["multiple"] for r in w["rows"]])
        om = np.array([r["omega_over_hopf"] for r in w["rows"]])
        g = np.array([r["growth"] / abs(r["omega_rad_s"]) for r in w["rows"]])
        stable = np.array([r["stable"] for r in w["rows"]])
        label = w["rod"].replace("clamped-free, overdamped, ", "")
        line, = ax.plot(m, np.where(stable, om, np.nan), lw=1.4, label=label)
        ax.plot(m, om, lw=0.9, ls="--", color=line.get_color())
        guide = om[-1] * (m / m[-1]) ** w["law"]
        ax.plot(m[m > 0.3 * m[-1]], guide[m > 0.3 * m[-1]], lw=0.6, color="0.4")
        ax.text(m[-1], om[-1], f"  ^{w['law']:.3g}", fontsize=6, va="center")
        bx.plot(m, g, lw=1.2, color=line.get_color(), label=label)
        if w["loss"]:
            ax.plot(w["loss"]["multiple"], abs(w["loss"]["omega_rad_s"]) / w["hopf_rad_s"],
                    "o", color=line.get_color(), ms=4)
            bx.plot(w["loss"]["multiple"], 0.0, "o", color=line.get_color(), ms=4)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("load / onset load")
    ax.set_ylabel("whirl rate / Hopf frequency")
    ax.set_title("Whirls of overdamped clamped-free filaments", fontsize=8)
    ax.legend(fontsize=6)
    bx.set_xscale("log")
    return _stability_panel(fig, bx, "load / onset load",
                            "leading Floquet exponent (real part) / rate", path)


def _stability_panel(fig, bx, xlabel: str, ylabel: str, path) -> Path:
    """Label a whirl branch's exponent panel (the zero line marked) and save the figure."""
    plt = _plt()
    bx.axhline(0.0, color="0.5", lw=0.6)
    bx.set_xlabel(xlabel)
    bx.set_ylabel(ylabel)
    bx.set_title("Stability in the turning frame (dots: located crossings)", fontsize=8)
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path)
    plt.close(fig)
    return path


def plot_swirls(swirls, cases, path: str | Path) -> Path:
    """Each swirl branch of the rod held at both ends: its rate against the follower density
    (solid where stable, dashed where not), the drift load where it is born and the located
    losses and regains of stability, with the map's whirling runs' rates as markers; and the
    leading Floquet exponent's real part."""
    plt = _plt()
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(9, 3.6))
    for s in swirls:
        if not s["rows"]:
            continue
        F = np.array([r["load"] for r in s["rows"]])
        om = np.abs([r["omega_rad_s"] for r in s["rows"]])
        g = np.array([r["growth"] for r in s["rows"]])
        stable = np.array([r["stable"] for r in s["rows"]])
        label = f"L_ee/L = {s['end_to_end']:g}"
        line, = ax.plot(F, np.where(stable, om, np.nan), lw=1.4, label=label)
        ax.plot(F, om, lw=0.9, ls="--", color=line.get_color())
        ax.axvline(s["drift_load"], color=line.get_color(), lw=0.6, ls=":")
        runs = [c for c in cases if c["end_to_end"] == s["end_to_end"]
                and c["regime"] == "whirling"]
        ax.plot([c["F"] for c in runs], [2 * np.pi * abs(c["rotation_hz"]) for c in runs], "x",
                color=line.get_color(), ms=5, label=f"{label}: 3D runs (map)")
        bx.plot(F, g, lw=1.2, color=line.get_color(), label=label)
        for point in (s["loss"], s.get("regain")):
            if point:
                ax.plot(point["load"], abs(point["omega_rad_s"]), "o", color=line.get_color(),
                        ms=4)
                bx.plot(point["load"], 0.0, "o", color=line.get_color(), ms=4)
    ax.set_xlabel("follower density (N/m)")
    ax.set_ylabel("swirl rate about the chord (rad/s)")
    ax.set_title("Swirl of the rod held at both ends (dotted: the drift load)", fontsize=8)
    ax.legend(fontsize=6)
    return _stability_panel(fig, bx, "follower density (N/m)",
                            "leading Floquet exponent, real part (1/s)", path)
