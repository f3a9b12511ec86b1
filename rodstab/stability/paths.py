"""Eigenvalue paths: the trusted spectrum along the static branch as a load grows.

The branch is followed by pseudo-arclength continuation (``base_state._arclength``) from zero
load, so a limit point (fold) is passed rather than stumbled on: past it the load decreases
again along the other (upper) branch, which `eigen_paths` follows for as many steps again.  At
every point the two-resolution spectrum (`eigen.spectrum`) is taken and its trusted eigenvalues
are kept, least stable first.
"""
from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..errors import ConvergenceError, SceneError
from ..files import PlainData
from ..scene import Scene
from .base_state import Discretization, _arclength, _make_state, equilibrium, load_scale
from ..model import UNITS
from .bifurcation import check_determinate, default_param, resolution
from .eigen import spectrum

__all__ = ["EigenPath", "eigen_paths"]


@dataclass(frozen=True)
class EigenPath(PlainData):
    """Trusted eigenvalues along a static branch.

    Attributes
    ----------
    param, units : str
        The load and its units.
    load : ndarray, shape (k,)
        Load at each point (``units``).
    branch : ndarray of int, shape (k,)
        0 before the first fold, 1 after it (the other branch), and so on.
    eigenvalues : ndarray, shape (k, count), complex
        The ``count`` least-stable trusted eigenvalues (1/s) at each point, largest real part
        first; NaN where fewer were trusted.
    max_growth : ndarray, shape (k,)
        Largest real part of the trusted eigenvalues (1/s).
    folds : ndarray, shape (f,)
        Loads at which the branch turned: the larger (at a maximum) or smaller load of the two
        points between which dp/ds changed sign - within one step of the fold, which
        `critical_load` locates exactly.
    N, N2 : int
        Resolutions of the spectra.
    runtime_s : float
    """

    param: str
    units: str
    load: np.ndarray
    branch: np.ndarray
    eigenvalues: np.ndarray
    max_growth: np.ndarray
    folds: np.ndarray
    N: int
    N2: int
    runtime_s: float


def eigen_paths(scene: Scene, param: str | None = None, to: float | None = None, *,
                N: int | None = None, points: int = 40, count: int = 8, past_fold: bool = True,
                drift_tol: float = 1e-6) -> EigenPath:
    """Trusted eigenvalues of the planar equilibrium as ``param`` grows from 0 to ``to``.

    Parameters
    ----------
    scene : Scene
        The other load and the pre-stress at the scene's values.
    param : str, optional
        ``follower_density`` or ``tip_follower`` (default `default_param`).
    to : float, optional
        Final load (units of ``param``); default the scene's value of ``param``, or, when that
        is zero, 100 dimensionless units (100 EI/L^3, or 100 EI/L^2 for a tip load).
    N : int, optional
        Chebyshev degree (default: `resolution` of the unloaded scene).
    points : int
        About the number of points up to ``to`` (the continuation step is to / points).
    count : int
        Eigenvalues kept per point.
    past_fold : bool
        When the branch turns before ``to``, follow the other branch for as many steps again
        (or until the load returns to 0).

    Returns
    -------
    EigenPath
    """
    t0 = time.perf_counter()
    param = default_param(scene) if param is None else param
    if param not in UNITS:
        raise SceneError("param", f"must be tip_follower | follower_density, got {param!r}")
    check_determinate(scene)
    scale = load_scale(scene, param)
    if to is None:
        current = getattr(scene.loads, param)
        to = current if current > 0 else 100.0 * scale
    if not to > 0:
        raise SceneError("to", f"must be > 0 ({UNITS[param]}), got {to!r}")
    scene0 = scene.with_values(**{f"loads.{param}": 0.0})
    N = resolution(scene0) if N is None else N
    start = equilibrium(scene0, N=N)
    disc = Discretization(scene0, N)
    k = {"follower_density": 0, "tip_follower": 1}[param]
    base = list(disc.dimensionless(start.params))

    def args(pv):
        a = list(base)
        a[k] = pv
        return a

    p_to = to / scale
    h = p_to / points
    states = [(start.u, 0.0)]
    branch, folds = [0], []
    steps = _arclength(disc, param, args, start.u, 0.0, h, h, 1.0)
    # the branch label follows the sign of dp/ds at each point (not the load difference, which
    # misses a fold passed within one step)
    direction, after = 1.0, 0
    try:
        for u, p, _, dp_ds in steps:
            if np.sign(dp_ds) != direction and dp_ds != 0:
                direction = np.sign(dp_ds)
                # the turning load lies between the two points: report the larger (smaller)
                folds.append(max(p, states[-1][1]) if direction < 0 else min(p, states[-1][1]))
                if not past_fold:
                    break
            if direction > 0 and p >= p_to:
                states.append((u, p))
                branch.append(len(folds))
                break
            if p < 0 or (folds and (after := after + 1) > points):
                break
            states.append((u, p))
            branch.append(len(folds))
            if len(states) > 4 * points:
                break
    except ConvergenceError:
        pass  # the branch could not be followed further: keep what was reached
    lam_all, growth = [], []
    N2 = None
    for u, p in states:
        pars = dict(start.params)
        pars[param] = p * scale
        st = _make_state(disc, u, pars, float(np.max(np.abs(disc.residual(u, *args(p))))), 0)
        sp = spectrum(scene0, st, drift_tol=drift_tol)
        N2 = sp.N2
        lam = sp.trusted_eigenvalues
        row = np.full(count, np.nan + 1j * np.nan)
        row[:min(count, lam.size)] = lam[:count]
        lam_all.append(row)
        growth.append(lam.real.max() if lam.size else np.nan)
    return EigenPath(param=param, units=UNITS[param],
                     load=np.array([p for _, p in states]) * scale, branch=np.array(branch),
                     eigenvalues=np.array(lam_all), max_growth=np.array(growth),
                     folds=np.array(folds) * scale, N=N, N2=int(N2),
                     runtime_s=time.perf_counter() - t0)
