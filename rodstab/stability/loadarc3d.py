"""A 3D rest state kept under a follower load, as a curve in (state, load), by Chebyshev
collocation: the spectral counterpart of `rodstab.sim.loaded3d.LoadArc`.

The unknowns are z = (U, mu): the collocated statics' scaled unknowns U (force, curvature,
quaternion, position at the N + 1 Lobatto points, `rodstab.stability.statics3d`) and the load
mu = F L^3 / EI1.  Each point solves R(U, mu) = 0 with the pseudo-arclength condition, by Newton
on the bordered matrix; the residual is linear in the load, so dR/dmu is one difference.  The
stability of a point is the least stable eigenvalue of the Chebyshev pencil about it
(`rodstab.stability.pencil3d`).  `rodstab.sim.loaded3d.loaded_branch_critical` walks either
arc, so the spectral one finds its fold or crossing by the same steps, guards and Brent
location as the grid's, with exponential instead of O(h^2) convergence in the degree.
"""
from __future__ import annotations

import time
import warnings

import numpy as np
import scipy.linalg as sla

from ..errors import ConvergenceError
from ..scene import Scene
from .pencil3d import least_stable as pencil_least_stable
from .statics3d import FIELDS, ChebyshevRest3D, _Collocation, _start_from

__all__ = ["ChebyshevLoadArc"]

#: the corrector keeps its factorisation while each step is at most this fraction of the last
CHORD_RATE = 0.2


class ChebyshevLoadArc:
    """The rest state of a scene at one Chebyshev degree as a curve in (state, load).

    Parameters
    ----------
    scene : Scene
        Its follower density is ignored: the curve starts at the unloaded rest state.
    N : int
        Chebyshev degree.
    start : SpatialRest or ChebyshevRest3D
        An unloaded rest state on the wanted branch (the grid's, or a coarser degree's).
    band : float
        Modulus (1/s) below which the pencil's eigenvalues are taken as resolved.
    first : (ChebyshevRest3D, float), optional
        A loaded state on the branch and its load (N/m), to start the curve there instead of
        at zero load (a coarser degree's point short of its critical load).
    """

    def __init__(self, scene: Scene, N: int, start, band: float, first=None):
        self.unloaded = scene.with_values(**{"loads.follower_density": 0.0})
        self.nodes = N                   # the degree, reported where the grid reports nodes
        self.band = band
        self.problem = _Collocation(self.unloaded, N)
        p = self.problem
        U, its, res = p.newton(_start_from(p, start))
        self.rest = p.result(U, its, res, time.perf_counter())
        self.scale = p.E0 / p.L ** 3                            # N/m per unit mu
        self.first = first
        n = U.size
        self.weight = np.r_[np.full(n, 1.0 / np.sqrt(n)), 1.0]

    # -- z = (U field-major, mu)
    def pack(self, rest: ChebyshevRest3D, mu: float) -> np.ndarray:
        p = self.problem
        return np.r_[_start_from(p, rest).T.ravel(), mu]

    def start(self) -> np.ndarray:
        """The curve's first point: the unloaded rest state, or ``first`` solved at this
        degree."""
        if self.first is None:
            return self.pack(self.rest, 0.0)
        rest, F = self.first
        p = self.problem
        p.load = F / self.scale
        U, _, _ = p.newton(_start_from(p, rest))
        return np.r_[U.T.ravel(), p.load]

    def _U(self, z: np.ndarray) -> np.ndarray:
        return z[:-1].reshape(FIELDS, -1).T

    def state(self, z: np.ndarray) -> ChebyshevRest3D:
        p = self.problem
        p.load = float(z[-1])
        U = self._U(z)
        return p.result(U, 0, float(np.max(np.abs(p.residual(U)))), time.perf_counter())

    def load(self, z: np.ndarray) -> float:
        """N/m."""
        return float(z[-1] * self.scale)

    def _residual(self, z) -> np.ndarray:
        p = self.problem
        p.load = float(z[-1])
        return p.residual(self._U(z))

    def _bordered(self, z, row) -> np.ndarray:
        """[dR/dU dR/dmu; row] at z, assembled in place."""
        p, U = self.problem, self._U(z)
        n = U.size
        M = np.empty((n + 1, n + 1))
        p.load = float(z[-1])
        R = p.residual(U)
        p.load = float(z[-1]) + 1.0
        M[:n, n] = p.residual(U) - R                         # linear in the load
        p.load = float(z[-1])
        M[:n, :n] = p.jacobian(U)
        M[n] = row
        return M

    def _factor(self, M, it):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", sla.LinAlgWarning)
            lu = sla.lu_factor(M, check_finite=False)
        if not np.all(np.isfinite(lu[0])) or np.any(np.diag(lu[0]) == 0.0):
            raise ConvergenceError("Chebyshev 3D statics along the load: the bordered matrix "
                                   "is singular", time=None, iteration=it,
                                   residual=float("nan"))
        return lu

    def tangent(self, z: np.ndarray, previous: np.ndarray) -> np.ndarray:
        """Unit tangent (in the weighted norm) at a point, oriented along ``previous``."""
        lu = self._factor(self._bordered(z, previous * self.weight), 0)
        e = np.zeros(z.size)
        e[-1] = 1.0
        t = sla.lu_solve(lu, e, check_finite=False)
        t /= np.linalg.norm(t * self.weight)
        return t if t @ (previous * self.weight ** 2) >= 0 else -t

    def correct(self, z0: np.ndarray, t: np.ndarray, ds: float, *, max_iter: int = 12):
        """The point at arclength ``ds`` from z0 along the tangent t: a chord iteration from
        z0 + ds t on the bordered matrix there, refactored where it contracts slowly.
        Returns (z, iterations); `ConvergenceError` on failure."""
        z = z0 + ds * t
        row = t * self.weight ** 2
        lu, last = None, None
        for it in range(1, max_iter + 1):
            R = self._residual(z)
            rhs = np.r_[R, row @ (z - z0) - ds]
            if lu is None:
                lu = self._factor(self._bordered(z, row), it)
            step = -sla.lu_solve(lu, rhs, check_finite=False)
            size = float(np.max(np.abs(step)))
            if last is not None and not size <= CHORD_RATE * last:
                lu = self._factor(self._bordered(z, row), it)
                step = -sla.lu_solve(lu, rhs, check_finite=False)
                size = float(np.max(np.abs(step)))
            last = size
            z = z + step
            if size < 1e-11 * max(1.0, float(np.max(np.abs(z)))):
                return z, it
        raise ConvergenceError(f"Chebyshev 3D statics along the load: Newton did not converge "
                               f"near follower_density = {self.load(z):.6g} N/m", time=None,
                               iteration=max_iter, residual=float(np.max(np.abs(R))))

    def at_load(self, start: ChebyshevRest3D, F: float) -> np.ndarray:
        """The point at follower density F (N/m), by Newton at fixed load from ``start``."""
        p = self.problem
        p.load = F / self.scale
        U, _, _ = p.newton(_start_from(p, start))
        return np.r_[U.T.ravel(), p.load]

    def crossing_near(self, start: ChebyshevRest3D, F0: float, *, rtol: float = 1e-12,
                      max_iter: int = 8):
        """The load (N/m) near F0 where the least stable eigenvalue's real part vanishes, by
        the secant method at fixed loads from F0 and F0 (1 - 1e-6) (a coarser degree's
        crossing: a Hopf pair or a divergence away from any fold).  Returns (F, eigenvalue,
        z); `ConvergenceError` when the secant does not settle in ``max_iter`` steps."""
        def growth(F, rest):
            z = self.at_load(rest, F)
            lam = self.least_stable(z)
            return lam, z

        Fa, Fb = F0, F0 * (1.0 - 1e-6)
        la, za = growth(Fa, start)
        lb, zb = growth(Fb, self.state(za))
        for it in range(1, max_iter + 1):
            if lb.real == la.real:
                break
            Fc = Fb - lb.real * (Fb - Fa) / (lb.real - la.real)
            lc, zc = growth(Fc, self.state(zb))
            Fa, la, za, Fb, lb, zb = Fb, lb, zb, Fc, lc, zc
            if abs(Fb - Fa) <= rtol * abs(Fb):
                return Fb, lb, zb
        raise ConvergenceError(f"Chebyshev 3D statics along the load: the secant for the "
                               f"crossing near follower_density = {F0:.6g} N/m did not settle",
                               time=None, iteration=max_iter, residual=abs(lb.real))

    def least_stable(self, z: np.ndarray) -> complex:
        """The least stable resolved eigenvalue (1/s) of the Chebyshev pencil at a point."""
        sc = self.unloaded.with_values(**{"loads.follower_density": self.load(z)})
        return pencil_least_stable(sc, self.state(z), self.band)
