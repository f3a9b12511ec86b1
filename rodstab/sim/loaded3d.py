"""A 3D rest state kept under a follower load, followed along the load, and where it is lost.

A rod that is not free to turn about its chord (an anisotropic section, a hinge) keeps a rest
state under a follower load, unlike the isotropic clamped rod (`rodstab.sim.critical3d`).  This
module follows that state along the follower density F on the simulator's 3D statics
(`rodstab.sim.static3d`) by pseudo-arclength continuation: the unknowns z = (y, mu) are the
scaled forces and curvatures and the load mu = F L^3 / EI, and each point solves

    R(y, mu) = 0,        t . W (z - z_0) = ds,

(t the unit tangent at the previous point z_0, W weighting the state by its RMS so that the load
counts as much as the shape) by Newton on the bordered matrix [dR/dy dR/dmu; t' W].  The
residual is linear in the load, so dR/dmu is one difference.  The tangent at a point is the null
vector of [dR/dy dR/dmu], its sign kept along the branch.  A fold of the branch is where the
tangent's load component changes sign, found there by Brent's method in the arclength.  Past a
fold the rod has no rest state nearby: it turns about its chord.

At every point from a given load on, the least stable resolved eigenvalue of the full 3D pencil
(`rodstab.sim.linearize`) is computed; a change of sign of its real part is a Hopf pair
(``flutter`` for an undamped linearisation) or a real divergence, located the same way.
"""
from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from ..errors import ConvergenceError
from ..model import load_scale
from ..scene import Scene
from .linearize import discrete_spectrum
from .static3d import (SpatialRest, _Statics, refine, resolved_band, spatial_rest_state,
                       turns_freely)

__all__ = ["loaded_branch_critical", "least_stable", "LoadArc", "ARC_STEP", "LOAD_MAX"]

#: first and largest arclength step, the smallest before giving up, and the load up to which
#: stability is searched (dimensionless: mu = F L^3 / EI, the state by its RMS)
ARC_STEP, ARC_MAX_STEP, ARC_MIN_STEP, LOAD_MAX = 4.0, 32.0, 1e-6, 2000.0
#: a fold or crossing is located to this arclength
ARC_TOL = 1e-10
#: a step is retaken shorter when its corrector needs more iterations than this or the
#: tangent turns by more than arccos(ARC_MIN_COS) (20 degrees) over it
ARC_MAX_ITERATIONS, ARC_MIN_COS = 6, np.cos(np.radians(20.0))


class LoadArc:
    """The rest state of a scene on one grid as a curve in (state, load).

    Parameters
    ----------
    scene : Scene
        Its follower density is ignored: the curve starts at the unloaded rest state.
    nodes : int
    coarser : SpatialRest, optional
        The unloaded rest state on a coarser grid, refined here: the same branch where several
        rest states exist (each grid's relaxation may settle into another).
    """

    def __init__(self, scene: Scene, nodes: int, coarser: SpatialRest | None = None):
        self.unloaded = scene.with_values(**{"loads.follower_density": 0.0})
        self.nodes = nodes
        self.rest = (refine(self.unloaded, coarser, nodes) if coarser is not None
                     else spatial_rest_state(self.unloaded, nodes))
        self.problem = _Statics(self.unloaded, nodes, 0.5)
        self.scale = load_scale(self.unloaded, "follower_density")     # N/m per unit mu
        n = self.problem.col.size
        self.weight = np.r_[np.full(n, 1.0 / np.sqrt(n)), 1.0]

    # -- z = (scaled state, mu)
    def pack(self, y: np.ndarray, mu: float) -> np.ndarray:
        return np.r_[y[:, 6:].ravel() / self.problem.col, mu]

    def start(self) -> np.ndarray:
        """The curve's first point: the unloaded rest state."""
        return self.pack(self.rest.state, 0.0)

    def state(self, z: np.ndarray) -> np.ndarray:
        y = np.zeros((self.nodes, 12))
        y[:, 6:] = (z[:-1] * self.problem.col).reshape(-1, 6)
        return y

    def load(self, z: np.ndarray) -> float:
        """N/m."""
        return float(z[-1] * self.scale)

    def _residual_and_jacobian(self, z):
        p, y = self.problem, self.state(z)
        p.follower = self.load(z)
        R = p.residual(y) / p.row
        p.follower = self.load(z) + self.scale
        R_mu = p.residual(y) / p.row - R                      # linear in the load
        p.follower = self.load(z)
        J = p.jacobian(y) / p.row[:, None] * p.col[None, :]
        return R, np.column_stack([J, R_mu])

    def tangent(self, z: np.ndarray, previous: np.ndarray) -> np.ndarray:
        """Unit tangent (in the weighted norm) at a point, oriented along ``previous``."""
        _, A = self._residual_and_jacobian(z)
        B = np.vstack([A, previous * self.weight])
        t = np.linalg.solve(B, np.r_[np.zeros(A.shape[0]), 1.0])
        t /= np.linalg.norm(t * self.weight)
        return t if t @ (previous * self.weight ** 2) >= 0 else -t

    def correct(self, z0: np.ndarray, t: np.ndarray, ds: float, *, max_iter: int = 12):
        """The point at arclength ``ds`` from z0 along the tangent t: Newton from z0 + ds t.
        Returns (z, iterations); `ConvergenceError` on failure."""
        z = z0 + ds * t
        row = t * self.weight ** 2
        for it in range(1, max_iter + 1):
            R, A = self._residual_and_jacobian(z)
            g = row @ (z - z0) - ds
            try:
                step = -np.linalg.solve(np.vstack([A, row]), np.r_[R, g])
            except np.linalg.LinAlgError:
                raise ConvergenceError("3D statics along the load: the bordered matrix is "
                                       "singular", time=None, iteration=it,
                                       residual=float(np.max(np.abs(R)))) from None
            z = z + step
            scale = max(1.0, float(np.max(np.abs(z))))
            if np.max(np.abs(step)) < 1e-11 * scale:
                return z, it
        raise ConvergenceError(f"3D statics along the load: Newton did not converge near "
                               f"follower_density = {self.load(z):.6g} N/m", time=None,
                               iteration=max_iter, residual=float(np.max(np.abs(R))))

    def least_stable(self, z: np.ndarray) -> complex:
        """The least stable resolved eigenvalue (1/s) of the full 3D pencil at a point."""
        sc = self.unloaded.with_values(**{"loads.follower_density": self.load(z)})
        return least_stable(sc, self.state(z))


def least_stable(scene: Scene, state: np.ndarray) -> complex:
    """The least stable resolved eigenvalue (1/s) of the full 3D pencil about a rest state of
    the grid (below `resolved_band`), the neutral turn of a rod free to turn about its chord
    (the eigenvalue nearest zero) left out."""
    lam = discrete_spectrum(scene, state, np.arange(12))
    lam = lam[np.abs(lam) < resolved_band(scene, state.shape[0])]
    if turns_freely(scene) and lam.size:
        lam = np.delete(lam, int(np.argmin(np.abs(lam))))
    return complex(lam[int(np.argmax(lam.real))])


def _kind(scene: Scene, lam: complex) -> str:
    if abs(lam.imag) <= 1e-9 * max(abs(lam), 1e-300) + 1e-12:
        return "divergence"
    # an undamped linearisation (no drag, or Morrison's, quadratic) merges two frequencies
    return "hopf" if scene.drag.model.damps_at_rest else "flutter"


def loaded_branch_critical(scene: Scene, nodes: int, *, quiet_below: float = 0.0,
                           coarser: SpatialRest | None = None, arc=None) -> dict:
    """First loss of stability along the follower density of a rest state kept under load, on
    one grid: the first fold of the branch, or the first crossing of the least stable
    eigenvalue (computed from ``quiet_below`` on), whichever comes first along the arc.

    Parameters
    ----------
    scene : Scene
    nodes : int
    quiet_below : float
        N/m: below this load no eigenvalues (a coarser grid's critical load, less a margin
        for the grid's shift of it); folds are found at any load.
    coarser : SpatialRest, optional
        The unloaded rest state on a coarser grid (see `LoadArc`).
    arc : optional
        The curve to walk instead of the grid's `LoadArc` on ``nodes`` points: any object
        with its interface, such as the Chebyshev one
        (`rodstab.stability.loadarc3d.ChebyshevLoadArc`).

    Returns
    -------
    dict
        ``value`` (N/m), ``kind`` (``fold``, ``hopf``, ``flutter`` or ``divergence``),
        ``frequency`` (rad/s), ``eigenvalue`` at the crossing (0 at a fold), ``loads`` and
        ``growth`` (nan where not computed) along the branch, ``nodes``, ``stable_at_zero``
        (at the arc's first point), ``rest`` (the unloaded state), ``points`` (the arc's
        points z) and ``arc`` (the curve walked).

    Raises
    ------
    NoInstability
        Stable up to `LOAD_MAX`.
    ConvergenceError
        The continuation failed at the smallest step (load, iteration, residual).
    """
    from ..stability.bifurcation import NoInstability
    arc = arc if arc is not None else LoadArc(scene, nodes, coarser)
    z = arc.start()
    lam = arc.least_stable(z)
    points = [(z, lam)]
    if lam.real > 0.0:
        return _result(arc, 0.0, _kind(scene, lam), lam, points, stable_at_zero=False)
    ahead = np.zeros_like(z)
    ahead[-1] = 1.0
    t = arc.tangent(z, ahead)
    ds = ARC_STEP
    while True:
        try:
            z_new, its = arc.correct(z, t, ds)
        except ConvergenceError as exc:
            ds *= 0.5
            if ds < ARC_MIN_STEP:
                raise ConvergenceError(f"3D statics along the load: the continuation stalled "
                                       f"at follower_density = {arc.load(z):.6g} N/m",
                                       time=None, iteration=exc.iteration,
                                       residual=exc.residual) from None
            continue
        t_new = arc.tangent(z_new, t)
        if its > ARC_MAX_ITERATIONS or (t * arc.weight) @ (t_new * arc.weight) < ARC_MIN_COS:
            # a slow corrector or a sharp turn of the tangent: the step may have jumped to
            # another branch across a fold; shorter steps follow this one
            ds *= 0.5
            if ds < ARC_MIN_STEP:
                raise ConvergenceError(f"3D statics along the load: the branch turns too "
                                       f"sharply at follower_density = {arc.load(z):.6g} N/m",
                                       time=None, iteration=its, residual=float("nan"))
            continue
        if t[-1] > 0.0 >= t_new[-1]:
            # the load turned back: a fold between z and z_new
            sigma = brentq(lambda s_: arc.tangent(arc.correct(z, t, s_)[0], t)[-1], 0.0, ds,
                           xtol=ARC_TOL)
            z_fold = arc.correct(z, t, sigma)[0]
            points.append((z_fold, None))
            return _result(arc, arc.load(z_fold), "fold", complex(0.0), points)
        lam_new = arc.least_stable(z_new) if arc.load(z_new) >= quiet_below else None
        if lam_new is not None and lam_new.real > 0.0:
            sigma = brentq(lambda s_: arc.least_stable(arc.correct(z, t, s_)[0]).real, 0.0, ds,
                           xtol=ARC_TOL)
            z_cr = arc.correct(z, t, sigma)[0]
            lam_cr = arc.least_stable(z_cr)
            points.append((z_cr, lam_cr))
            return _result(arc, arc.load(z_cr), _kind(scene, lam_cr), lam_cr, points)
        z, t = z_new, t_new
        points.append((z, lam_new))
        if arc.load(z) > LOAD_MAX * arc.scale:
            raise NoInstability(f"the rest state is stable up to follower_density = "
                                f"{LOAD_MAX * arc.scale:g} N/m")
        if its <= 4:
            ds = min(2.0 * ds, ARC_MAX_STEP)


def _result(arc: LoadArc, value, kind, lam, points, *, stable_at_zero=True) -> dict:
    return {"value": float(value), "kind": kind, "frequency": abs(lam.imag), "eigenvalue": lam,
            "loads": [arc.load(z) for z, _ in points],
            "growth": [float("nan") if v is None else v.real for _, v in points],
            "nodes": arc.nodes, "stable_at_zero": stable_at_zero, "rest": arc.rest,
            "points": [z for z, _ in points], "arc": arc}
