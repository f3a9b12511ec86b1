"""The defining systems of the critical points, for either family of perturbations.

Each locates one kind of loss of stability on a branch of rest states by Newton on its
defining system, from a bracket or a seed found by following the trusted spectrum:

* `hopf_point`: (K + i w C - w^2 M) x = 0 with a normalisation (kind ``hopf``);
* `flutter_point`: an undamped Jordan chain (K - mu M) x = 0, (K - mu M) y = M x (``flutter``);
* `null_vector_system` / `real_crossing`: K x = 0 (``fold`` or ``divergence``, told apart by
  whether the static residual's load derivative lies in the range of K);
* `fold_system`: the static branch's limit point, R(u, p) = 0, J(u, p) x = 0 (``fold``);
* `drift_point`: a real eigenvalue through zero beside a symmetry's neutral modes (``drift``).

They read the branch through the `Branch` protocol, which the in-plane branch
(`rodstab.stability.bifurcation`) and the out-of-plane branch
(`rodstab.stability.outofplane`) both provide.
"""
from __future__ import annotations

from typing import Protocol

import numpy as np

from ..errors import ConvergenceError, UnresolvedSpectrum
from ..scene import Scene
from .base_state import BaseState, Discretization
from .linear import Operators


class Branch(Protocol):
    """Rest states and their perturbation operators along one load p (dimensionless), at one
    Chebyshev degree N."""

    scene: Scene
    param: str
    N: int
    scale: float

    def state(self, p: float) -> BaseState:
        """The rest state at load p."""

    def ops(self, p: float) -> Operators:
        """M, C, K of the perturbations about the rest state at p."""

    def dops(self, p: float) -> tuple[np.ndarray, np.ndarray]:
        """(dK/dp, dC/dp)."""


class Tracker(Protocol):
    """Trusted spectra along a branch: those that agree between degree N (``lo``) and the
    refinement (``hi``)."""

    lo: Branch
    hi: Branch
    rate: float

    def spectrum(self, p: float, vectors: bool = True):
        """(trusted eigenvalues, their modes or None) at load p."""

    def growth(self, p: float):
        """(growth rate in units of 1/T, eigenvalue, mode) of the least stable trusted one."""


#: relative Newton step below which a step that no longer shrinks is rounding (the defining
#: systems' load derivatives are central differences, accurate to ~1e-10 of the step)
ROUNDING_STEP = 1e-8


def solve_defining(fun, z0: np.ndarray, *, tol: float = 1e-12, max_iter: int = 30):
    """Plain Newton on fun(z) -> (F, J); returns (z, iterations, max|F|).

    Converged when the step is below ``tol`` relative to z, or when it is below `ROUNDING_STEP`
    and has stopped shrinking (the rounding floor of the residual reached)."""
    z = z0.copy()
    prev = np.inf
    for it in range(1, max_iter + 1):
        F, J = fun(z)
        try:
            dz = np.linalg.solve(J, -F)
        except np.linalg.LinAlgError:
            raise ConvergenceError("defining-system Jacobian is singular", time=None,
                                   iteration=it, residual=float(np.max(np.abs(F)))) from None
        z = z + dz
        step = np.max(np.abs(dz)) / max(1.0, np.max(np.abs(z)))
        if step < tol or (step < ROUNDING_STEP and step > 0.5 * prev):
            F, _ = fun(z)
            return z, it, float(np.max(np.abs(F)))
        prev = step
    F, _ = fun(z)
    raise ConvergenceError("defining-system Newton did not converge", time=None,
                           iteration=max_iter, residual=float(np.max(np.abs(F))))


def hopf_point(branch: Branch, x0: np.ndarray, w0: float, p0: float):
    n = x0.size
    c = x0 / np.vdot(x0, x0)

    def fun(z):
        x = z[:n] + 1j * z[n:2 * n]
        w, p = z[2 * n], z[2 * n + 1]
        o = branch.ops(p)
        dK, dC = branch.dops(p)
        A = o.K + 1j * w * o.C - w * w * o.M
        Ax = A @ x
        nrm = np.vdot(c, x) - 1.0
        F = np.concatenate([Ax.real, Ax.imag, [nrm.real, nrm.imag]])
        J = np.zeros((2 * n + 2, 2 * n + 2))
        J[:n, :n], J[n:2 * n, :n] = A.real, A.imag
        J[:n, n:2 * n], J[n:2 * n, n:2 * n] = -A.imag, A.real
        dw = (1j * o.C - 2 * w * o.M) @ x
        dp = (dK + 1j * w * dC) @ x
        J[:2 * n, 2 * n] = np.concatenate([dw.real, dw.imag])
        J[:2 * n, 2 * n + 1] = np.concatenate([dp.real, dp.imag])
        a = c.conj()
        J[2 * n, :n], J[2 * n, n:2 * n] = a.real, -a.imag
        J[2 * n + 1, :n], J[2 * n + 1, n:2 * n] = a.imag, a.real
        return F, J

    z0 = np.concatenate([x0.real, x0.imag, [w0, p0]])
    z, its, res = solve_defining(fun, z0)
    return {"p": z[-1], "frequency": abs(z[2 * n]), "mode": z[:n] + 1j * z[n:2 * n],
            "iterations": its, "residual": res, "w": z[2 * n]}


def flutter_point(branch: Branch, x0: np.ndarray, y0: np.ndarray, mu0: float, p0: float):
    n = x0.size
    c = x0 / (x0 @ x0)

    def fun(z):
        x, y, mu, p = z[:n], z[n:2 * n], z[2 * n], z[2 * n + 1]
        o = branch.ops(p)
        dK, _ = branch.dops(p)
        A = o.K - mu * o.M
        F = np.concatenate([A @ x, A @ y - o.M @ x, [c @ x - 1.0, c @ y]])
        J = np.zeros((2 * n + 2, 2 * n + 2))
        J[:n, :n] = A
        J[n:2 * n, :n] = -o.M
        J[n:2 * n, n:2 * n] = A
        J[:n, 2 * n] = -o.M @ x
        J[n:2 * n, 2 * n] = -o.M @ y
        J[:n, 2 * n + 1] = dK @ x
        J[n:2 * n, 2 * n + 1] = dK @ y
        J[2 * n, :n] = c
        J[2 * n + 1, n:2 * n] = c
        return F, J

    z, its, res = solve_defining(fun, np.concatenate([x0, y0, [mu0, p0]]))
    mu = z[2 * n]
    return {"p": z[-1], "frequency": float(np.sqrt(max(mu, 0.0))), "mode": z[:n], "y": z[n:2 * n],
            "mu": mu, "iterations": its, "residual": res}


def null_vector_system(branch, x0: np.ndarray, p0: float):
    """Newton on K(p) x = 0, c . x = 1 (c = x0 / |x0|^2; unknowns x, p): a real eigenvalue at
    zero.  ``branch`` gives ``ops(p).K`` and ``dops(p) = (dK/dp, dC/dp)``.

    Returns (z = [x, p], iterations, residual).
    """
    n = x0.size
    c = x0 / (x0 @ x0)

    def fun(z):
        x, p = z[:n], z[n]
        o = branch.ops(p)
        dK, _ = branch.dops(p)
        F = np.concatenate([o.K @ x, [c @ x - 1.0]])
        J = np.zeros((n + 1, n + 1))
        J[:n, :n] = o.K
        J[:n, n] = dK @ x
        J[n, :n] = c
        return F, J

    return solve_defining(fun, np.concatenate([x0, [p0]]))


def flutter_from_bracket(branch, tracker, p_a: float, p_b: float, lam_b: complex) -> dict:
    """Flutter of an undamped system bracketed in [p_a stable, p_b unstable].

    Seeds the Jordan-chain Newton (`flutter_point`) from the two real mu = w^2 at p_a that merge:
    the load where their gap (m1 - m2)^2, linear in p near the merger, meets the growth at p_b,
    mu0 their mean, x0 the mode and y0 the least-squares generalized vector.
    """
    mu_b = -(lam_b ** 2)
    lam, V = tracker.spectrum(p_a)
    mu = -(lam ** 2)
    pos = np.flatnonzero(lam.imag > 0)
    pair = pos[np.argsort(np.abs(mu[pos] - mu_b.real))[:2]]
    m1, m2 = mu[pair].real
    gA, gB = (m1 - m2) ** 2, -4.0 * mu_b.imag ** 2
    p0 = p_a + (p_b - p_a) * gA / (gA - gB)
    mu0 = 0.5 * (m1 + m2)
    x0 = real_vector(V[:, pair[0]])
    ops = branch.ops(p0)
    A = ops.K - mu0 * ops.M
    c = x0 / (x0 @ x0)
    y0 = np.linalg.lstsq(np.vstack([A, c]), np.concatenate([ops.M @ x0, [0.0]]), rcond=None)[0]
    out = flutter_point(branch, x0, y0, mu0, p0)
    out["kind"] = "flutter"
    return out


def real_crossing(branch: Branch, x0: np.ndarray, p0: float):
    n = x0.size
    z, its, res = null_vector_system(branch, x0, p0)
    p = z[-1]
    # fold or divergence: is the load derivative of the static residual in the range of K?
    K = branch.ops(p).K
    U, _, _ = np.linalg.svd(K)
    psi = U[:, -1]
    Rp = branch.static_dp(p)
    turning = abs(psi @ Rp) > 1e-6 * np.linalg.norm(Rp)
    return {"p": p, "frequency": 0.0, "mode": z[:n], "iterations": its, "residual": res,
            "kind": "fold" if turning else "divergence"}


def fold_system(scene: Scene, param: str, N: int, pars, u0: np.ndarray, x0: np.ndarray,
                 p0: float):
    """Limit point of the static branch: R(u, p) = 0, J(u, p) x = 0, c.x = 1 (unknowns u, x, p).

    ``pars`` are the dimensional values of the other parameters (``param`` is the unknown).
    """
    disc = Discretization(scene, N)
    n = disc.size
    c = x0 / (x0 @ x0)
    k = {"follower_density": 0, "tip_follower": 1}[param]
    base = list(disc.dimensionless(pars))

    def args(p):
        a = list(base)
        a[k] = p
        return a

    def fun(z):
        u, x, p = z[:n], z[n:2 * n], z[2 * n]
        a = args(p)
        J = disc.jacobian(u, *a)
        F = np.concatenate([disc.residual(u, *a), J @ x, [c @ x - 1.0]])
        G = np.zeros((2 * n + 1, 2 * n + 1))
        G[:n, :n] = J
        G[:n, 2 * n] = disc.param_derivative(u, param, *a)
        G[n:2 * n, :n] = disc.jacobian_derivative(u, x, *a)
        G[n:2 * n, n:2 * n] = J
        G[n:2 * n, 2 * n] = disc.jacobian_param_derivative(u, x, param, *a)
        G[2 * n, n:2 * n] = c
        return F, G

    z, its, res = solve_defining(fun, np.concatenate([u0, x0, [p0]]))
    return {"p": z[2 * n], "frequency": 0.0, "mode": z[n:2 * n], "u": z[:n], "iterations": its,
            "residual": res, "kind": "fold"}


def kernel(K: np.ndarray, gap: float = 1e-9):
    """Orthonormal bases (R right, L left) of the numerical kernel of K: the singular vectors
    whose singular values lie below ``gap`` times the largest (at least one)."""
    U, sv, Vh = np.linalg.svd(K)
    k = max(1, int(np.sum(sv < gap * sv[0])))
    return Vh[-k:].T, U[:, -k:]


def dynamic_kernel(K: np.ndarray, B: np.ndarray, gap: float = 1e-9):
    """`kernel` of K without the directions that B annihilates as well.

    A direction with K r = 0 and B r = 0 makes the pencil lambda B + K singular and carries no
    eigenvalue: the uniform twist of an overdamped straight rod with no rotational drag is one.
    Only the rest can gain a Jordan chain.
    """
    R, L = kernel(K, gap)
    scale = gap * max(np.abs(B).max(), 1e-300)
    _, sr, Vh = np.linalg.svd(B @ R)
    R = R @ Vh[:int(np.sum(sr > scale))].T
    U, sl, _ = np.linalg.svd(L.T @ B)
    L = L @ U[:, :int(np.sum(sl > scale))]
    return R, L


def aligned(Q: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """The basis of span(Q) closest to ``ref`` (orthogonal Procrustes), so that quantities
    built on it vary smoothly with the load although the SVD picks any basis of the kernel."""
    W, _, Zt = np.linalg.svd(Q.T @ ref)
    return Q @ (W @ Zt)


def drift_point(branch: Branch, neutral: int, rate: float, p_a: float, p_b: float,
           tol: float = 1e-11, max_iter: int = 40):
    """A real eigenvalue through zero next to a symmetry's neutral modes (kind ``drift``).

    K(p) R = 0 for every load, R the symmetry modes (e.g. the rigid rotations about a pin), so
    the bordered system K x = 0, c.x = 1 is singular at every p.  Another eigenvalue reaches
    zero where lambda = 0 gains a Jordan chain: K y = -B R c (B = C damped, else M) is solvable
    for some c, i.e. g(p) = det(L^T B R) = 0 with L the left kernel.  With one symmetry mode
    this is l^T B r.  Directions that B annihilates too are left out (`dynamic_kernel`); where
    more than one remain, the SVD returns any basis of the kernel, so the bases are aligned to
    those of the first load and g is smooth in p.  Its root is found by the secant method.
    """
    ref = {}

    def g(p):
        o = branch.ops(p)
        B = o.C if o.damped else o.M
        R, L = dynamic_kernel(o.K, B)
        if R.shape[1] != L.shape[1] or R.shape[1] == 0:
            raise UnresolvedSpectrum(f"drift: the symmetry modes at {p:.6g} span "
                                     f"{R.shape[1]} right and {L.shape[1]} left directions",
                                     N=getattr(branch, "N", None))
        if not ref or ref["R"].shape != R.shape:
            ref["R"], ref["L"] = R, L
        R, L = aligned(R, ref["R"]), aligned(L, ref["L"])
        return float(np.linalg.det(L.T @ B @ R)), (R, L, B)

    fa, _ = g(p_a)
    fb, parts = g(p_b)
    for it in range(1, max_iter + 1):
        p_new = p_b - fb * (p_b - p_a) / (fb - fa)
        p_a, fa, p_b = p_b, fb, p_new
        fb, parts = g(p_b)
        if abs(p_b - p_a) < tol * max(1.0, abs(p_b)):
            break
    else:
        raise ConvergenceError("drift secant did not converge", time=None, iteration=max_iter,
                               residual=abs(fb))
    # the crossing mode is the Jordan vector: K y = -B r with r = R c, c the null vector of
    # L^T B R (y orthogonal to the kernel)
    R, L, B = parts
    o = branch.ops(p_b)
    c = np.linalg.svd(L.T @ B @ R)[2][-1]
    r = R @ c
    y = np.linalg.lstsq(o.K, -B @ r, rcond=None)[0]
    y -= R @ (R.T @ y)
    return {"p": p_b, "frequency": 0.0, "mode": y / np.linalg.norm(y), "iterations": it,
            "residual": abs(fb), "kind": "drift", "neutral": neutral}


def real_vector(v: np.ndarray) -> np.ndarray:
    """A complex mode of a real eigenvalue rotated to be real."""
    k = int(np.argmax(np.abs(v)))
    r = (v * np.exp(-1j * np.angle(v[k]))).real
    return r / np.linalg.norm(r)


