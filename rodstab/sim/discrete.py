"""The box-scheme discretisation of the Kirchhoff rod in body-frame unknowns.

Unknowns per node (body-frame components, SI units), in this order::

    y = [v1 v2 v3 | w1 w2 w3 | f1 f2 f3 | k1 k2 k3]        (12 scalars)

with v the velocity, w = omega the angular velocity, f the internal force and k = kappa the
curvature/twist; q = B kappa and r = a3 (inextensible, unshearable).  The paper's Eqs. 1-4 read,
with every derivative taken in the body frame and e3 = a3 in body components,

    E1 = m (v_t + w x v) - (f_s + k x f) - F(v)                  = 0
    E2 = I w_t + w x I w - (B k_s + k x B k) + f x e3 - Q       = 0
    E3 = w x e3 - (v_s + k x v)                                  = 0
    E4 = k_t - (w_s + k x w)                                     = 0

F(v) holds the follower load (-F e3, constant in the body frame: the load rotates with the
tangent at no cost) and the drag law.  Each interval [s_{i-1}, s_i] carries one copy of E1-E4,
evaluated at the weighted point y_bar = (1 - a_s) y_{i-1} + a_s y_i with y_s = (y_i - y_{i-1}) / h;
a_s = 1/2 is the box (Keller, Crank-Nicolson in space) scheme, second order; a_s > 1/2 weights
towards s_i and damps the box scheme's node-to-node (Crank-Nicolson) noise at first order.

A planar scene (motion in the e1-e3 plane, bending about a2) uses the subset
``PLANAR = [v1, v3, w2, f1, f3, k2]`` of unknowns and the same subset of equations; the other six
stay zero exactly, so planar scenes solve a 6-per-node system.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..drag import DRAG_LAWS, DragLaw

V, W, FF, K = slice(0, 3), slice(3, 6), slice(6, 9), slice(9, 12)
#: the twelve columns of a nodal state, by name
V1, V2, V3, W1, W2, W3, F1, F2, F3, K1, K2, K3 = range(12)
PLANAR = np.array([0, 2, 4, 6, 8, 10])
FULL = np.arange(12)
E3 = np.array([0.0, 0.0, 1.0])


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise a x b for arrays of shape (n, 3) (np.cross costs more in overhead than in work)."""
    out = np.empty(a.shape if a.shape == b.shape else np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


def skew(a: np.ndarray) -> np.ndarray:
    """Cross-product matrices: skew(a) @ b = a x b; a has shape (..., 3), result (..., 3, 3)."""
    z = np.zeros(a.shape[:-1])
    return np.stack([np.stack([z, -a[..., 2], a[..., 1]], -1),
                     np.stack([a[..., 2], z, -a[..., 0]], -1),
                     np.stack([-a[..., 1], a[..., 0], z], -1)], -2)


@dataclass(frozen=True)
class PlanarMaps:
    """The planar residual's matrices (`RodOperator.planar_maps`).

    Attributes
    ----------
    interval : ndarray, shape (36, 6)
        Over [yd, yp, yb] (interval rates, differences and averages, 12 columns each).
    nodal : ndarray, shape (48, 6)
        Over [ydot_{i-1}, ydot_i, y_{i-1}, y_i]: the averaging and differencing folded in.
    products : ndarray, shape (6, 6)
        Over the products yb[:, left] * yb[:, right].
    left, right : ndarray of int, shape (6,)
    """

    interval: np.ndarray
    nodal: np.ndarray
    products: np.ndarray
    left: np.ndarray
    right: np.ndarray


@dataclass(frozen=True)
class RodOperator:
    """Discrete equations of one rod on a uniform grid.

    Parameters
    ----------
    length : float
        Rod length L (m).
    nodes : int
        Grid points N + 1 (N intervals of width h = L / N).
    mass : float
        Mass per unit length m (kg/m); 0 gives the overdamped limit.
    inertia : ndarray, shape (3,)
        Diagonal of the rotational inertia per length (kg m).
    stiffness : ndarray, shape (3,)
        Diagonal of B = diag(EI1, EI2, GJ) (N m^2).
    follower_density : float
        Compressive tangential load per length F (N/m), acting along -a3.
    drag : DragLaw
        Drag law from `rodstab.drag.DRAG_LAWS`.
    drag_coeffs : tuple of float
        Its prefactors (cn, ct).
    space_weight : float
        a_s in [1/2, 1] (see module docstring).
    """

    length: float
    nodes: int
    mass: float
    inertia: np.ndarray
    stiffness: np.ndarray
    follower_density: float = 0.0
    drag: DragLaw = DRAG_LAWS["none"]
    drag_coeffs: tuple[float, float] = (0.0, 0.0)
    space_weight: float = 0.5

    @property
    def h(self) -> float:
        return self.length / (self.nodes - 1)

    @property
    def s(self) -> np.ndarray:
        """Node arc lengths, shape (N + 1,)."""
        return np.linspace(0.0, self.length, self.nodes)

    def averages(self, y: np.ndarray):
        """Interval values y_bar and differences y_s of nodal values y, shape (N+1, 12)."""
        a = self.space_weight
        return (1.0 - a) * y[:-1] + a * y[1:], (y[1:] - y[:-1]) / self.h

    def residual(self, ydot: np.ndarray, y: np.ndarray, follower: float | None = None):
        """Interval residuals E1-E4, shape (N, 12), from nodal ydot and y of shape (N + 1, 12).

        ``follower`` overrides the follower load density (N/m), e.g. for a ramp.
        """
        yd = self.averages(ydot)[0]
        yb, yp = self.averages(y)
        return self.interval_residual(yd, yb, yp, follower)

    def interval_residual(self, yd, yb, yp, follower=None):
        """E1-E4 from interval values: y_bar_t ``yd``, y_bar ``yb`` and y_s ``yp``, each (N, 12)."""
        v, w, f, k = yb[:, V], yb[:, W], yb[:, FF], yb[:, K]
        B, I = self.stiffness, self.inertia
        load = self.drag.force(v, self.drag_coeffs)
        load[:, 2] -= self.follower_density if follower is None else follower
        r = np.empty_like(yb)
        r[:, V] = (self.mass * (yd[:, V] + cross(w, v)) - yp[:, FF] - cross(k, f) - load)
        r[:, W] = (I * yd[:, W] + cross(w, I * w) - B * yp[:, K] - cross(k, B * k)
                   + cross(f, E3))
        r[:, FF] = cross(w, E3) - yp[:, V] - cross(k, v)
        r[:, K] = yd[:, K] - yp[:, W] - cross(k, w)
        return r

    def jacobians(self, yb: np.ndarray):
        """Derivatives of the interval residual at interval values ``yb`` (N, 12).

        Returns
        -------
        J_ydot, J_y, J_ys : ndarray, shape (N, 12, 12) or (12, 12)
            With respect to y_bar_t, y_bar and y_s.  J_ydot and J_ys do not depend on the state
            and are returned as single (12, 12) matrices.
        """
        n = yb.shape[0]
        v, w, f, k = yb[:, V], yb[:, W], yb[:, FF], yb[:, K]
        B, I, m = self.stiffness, self.inertia, self.mass
        Sv, Sw, Sf, Sk = skew(v), skew(w), skew(f), skew(k)
        Se3 = skew(E3)
        J = np.zeros((n, 12, 12))
        # E1
        J[:, V, V] = m * Sw - self.drag.jacobian(v, self.drag_coeffs)
        J[:, V, W] = -m * Sv
        J[:, V, FF] = -Sk
        J[:, V, K] = Sf
        # E2
        J[:, W, W] = Sw * I[None, None, :] - skew(I * w)
        J[:, W, FF] = -Se3
        J[:, W, K] = -Sk * B[None, None, :] + skew(B * k)
        # E3
        J[:, FF, V] = -Sk
        J[:, FF, W] = -Se3
        J[:, FF, K] = Sv
        # E4
        J[:, K, W] = -Sk
        J[:, K, K] = Sw
        Jd = np.zeros((12, 12))
        Jd[V, V] = m * np.eye(3)
        Jd[W, W] = np.diag(I)
        Jd[K, K] = np.eye(3)
        Jp = np.zeros((12, 12))
        Jp[V, FF] = -np.eye(3)
        Jp[W, K] = -np.diag(B)
        Jp[FF, V] = -np.eye(3)
        Jp[K, W] = -np.eye(3)
        return Jd, J, Jp

    def planar_residual(self, yd, yb, yp, follower=None):
        """E1-E4 restricted to the planar rows [E1_1, E1_3, E2_2, E3_1, E3_3, E4_2], shape (N, 6).

        Same equations as `interval_residual` with v2 = w1 = w3 = f2 = k1 = k3 = 0
        (`planar_maps`): a planar step costs a third of the 3D arithmetic.
        """
        maps = self.planar_maps
        r = np.concatenate([yd, yp, yb], axis=1) @ maps.interval
        return self._planar_rest(r, yb, follower)

    def planar_nodal_residual(self, ydot, y, follower=None):
        """`planar_residual` from the nodal rates ``ydot`` and values ``y`` (N + 1, 12): the
        interval averages and differences folded into one product (the time step's residual,
        evaluated several times a step, is dominated by numpy's per-call cost, not by work)."""
        maps = self.planar_maps
        r = np.concatenate([ydot[:-1], ydot[1:], y[:-1], y[1:]], axis=1) @ maps.nodal
        a = self.space_weight
        return self._planar_rest(r, (1.0 - a) * y[:-1] + a * y[1:], follower)

    def _planar_rest(self, r, yb, follower):
        """Add the products of two unknowns, the follower load and a nonlinear drag to the
        linear part ``r`` of the planar residual."""
        maps = self.planar_maps
        r += (yb[:, maps.left] * yb[:, maps.right]) @ maps.products
        r[:, 1] += self.follower_density if follower is None else follower
        if not self.drag.linear:
            load = self.drag.force(yb[:, V], self.drag_coeffs)
            r[:, 0] -= load[:, 0]
            r[:, 1] -= load[:, 2]
        return r

    @cached_property
    def planar_maps(self) -> "PlanarMaps":
        """The planar rows of E1-E4 as matrices over the full 12 unknowns:
        r = yd @ Md + yp @ Mp + yb @ Mb + P @ Q + F e_2 (- a nonlinear drag), where
        P = [w2 v3, w2 v1, k2 f3, k2 f1, k2 v3, k2 v1] holds the products of unknowns:

            E1_1 = m (v1_t + w2 v3) - f1_s - k2 f3 - D1(v)
            E1_3 = m (v3_t - w2 v1) - f3_s + k2 f1 - D3(v) + F
            E2_2 = I2 w2_t - B2 k2_s - f1
            E3_1 = w2 - v1_s - k2 v3
            E3_3 = -v3_s + k2 v1
            E4_2 = k2_t - w2_s

        A linear drag law (Stokes, none) is folded into Mb."""
        m, I2, B2 = self.mass, self.inertia[1], self.stiffness[1]
        Md, Mp, Mb = np.zeros((12, 6)), np.zeros((12, 6)), np.zeros((12, 6))
        Md[V1, 0] = Md[V3, 1] = m
        Md[W2, 2] = I2
        Md[K2, 5] = 1.0
        Mp[F1, 0] = Mp[F3, 1] = Mp[V1, 3] = Mp[V3, 4] = Mp[W2, 5] = -1.0
        Mp[K2, 2] = -B2
        Mb[F1, 2] = -1.0
        Mb[W2, 3] = 1.0
        if self.drag.linear:
            # the force of each unit velocity: the drag's matrix (rows v, columns force)
            D = self.drag.force(np.eye(3), self.drag_coeffs)
            for col, comp in ((0, 0), (1, 2)):
                Mb[V1, col] -= D[0, comp]
                Mb[V3, col] -= D[2, comp]
        Q = np.zeros((6, 6))
        Q[0, 0], Q[2, 0] = m, -1.0
        Q[1, 1], Q[3, 1] = -m, 1.0
        Q[4, 3], Q[5, 4] = -1.0, 1.0
        a, h = self.space_weight, self.h
        nodal = np.vstack([(1 - a) * Md, a * Md, (1 - a) * Mb - Mp / h, a * Mb + Mp / h])
        return PlanarMaps(interval=np.vstack([Md, Mp, Mb]), nodal=nodal, products=Q,
                          left=np.array([W2, W2, K2, K2, K2, K2]),
                          right=np.array([V3, V1, F3, F1, V3, V1]))

    def planar_jacobians(self, yb: np.ndarray):
        """`jacobians` restricted to PLANAR rows and columns, built directly."""
        n = yb.shape[0]
        v1, v3, w2 = yb[:, 0], yb[:, 2], yb[:, 4]
        f1, f3, k2 = yb[:, F1], yb[:, F3], yb[:, K2]
        m = self.mass
        dd = self.drag.jacobian(yb[:, V], self.drag_coeffs)
        J = np.zeros((n, 6, 6))
        # columns: 0 v1, 1 v3, 2 w2, 3 f1, 4 f3, 5 k2
        J[:, 0, 0] = -dd[:, 0, 0]
        J[:, 0, 1] = m * w2 - dd[:, 0, 2]
        J[:, 0, 2] = m * v3
        J[:, 0, 4] = -k2
        J[:, 0, 5] = -f3
        J[:, 1, 0] = -m * w2 - dd[:, 2, 0]
        J[:, 1, 1] = -dd[:, 2, 2]
        J[:, 1, 2] = -m * v1
        J[:, 1, 3] = k2
        J[:, 1, 5] = f1
        J[:, 2, 3] = -1.0
        J[:, 3, 1] = -k2
        J[:, 3, 2] = 1.0
        J[:, 3, 5] = -v3
        J[:, 4, 0] = k2
        J[:, 4, 5] = v1
        Jd = np.diag([m, m, self.inertia[1], 0.0, 0.0, 1.0])
        Jp = np.zeros((6, 6))
        Jp[0, 3] = Jp[1, 4] = Jp[3, 0] = Jp[4, 1] = Jp[5, 2] = -1.0
        Jp[2, 5] = -self.stiffness[1]
        return Jd, J, Jp

    def node_blocks(self, yb: np.ndarray, c_ydot: float, c_y: float, comps: np.ndarray):
        """Derivatives of the interval residuals with respect to the two nodes' unknowns.

        The unknown is y_{n+1}; the residual sees it through ydot (factor ``c_ydot``) and y
        (factor ``c_y``).  Returns shape (N, nc, 2 nc) restricted to ``comps``.
        """
        planar = comps.size == PLANAR.size and np.array_equal(comps, PLANAR)
        Jd, J, Jp = self.planar_jacobians(yb) if planar else self.jacobians(yb)
        a, h = self.space_weight, self.h
        base = c_y * J
        left = (1.0 - a) * base - (c_y / h) * Jp + (c_ydot * (1.0 - a)) * Jd
        right = a * base + (c_y / h) * Jp + (c_ydot * a) * Jd
        if not planar:
            sel = np.ix_(np.arange(J.shape[0]), comps, comps)
            left, right = left[sel], right[sel]
        return np.concatenate([left, right], axis=2)


def boundary_components(kind: str, planar: bool) -> np.ndarray:
    """Components fixed at an end of the given kind (3D indices into y), from
    `rodstab.model.ENDS`.

    clamped: v = prescribed, w = 0; pinned: v = prescribed, k = 0 (moment free); hinged:
    v = prescribed, w1 = w3 = 0 (turns about a2 only), k2 = 0 (free about it); free: f = applied
    tip load, k = 0.
    """
    from ..model import end
    cols = np.array(end(kind).fixed)
    return cols[np.isin(cols, PLANAR)] if planar else cols
