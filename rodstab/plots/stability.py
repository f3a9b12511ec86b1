"""Figures of the spectral stability module: spectra, modes, eigenvalue paths, boundaries and
spectral convergence.  Inputs are the module's result objects (or plain arrays); nothing here
computes."""
from __future__ import annotations

from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from .style import save, style as _plt

KIND_MARKERS = {"fold": "o", "hopf": "s", "flutter": "^", "divergence": "v", "drift": "D"}


def plot_spectrum(sp, path: str | Path, title: str = "", zoom: float | None = None,
                  other=None) -> Path:
    """Eigenvalues in the complex plane: trusted (filled) and untrusted (grey crosses).

    Parameters
    ----------
    sp : rodstab.stability.Spectrum
    zoom : float, optional
        Half-width of a second panel around the origin (1/s); default 4 |lambda| of the
        least-stable trusted eigenvalue.
    other : rodstab.stability.Spectrum, optional
        The out-of-plane family's spectrum, drawn beside (its trusted eigenvalues, squares).
    """
    plt = _plt()
    lam, ok = sp.eigenvalues, sp.trusted
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax in axes:
        ax.plot(lam[~ok].real, lam[~ok].imag, "x", color="0.6", ms=4, label="untrusted")
        ax.plot(lam[ok].real, lam[ok].imag, "o", ms=4,
                label="trusted" if other is None else "trusted, in-plane")
        if other is not None:
            off = other.eigenvalues[other.trusted]
            ax.plot(off.real, off.imag, "s", ms=4, mfc="none", label="trusted, out-of-plane")
        ax.axvline(0.0, color="k", lw=0.6)
        ax.set_xlabel(r"Re $\lambda$ (1/s)")
        ax.set_ylabel(r"Im $\lambda$ (rad/s)")
    if zoom is None and ok.any():
        zoom = 4 * max(np.sort(np.abs(lam[ok]))[min(6, ok.sum() - 1)], sp.rate)
    if zoom:
        axes[1].set_xlim(-zoom, zoom)
        axes[1].set_ylim(-zoom, zoom)
    finite = ok & np.isfinite(lam)
    if finite.any():
        big = np.max(np.abs(lam[finite]))
        axes[0].set_xlim(-1.1 * big, 0.1 * big)
        axes[0].set_ylim(-1.1 * big, 1.1 * big)
    axes[0].set_title(f"trusted spectrum (N = {sp.N} vs {sp.N2})")
    axes[1].set_title("near the imaginary axis")
    axes[0].legend(fontsize=7)
    fig.suptitle(title)
    return save(fig, path)


def plot_out_of_plane_modes(lam: Sequence[complex], modes: np.ndarray, base,
                            path: str | Path, title: str = "") -> Path:
    """Out-of-plane eigenmodes along s: the displacement normal to the plane u2 and the twist
    phi3 (real parts at one phase, each scaled to its own maximum).

    Parameters
    ----------
    lam : sequence of complex, length k
    modes : ndarray, shape (4 (N+1), k)
        Modes (u2/L, phi1, phi3, n2 L^2/EI2) on the Chebyshev points of ``base``, as in
        `rodstab.stability.outofplane.OutOfPlaneSpectrum.modes`.
    base : rodstab.stability.base_state.BaseState
    """
    plt = _plt()
    k = len(lam)
    n1 = base.s.size
    s = np.linspace(0.0, base.s[-1], 241)
    P = base.interpolation(s)
    fig, axes = plt.subplots(k, 1, figsize=(7, 1.9 * k), squeeze=False)
    for j in range(k):
        v = modes[:, j]
        u2, phi3 = P @ v[:n1], P @ v[2 * n1:3 * n1]
        # one phase for both (that of the larger part), each curve scaled to its own maximum:
        # torsion modes barely move the centreline, bending ones barely twist
        lead = u2 if np.max(np.abs(u2)) >= np.max(np.abs(phi3)) else phi3
        phase = np.exp(-1j * np.angle(lead[np.argmax(np.abs(lead))]))
        ax = axes[j, 0]
        for curve, label in ((u2, "$u_2$"), (phi3, r"$\phi_3$ (twist)")):
            size = np.max(np.abs(curve))
            if size > 1e-9 * max(np.max(np.abs(u2)), np.max(np.abs(phi3))):
                ax.plot(s, (curve * phase).real / size, label=f"{label} / max")
        ax.axhline(0.0, color="0.7", lw=0.6)
        ax.set_title(rf"$\lambda$ = {lam[j].real:.4g} {lam[j].imag:+.4g} i (1/s)", fontsize=8)
        ax.legend(fontsize=7, loc="upper right")
    axes[-1, 0].set_xlabel("s (m)")
    if title:
        fig.suptitle(f"{title}: out-of-plane modes")
    return save(fig, path)


def plot_modes(base, lam: Sequence[complex], modes: np.ndarray, path: str | Path,
               title: str = "") -> Path:
    """Eigenmode shapes about a base state: the centreline displaced by the real part of each
    mode (scaled to 5 % of L) and the normal displacement along s (real and imaginary parts).

    Parameters
    ----------
    base : rodstab.stability.base_state.BaseState
    lam : sequence of complex, length k
    modes : ndarray, shape (5 (N+1), k)
        Dimensionless modes (theta1, x1/L, z1/L, ...), as in `Spectrum.modes`.
    """
    plt = _plt()
    k = len(lam)
    L = base.s[-1]
    n1 = base.s.size
    fig, axes = plt.subplots(k, 2, figsize=(10, 2.2 * k), squeeze=False)
    s = np.linspace(0.0, L, 241)
    P = base.interpolation(s)          # smooth curves, not the collocation polygon
    th, xb, zb = P @ base.theta, P @ base.x, P @ base.z
    t1, t3 = np.sin(th), np.cos(th)
    for j in range(k):
        v = modes[:, j]
        x1, z1 = P @ v[n1:2 * n1] * L, P @ v[2 * n1:3 * n1] * L
        # normal displacement (along a1 = (cos theta, -sin theta) in (x, z))
        normal = x1 * t3 - z1 * t1
        scale = 0.05 * L / max(np.max(np.abs(normal)), 1e-300)
        phase = np.exp(-1j * np.angle(normal[np.argmax(np.abs(normal))]))
        x1, z1, normal = x1 * phase * scale, z1 * phase * scale, normal * phase * scale
        ax = axes[j, 0]
        ax.plot(zb, xb, color="0.6", lw=1)
        ax.plot(zb + z1.real, xb + x1.real, lw=1.4)
        ax.plot(zb - z1.real, xb - x1.real, lw=1.0, ls="--")
        ax.set_aspect("equal")
        ax.set_ylabel("$R_1$ (m)")
        ax.set_title(rf"$\lambda$ = {lam[j].real:.4g} {lam[j].imag:+.4g} i (1/s)", fontsize=8)
        ax = axes[j, 1]
        ax.plot(s, normal.real, label="Re")
        if np.max(np.abs(normal.imag)) > 1e-6 * np.max(np.abs(normal)):
            ax.plot(s, normal.imag, label="Im")
            ax.legend(fontsize=7)
        ax.set_ylabel("normal disp. (m)")
    axes[-1, 0].set_xlabel("$R_3$ (m)")
    axes[-1, 1].set_xlabel("s (m)")
    fig.suptitle(title)
    return save(fig, path)


def plot_paths(ep, path: str | Path, title: str = "") -> Path:
    """Real and imaginary parts of the trusted eigenvalues against the load (`EigenPath`);
    points past a fold (the other branch) are drawn with open markers."""
    plt = _plt()
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4))
    for b in np.unique(ep.branch):
        sel = ep.branch == b
        lam = ep.eigenvalues[sel]
        load = np.repeat(ep.load[sel][:, None], lam.shape[1], axis=1)
        style = dict(ms=3, ls="none", marker="o", mfc="none" if b else None,
                     label="lower branch" if b == 0 else f"after fold {b}")
        ax1.plot(load.ravel(), lam.real.ravel(), **style)
        ax2.plot(load.ravel(), np.abs(lam.imag).ravel(), **style)
    for f in ep.folds:
        for ax in (ax1, ax2):
            ax.axvline(f, color="k", lw=0.6, ls=":")
    ax1.axhline(0.0, color="k", lw=0.6)
    ax1.set_xlabel(f"{ep.param} ({ep.units})")
    ax2.set_xlabel(f"{ep.param} ({ep.units})")
    ax1.set_ylabel(r"Re $\lambda$ (1/s)")
    ax2.set_ylabel(r"|Im $\lambda$| (rad/s)")
    ax1.legend(fontsize=7)
    fig.suptitle(title)
    return save(fig, path)


def plot_boundary(curves: Mapping[str, tuple], path: str | Path, xlabel: str, ylabel: str,
                  title: str = "") -> Path:
    """Critical load against a second parameter, one curve per label, marker by kind.

    Parameters
    ----------
    curves : mapping label -> (x, value, kind)
        Arrays of equal length; ``kind`` strings pick the markers (`KIND_MARKERS`).
    """
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6, 4))
    for j, (label, (x, val, kind)) in enumerate(curves.items()):
        x, val, kind = np.asarray(x), np.asarray(val), np.asarray(kind)
        line, = ax.plot(x, val, lw=1.0 + 0.8 * (len(curves) - 1 - j), label=label,
                        alpha=0.8)
        for kd in np.unique(kind):
            sel = kind == kd
            ax.plot(x[sel], val[sel], KIND_MARKERS.get(kd, "*"), color=line.get_color(),
                    mfc="none" if j else None, ms=5 + 2 * (len(curves) - 1 - j),
                    label=f"{label}: {kd}")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=7)
    ax.set_title(title, fontsize=9)
    return save(fig, path)


def plot_convergence(series: Mapping[str, tuple], path: str | Path, title: str = "") -> Path:
    """Relative error against the Chebyshev degree N (semilog: spectral = straight line).

    Parameters
    ----------
    series : mapping label -> (N, relative_error)
    """
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6, 4))
    for label, (N, err) in series.items():
        err = np.maximum(np.asarray(err, float), 1e-17)
        ax.semilogy(N, err, "o-", ms=4, label=label)
    ax.axhline(1e-10, color="k", lw=0.6, ls=":")
    ax.set_xlabel("Chebyshev degree N")
    ax.set_ylabel("relative error")
    ax.legend(fontsize=7)
    ax.set_title(title, fontsize=9)
    return save(fig, path)
