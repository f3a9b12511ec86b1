"""Independent high-precision reference values for classical rod and beam results.

Everything here is *computed* (mpmath, arbitrary precision); no result is typed in.  The
functions are meant as ground truth for the tests of the simulation and stability modules and
for the numbers quoted in the documentation.  Each quantity can be obtained by at least two
independent routes (a ``method`` argument), and ``tests/test_reference.py`` checks them against
each other.

Conventions
-----------
Uniform Euler-Bernoulli beam of bending stiffness EI, mass per length m and length L, clamped at
s = 0 unless the support string says otherwise.  Lengths are scaled by L (s in [0, 1]) and time
by ``sqrt(m L**4 / EI)``, so a dimensionless circular frequency is
``Omega = omega * sqrt(m L**4 / EI)`` and the free-vibration modes ``w(s) exp(i Omega t)`` of the
loaded cantilever solve the eigenproblem

    w'''' + c(s) w'' = mu w,        mu = Omega**2,
    w(0) = w'(0) = 0,  w''(1) = w'''(1) = 0,

with ``c(s) = p + q (1 - s)``, ``p = P L**2/EI`` a compressive tangential (follower) tip force
and ``q = q_dim L**3/EI`` a uniform compressive tangential load per length.  Derivation from
the nonlinear balance laws (planar, load along minus the tangent ``t = r'``): the contact force
``n`` obeys ``n' - q t = m r_tt`` with ``n(L) = -P t(L)``.  In the straight state
``n0 = -(P + q (L - s)) e3``, i.e. the axial force is ``N(s) = -(P + q (L - s))``.  To first
order the transverse component of ``n`` is ``N w' - EI w'''`` and that of the load is
``-q w'``; hence ``m w_tt = (N w' - EI w''')' - q w' = -EI w'''' + N w''`` because ``N' = q``
cancels the follower term.  At the tip, ``N(L) w'(L) - EI w'''(L) = -P w'(L)`` gives the
shear-free condition ``w'''(L) = 0``.  (For a *dead* distributed load the ``N' w'`` term would
survive.)

The overdamped filament (no inertia, Stokes drag zeta per length) obeys the same operator:
``zeta w_t = -EI w'''' - F (L - s) w''``; with time scaled by ``zeta L**4 / EI`` and
``w = W exp(lambda t)`` one gets the eigenproblem above with ``c = beta (1 - s)``,
``beta = F L**3/EI`` and ``mu = -lambda``.  Flutter of the inertial rod is the merging of two
real ``mu``; the overdamped (Hopf) onset is a complex pair ``mu`` reaching ``Re mu = 0``.

Precision
---------
Every function takes ``dps`` (decimal digits, default 30); the work is done with a few guard
digits more.  By default plain Python floats are returned; ``as_mpf=True`` returns mpmath
numbers carrying the full precision.  Results are cached per ``(arguments, dps)``.
"""
from __future__ import annotations

import functools
import math

import mpmath
import numpy as np

__all__ = [
    "BEAM_SUPPORTS",
    "TORSION_SUPPORTS",
    "beam_roots",
    "beam_frequency_function",
    "torsion_frequencies",
    "follower_determinant",
    "beck_determinant",
    "beck_critical_load",
    "leipholz_critical_load",
    "overdamped_follower_filament",
    "collocation_eigenvalues",
    "elastica_clamped_clamped",
    "elastica_clamped_clamped_k",
    "elastica_k_from_end_to_end",
    "elastica_clamped_clamped_shooting",
]

_GUARD = 10  # guard digits used internally

BEAM_SUPPORTS = ("clamped-free", "clamped-clamped", "pinned-pinned", "clamped-pinned",
                 "pinned-free", "free-free")
TORSION_SUPPORTS = ("clamped-free", "clamped-clamped", "free-free")


def _out(x, as_mpf):
    return x if as_mpf else float(x)


def _check_dps(dps):
    if isinstance(dps, bool) or not isinstance(dps, int) or dps < 15:
        raise ValueError(f"dps must be an integer >= 15, got {dps!r}")


def _check_n(n):
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ValueError(f"n must be a positive integer, got {n!r}")


# --------------------------------------------------------------------------------------------
# 1. Euler-Bernoulli beam frequencies
# --------------------------------------------------------------------------------------------

def beam_frequency_function(support: str, lam):
    """Frequency function of the unloaded uniform beam, in a form bounded for large ``lam``.

    Parameters
    ----------
    support : str
        One of `BEAM_SUPPORTS`.
    lam : mpmath number
        ``beta L``.

    Returns
    -------
    mpmath.mpf
        ``cos(lam) + 1/cosh(lam)`` (clamped-free, i.e. ``(1 + cos cosh)/cosh``),
        ``cos(lam) - 1/cosh(lam)`` (clamped-clamped, free-free), ``sin(lam)`` (pinned-pinned),
        ``sin(lam) - cos(lam) tanh(lam)`` (clamped-pinned, pinned-free: ``tan = tanh``).
    """
    mp = mpmath.mp
    if support == "clamped-free":
        return mp.cos(lam) + mp.sech(lam)
    if support in ("clamped-clamped", "free-free"):
        return mp.cos(lam) - mp.sech(lam)
    if support == "pinned-pinned":
        return mp.sin(lam)
    if support in ("clamped-pinned", "pinned-free"):
        return mp.sin(lam) - mp.cos(lam) * mp.tanh(lam)
    raise ValueError(f"support must be one of {' | '.join(BEAM_SUPPORTS)}, got {support!r}")


@functools.lru_cache(maxsize=None)
def _beam_roots(support, n, dps):
    mp = mpmath.mp
    with mp.workdps(dps + _GUARD):
        pi = mp.pi
        f = lambda x: beam_frequency_function(support, x)  # noqa: E731
        roots = []
        for k in range(1, n + 1):
            if support == "pinned-pinned":
                roots.append(k * pi)
                continue
            # brackets holding exactly one sign change each (see the docstring of beam_roots)
            if support == "clamped-free":
                a, b = (k - 1) * pi, k * pi
            elif support in ("clamped-clamped", "free-free"):
                a, b = k * pi, (k + 1) * pi
            else:  # tan = tanh
                a, b = k * pi, k * pi + pi / 2
            if k == 1 and support == "clamped-free":
                a = pi / 2
            fa, fb = f(a), f(b)
            if fa * fb >= 0:  # pragma: no cover - a bracketing error is a bug
                raise ArithmeticError(f"no sign change for {support} root {k}")
            x = mp.findroot(f, (a, b), solver="anderson")
            x = mp.findroot(f, x)  # Newton polish to full working precision
            if not a < x < b:  # pragma: no cover
                raise ArithmeticError(f"{support} root {k} left its bracket")
            roots.append(x)
        return tuple(roots)


def beam_roots(support: str, n: int, dps: int = 30, *, as_mpf: bool = False) -> list:
    """First ``n`` roots ``beta_k L`` of the Euler-Bernoulli frequency equation.

    The natural frequencies are ``Omega_k = (beta_k L)**2``, i.e.
    ``omega_k = (beta_k L)**2 sqrt(EI / (m L**4))``.

    Parameters
    ----------
    support : str
        ``"clamped-free"`` (``1 + cos cosh = 0``), ``"clamped-clamped"`` (``1 - cos cosh = 0``,
        nonzero roots), ``"pinned-pinned"`` (``sin = 0``), ``"clamped-pinned"`` and
        ``"pinned-free"`` (``tan = tanh``, nonzero roots: the rigid rotation of the pinned-free
        beam is excluded), ``"free-free"`` (same equation as clamped-clamped, the two rigid
        modes excluded).
    n : int
        Number of roots, ``n >= 1``.
    dps : int, optional
        Decimal digits of the computation (default 30).
    as_mpf : bool, optional
        Return mpmath numbers instead of floats.

    Returns
    -------
    list of float (or mpmath.mpf)
        ``beta_1 L < beta_2 L < ... < beta_n L``.

    Notes
    -----
    Each root is bracketed where the bounded frequency function (see
    `beam_frequency_function`) changes sign exactly once -- ``((k-1) pi, k pi)`` for
    clamped-free, ``(k pi, (k+1) pi)`` for clamped-clamped, ``(k pi, k pi + pi/2)`` for
    ``tan = tanh`` -- found by Anderson-Bjorck iteration and polished by Newton.
    """
    beam_frequency_function(support, mpmath.mpf(1))  # validates support
    _check_n(n)
    _check_dps(dps)
    return [_out(x, as_mpf) for x in _beam_roots(support, n, dps)]


def torsion_frequencies(support: str, n: int, dps: int = 30, *, as_mpf: bool = False) -> list:
    """First ``n`` dimensionless roots of the torsional wave equation of a uniform rod.

    For ``rho J theta_tt = GJ theta_ss`` the modes are ``sin(kappa s / L)`` etc. with
    ``omega_k = kappa_k / L * sqrt(GJ / (rho J))``; this returns ``kappa_k``.  (In the bending
    time unit ``sqrt(m L**4 / EI)`` the frequency is
    ``kappa_k * sqrt(GJ m L**2 / (EI rho J))``.)

    Parameters
    ----------
    support : str
        ``"clamped-free"`` (``cos kappa = 0``: ``(2k - 1) pi / 2``), ``"clamped-clamped"`` and
        ``"free-free"`` (``sin kappa = 0``, nonzero roots: ``k pi``).
    n : int
        Number of roots.
    dps : int, optional
        Decimal digits (default 30).
    as_mpf : bool, optional
        Return mpmath numbers instead of floats.

    Returns
    -------
    list of float (or mpmath.mpf)
    """
    if support not in TORSION_SUPPORTS:
        raise ValueError(f"support must be one of {' | '.join(TORSION_SUPPORTS)}, "
                         f"got {support!r}")
    _check_n(n)
    _check_dps(dps)
    with mpmath.mp.workdps(dps + _GUARD):
        if support == "clamped-free":
            vals = [(2 * k - 1) * mpmath.mp.pi / 2 for k in range(1, n + 1)]
        else:
            vals = [k * mpmath.mp.pi for k in range(1, n + 1)]
    return [_out(x, as_mpf) for x in vals]


# --------------------------------------------------------------------------------------------
# 2. Characteristic determinants of the follower-loaded cantilever
# --------------------------------------------------------------------------------------------

def _series_pair(p, q, mu, expand_at):
    """Values at the far end of two power-series solutions of ``w'''' + c w'' = mu w``.

    ``expand_at="base"``: series in s about the clamp, solutions with ``w(0) = w'(0) = 0`` and
    ``w''(0) = 1, w'''(0) = 0`` resp. ``w''(0) = 0, w'''(0) = 1``; returns ``(w'', w''')`` at
    s = 1 for both and their mu-derivatives.
    ``expand_at="tip"``: series in ``x = 1 - s`` about the tip (``c = p + q x``), solutions with
    ``W''(0) = W'''(0) = 0`` and ``W(0) = 1, W'(0) = 0`` resp. ``W(0) = 0, W'(0) = 1``;
    returns ``(W, W_x)`` at x = 1 and their mu-derivatives.

    The coefficients are an entire-function recurrence (no singular points), summed until the
    terms are below the working epsilon for a run of consecutive orders past the peak.
    """
    mp = mpmath.mp
    eps = mp.eps
    if expand_at == "base":
        # (n+1)(n+2)(n+3)(n+4) a_{n+4} = mu a_n - (p+q)(n+1)(n+2) a_{n+2} + q n(n+1) a_{n+1}
        c2, c1 = p + q, -q
        starts = ((0, 0, mp.mpf(1) / 2, 0), (0, 0, 0, mp.mpf(1) / 6))
    elif expand_at == "tip":
        # (n+1)(n+2)(n+3)(n+4) a_{n+4} = mu a_n - p (n+1)(n+2) a_{n+2} - q n(n+1) a_{n+1}
        c2, c1 = p, q
        starts = ((mp.mpf(1), 0, 0, 0), (0, mp.mpf(1), 0, 0))
    else:  # pragma: no cover
        raise ValueError(expand_at)
    scale = abs(mu) ** 0.25 + mp.sqrt(abs(p) + abs(q)) + 1
    n_min = int(4 * scale) + 12
    results = []
    for start in starts:
        a = [mp.mpf(v) for v in start]
        b = [mp.zero] * 4  # d a_n / d mu
        s0 = s1 = s2 = s3 = mp.zero  # sums of a_n, n a_n, n(n-1) a_n, n(n-1)(n-2) a_n
        t0 = t1 = t2 = t3 = mp.zero  # the same for b_n
        quiet = 0
        n = 0
        while True:
            if n >= 4:
                m = n - 4
                den = (m + 1) * (m + 2) * (m + 3) * (m + 4)
                an = (mu * a[m] - c2 * (m + 1) * (m + 2) * a[m + 2]
                      - c1 * m * (m + 1) * a[m + 1]) / den
                bn = (a[m] + mu * b[m] - c2 * (m + 1) * (m + 2) * b[m + 2]
                      - c1 * m * (m + 1) * b[m + 1]) / den
                a.append(an)
                b.append(bn)
            an, bn = a[n], b[n]
            s0 += an
            s1 += n * an
            s2 += n * (n - 1) * an
            s3 += n * (n - 1) * (n - 2) * an
            t0 += bn
            t1 += n * bn
            t2 += n * (n - 1) * bn
            t3 += n * (n - 1) * (n - 2) * bn
            big = max(abs(s0), abs(s1), abs(s2), abs(s3), abs(t0), abs(t1), abs(t2), abs(t3), 1)
            if n > n_min and (abs(an) + abs(bn)) * n ** 3 < eps * big:
                quiet += 1
                if quiet >= 8:
                    break
            else:
                quiet = 0
            n += 1
            if n > 20000:  # pragma: no cover
                raise ArithmeticError("power series did not converge")
        if expand_at == "base":
            results.append(((s2, s3), (t2, t3)))
        else:
            results.append(((s0, s1), (t0, t1)))
    return results


def follower_determinant(p, q, mu, *, method: str = "base-series", derivative: bool = False):
    """Characteristic determinant of the cantilever ``w'''' + (p + q(1-s)) w'' = mu w``.

    Parameters
    ----------
    p, q : number
        Tip follower force ``P L**2/EI`` and distributed follower load ``q L**3/EI``
        (compressive); real or complex.
    mu : number
        Eigenvalue parameter (``Omega**2`` for the inertial rod, ``-lambda`` for the overdamped
        filament); real or complex.
    method : {"base-series", "tip-series"}
        ``"base-series"``: ``Delta = w3''(1) w4'''(1) - w4''(1) w3'''(1)`` from the solutions
        of the clamp conditions (``w''(0), w'''(0)`` = unit vectors).  ``"tip-series"``: the
        same with the roles of the ends swapped: in ``x = 1 - s``, ``Delta = U V_x - V U_x``
        at the clamp (x = 1) for the solutions with vanishing second and third derivatives at
        the tip and ``(U, U_x) = (1, 0)``, ``(V, V_x) = (0, 1)`` there -- a different expansion
        point, basis and recurrence.  Both use mpmath power series at the current mpmath
        precision.  Because the fundamental matrix of the trace-free first-order system has
        unit Wronskian, the two determinants are identical (not just proportional), which the
        tests check.
    derivative : bool
        Also return ``d Delta / d mu`` (from the differentiated recurrence).

    Returns
    -------
    mpmath number or (Delta, dDelta/dmu)
    """
    mp = mpmath.mp
    p, q, mu = mp.mpmathify(p), mp.mpmathify(q), mp.mpmathify(mu)
    if method == "base-series":
        (u, du), (v, dv) = _series_pair(p, q, mu, "base")
    elif method == "tip-series":
        (u, du), (v, dv) = _series_pair(p, q, mu, "tip")
    else:
        raise ValueError(f"method must be base-series | tip-series, got {method!r}")
    delta = u[0] * v[1] - v[0] * u[1]
    if not derivative:
        return delta
    ddelta = du[0] * v[1] + u[0] * dv[1] - dv[0] * u[1] - v[0] * du[1]
    return delta, ddelta


def beck_determinant(p, mu):
    """Closed-form characteristic function of Beck's column (tip follower force, no damping).

    With ``alpha**2 = (sqrt(p**2 + 4 mu) + p)/2`` and ``beta**2 = (sqrt(p**2 + 4 mu) - p)/2``
    (so ``w = A cos(alpha s) + B sin(alpha s) + C cosh(beta s) + D sinh(beta s)``), the four
    conditions ``w(0) = w'(0) = w''(1) = w'''(1) = 0`` have a nontrivial solution iff

        D(p, mu) = alpha**4 + beta**4 + 2 alpha**2 beta**2 cos(alpha) cosh(beta)
                   + alpha beta (alpha**2 - beta**2) sin(alpha) sinh(beta) = 0.

    It is related to the series determinant by
    ``D = (p**2 + 4 mu) * follower_determinant(p, 0, mu)`` (checked in the tests).
    Valid for ``mu > 0`` (real ``alpha, beta``); at ``p = 0`` it reduces to
    ``2 lam**4 (1 + cos(lam) cosh(lam))``.
    """
    mp = mpmath.mp
    p, mu = mp.mpf(p), mp.mpf(mu)
    r = mp.sqrt(p * p + 4 * mu)
    a2, b2 = (r + p) / 2, (r - p) / 2
    a, b = mp.sqrt(a2), mp.sqrt(b2)
    return (a2 * a2 + b2 * b2 + 2 * a2 * b2 * mp.cos(a) * mp.cosh(b)
            + a * b * (a2 - b2) * mp.sin(a) * mp.sinh(b))


# --------------------------------------------------------------------------------------------
# 3. Seeds: Chebyshev collocation (double precision, only to start the Newton iterations)
# --------------------------------------------------------------------------------------------

@functools.lru_cache(maxsize=4)
def _cheb(N):
    x = np.cos(np.pi * np.arange(N + 1) / N)
    c = np.ones(N + 1)
    c[0] = c[-1] = 2.0
    c *= (-1.0) ** np.arange(N + 1)
    X = np.tile(x, (N + 1, 1)).T
    dX = X - X.T
    D = np.outer(c, 1.0 / c) / (dX + np.eye(N + 1))
    D -= np.diag(D.sum(axis=1))
    return D, x


def collocation_eigenvalues(p: float = 0.0, q: float = 0.0, N: int = 24) -> np.ndarray:
    """Eigenvalues ``mu`` of the clamped-free ``w'''' + (p + q(1-s)) w'' = mu w`` (collocation).

    Chebyshev collocation on ``N + 1`` Gauss-Lobatto points with the four boundary conditions
    replacing the collocation equations next to the ends; a double-precision approximation used
    to seed the high-precision solvers and as a coarse independent check.  The fourth
    derivative's matrix grows as N^8, so rounding, not truncation, limits the lowest
    eigenvalue beyond N ~ 24: its relative error (unloaded, against the exact beam roots) is
    1.2e-9 at N = 24, 2e-7 at 32 and 4e-7 at 48 (modes 2 and 3: 3e-11 and 7e-12 at 24).

    Returns
    -------
    numpy.ndarray of complex
        Finite eigenvalues sorted by real part.
    """
    import scipy.linalg

    D, x = _cheb(N)
    D1 = 2.0 * D  # s = (1 + x)/2: index 0 is s = 1 (tip), index N is s = 0 (clamp)
    D2 = D1 @ D1
    D3 = D2 @ D1
    D4 = D2 @ D2
    s = (1.0 + x) / 2.0
    A = D4 + np.diag(p + q * (1.0 - s)) @ D2
    B = np.eye(N + 1)
    A[N] = 0.0
    A[N, N] = 1.0
    A[N - 1] = D1[N]
    A[0] = D2[0]
    A[1] = D3[0]
    for row in (0, 1, N - 1, N):
        B[row] = 0.0
    ev = scipy.linalg.eig(A, B, right=False)
    ev = ev[np.isfinite(ev)]
    ev = ev[np.abs(ev) < 1e7]
    return ev[np.argsort(ev.real)]


def _seed_flutter(p_dir, q_dir, step=1.0, load_max=400.0):
    """Load ``t`` (``p = t p_dir, q = t q_dir``) and mu where the two lowest mu first merge."""
    def merged(t):
        ev = collocation_eigenvalues(t * p_dir, t * q_dir)
        lo = ev[:2]
        return bool(np.any(np.abs(lo.imag) > 1e-7 * np.abs(lo))), ev

    t_lo, ev_lo = 0.0, collocation_eigenvalues(0.0, 0.0)
    t = step
    while True:
        m, ev = merged(t)
        if m:
            break
        t_lo, ev_lo = t, ev
        t += step
        if t > load_max:  # pragma: no cover
            raise ArithmeticError("no flutter found")
    t_hi = t
    for _ in range(30):
        t_mid = 0.5 * (t_lo + t_hi)
        m, ev = merged(t_mid)
        if m:
            t_hi = t_mid
        else:
            t_lo, ev_lo = t_mid, ev
    return t_lo, float(np.mean(ev_lo[:2].real))


def _seed_hopf(q_dir=1.0, step=1.0, load_max=400.0):
    """Load and Omega where an eigenvalue mu (= -lambda) first reaches ``Re mu = 0``."""
    def least(t):
        ev = collocation_eigenvalues(0.0, t * q_dir)
        return ev[0]

    t_lo = 0.0
    t = step
    while least(t).real > 0:
        t_lo = t
        t += step
        if t > load_max:  # pragma: no cover
            raise ArithmeticError("no Hopf point found")
    t_hi = t
    for _ in range(30):
        t_mid = 0.5 * (t_lo + t_hi)
        if least(t_mid).real > 0:
            t_lo = t_mid
        else:
            t_hi = t_mid
    return 0.5 * (t_lo + t_hi), float(abs(least(t_hi).imag))


# --------------------------------------------------------------------------------------------
# 4. Independent double-precision route: shooting with scipy (tight tolerance)
# --------------------------------------------------------------------------------------------

def _shoot(p, q, mu, rtol=1e-13):
    """``(Delta, dDelta/dmu)`` by integrating the ODE and its mu-variation with DOP853.

    Same normalisation as ``follower_determinant(..., method="base-series")``.
    """
    from scipy.integrate import solve_ivp

    def rhs(s, y):
        c = p + q * (1.0 - s)
        w0, w1, w2, w3, z0, z1, z2, z3 = y
        return [w1, w2, w3, mu * w0 - c * w2, z1, z2, z3, w0 + mu * z0 - c * z2]

    out = []
    for start in ([0, 0, 1, 0, 0, 0, 0, 0], [0, 0, 0, 1, 0, 0, 0, 0]):
        y0 = np.array(start, dtype=complex if isinstance(mu, complex) else float)
        sol = solve_ivp(rhs, (0.0, 1.0), y0, method="DOP853", rtol=rtol, atol=1e-15)
        if not sol.success:  # pragma: no cover
            raise ArithmeticError(sol.message)
        out.append(sol.y[:, -1])
    u, v = out
    delta = u[2] * v[3] - v[2] * u[3]
    ddelta = u[6] * v[3] + u[2] * v[7] - v[6] * u[3] - v[2] * u[7]
    return delta, ddelta


def _newton2(F, x0, tol=1e-13, maxiter=40):
    """Plain Newton for 2 unknowns with a central-difference Jacobian (double precision).

    Stops when the step is below ``tol`` relative; if the residual noise of ``F`` (ODE
    tolerance) prevents that, accepts after ``maxiter`` steps a step below ``1e3 tol``.
    """
    x = np.array(x0, dtype=float)
    dx = np.full(2, np.inf)
    for _ in range(maxiter):
        f = np.asarray(F(x), dtype=float)
        J = np.empty((2, 2))
        for j in range(2):
            h = 1e-6 * max(1.0, abs(x[j]))
            e = np.zeros(2)
            e[j] = h
            J[:, j] = (np.asarray(F(x + e)) - np.asarray(F(x - e))) / (2 * h)
        dx = np.linalg.solve(J, -f)
        x = x + dx
        if np.all(np.abs(dx) <= tol * np.maximum(1.0, np.abs(x))):
            return x
    if np.all(np.abs(dx) <= 1e3 * tol * np.maximum(1.0, np.abs(x))):
        return x
    raise ArithmeticError("Newton did not converge")  # pragma: no cover


# --------------------------------------------------------------------------------------------
# 5. Flutter of Beck's and Leipholz's columns, Hopf onset of the overdamped filament
# --------------------------------------------------------------------------------------------

def _flutter_mp(delta_and_dmu, seed, dps):
    """Solve ``{Delta = 0, dDelta/dmu = 0}`` for (load, mu) with mpmath.findroot."""
    mp = mpmath.mp
    with mp.workdps(dps + _GUARD):
        def F(t, mu):
            d, dd = delta_and_dmu(t, mu)
            return [d, dd]
        t, mu = mp.findroot(F, (mp.mpf(seed[0]), mp.mpf(seed[1])), maxsteps=50)
        return t, mu


@functools.lru_cache(maxsize=None)
def _beck(dps, method):
    if method not in ("closed-form", "base-series", "tip-series", "shooting"):
        raise ValueError("method must be closed-form | base-series | tip-series | shooting, "
                         f"got {method!r}")
    t0, mu0 = _seed_flutter(1.0, 0.0)
    if method == "shooting":
        t, mu = _newton2(lambda x: _shoot(x[0], 0.0, x[1]), (t0, mu0))
        return mpmath.mpf(t), mpmath.mpf(mu)
    if method == "closed-form":
        def dd(t, mu):
            return (beck_determinant(t, mu),
                    mpmath.mp.diff(lambda m: beck_determinant(t, m), mu))
    else:
        def dd(t, mu):
            return follower_determinant(t, 0, mu, method=method, derivative=True)
    return _flutter_mp(dd, (t0, mu0), dps)


def beck_critical_load(dps: int = 30, *, method: str = "closed-form", as_mpf: bool = False):
    """Flutter load of Beck's column (cantilever, compressive tangential tip force, undamped).

    Solves ``{D(p, mu) = 0, dD/dmu = 0}`` (see `beck_determinant`) with ``mpmath.findroot``,
    seeded by Chebyshev collocation (the load where the two lowest ``mu = Omega**2`` of the
    discretised operator first turn complex).  Below ``p_cr`` the two lowest ``Omega**2`` are
    real; at ``p_cr`` they coalesce.

    Parameters
    ----------
    dps : int, optional
        Decimal digits (default 30).
    method : {"closed-form", "base-series", "tip-series", "shooting"}
        ``"closed-form"``: transcendental determinant, ``d/dmu`` by ``mpmath.diff``;
        ``"base-series"``/``"tip-series"``: power-series determinant
        (`follower_determinant` with ``q = 0``); ``"shooting"``: scipy DOP853 integration at
        ``rtol = 1e-13`` with a double-precision Newton (accuracy ~1e-11; ignores ``dps``).
    as_mpf : bool, optional
        Return mpmath numbers.

    Returns
    -------
    (p_cr, Omega_cr)
        ``p_cr = P_cr L**2 / EI`` and the coalescence frequency ``Omega_cr = sqrt(mu_cr)``
        (``omega sqrt(m L**4/EI)``).
    """
    _check_dps(dps)
    t, mu = _beck(dps, method)
    with mpmath.mp.workdps(dps + _GUARD):
        return _out(t, as_mpf), _out(mpmath.mp.sqrt(mu), as_mpf)


@functools.lru_cache(maxsize=None)
def _leipholz(dps, method):
    if method not in ("base-series", "tip-series", "shooting"):
        raise ValueError(f"method must be base-series | tip-series | shooting, got {method!r}")
    t0, mu0 = _seed_flutter(0.0, 1.0)
    if method == "shooting":
        t, mu = _newton2(lambda x: _shoot(0.0, x[0], x[1]), (t0, mu0))
        return mpmath.mpf(t), mpmath.mpf(mu)

    def dd(t, mu):
        return follower_determinant(0, t, mu, method=method, derivative=True)
    return _flutter_mp(dd, (t0, mu0), dps)


def leipholz_critical_load(dps: int = 30, *, method: str = "base-series",
                           as_mpf: bool = False):
    """Flutter load of Leipholz's column (uniform compressive tangential load, undamped).

    ``w'''' + q (1 - s) w'' = Omega**2 w`` on the cantilever.  There is no elementary closed
    form: the fundamental solutions are power series (mpmath), the 2x2 determinant is solved
    together with its mu-derivative, ``{Delta = 0, dDelta/dmu = 0}``, by ``mpmath.findroot``.

    Parameters
    ----------
    dps : int, optional
        Decimal digits (default 30).
    method : {"base-series", "tip-series", "shooting"}
        Series about the clamp, series about the free end (an independent basis and
        recurrence), or scipy DOP853 shooting at ``rtol = 1e-13`` (double precision).
    as_mpf : bool, optional
        Return mpmath numbers.

    Returns
    -------
    (q_cr, Omega_cr)
        ``q_cr L**3 / EI`` and the coalescence frequency ``Omega_cr``.
    """
    _check_dps(dps)
    t, mu = _leipholz(dps, method)
    with mpmath.mp.workdps(dps + _GUARD):
        return _out(t, as_mpf), _out(mpmath.mp.sqrt(mu), as_mpf)


@functools.lru_cache(maxsize=None)
def _hopf(dps, method):
    if method not in ("base-series", "tip-series", "shooting"):
        raise ValueError(f"method must be base-series | tip-series | shooting, got {method!r}")
    t0, om0 = _seed_hopf()
    if method == "shooting":
        def F(x):
            d, _ = _shoot(0.0, x[0], -1j * x[1])
            return [d.real, d.imag]
        t, om = _newton2(F, (t0, om0))
        return mpmath.mpf(t), mpmath.mpf(abs(om))
    mp = mpmath.mp
    with mp.workdps(dps + _GUARD):
        def F(t, om):
            # lambda = i Omega  <=>  mu = -lambda = -i Omega
            d = follower_determinant(0, t, mp.mpc(0, -om), method=method)
            return [mp.re(d), mp.im(d)]
        t, om = mp.findroot(F, (mp.mpf(t0), mp.mpf(om0)), maxsteps=50)
        return t, abs(om)


def overdamped_follower_filament(dps: int = 30, *, method: str = "base-series",
                                 as_mpf: bool = False):
    """Hopf onset of a clamped-free overdamped filament under a uniform follower load.

    ``zeta w_t = -EI w'''' - F (L - s) w''`` (no inertia, Stokes drag on the transverse
    motion).  With ``beta = F L**3/EI`` and time in units ``zeta L**4/EI`` the modes
    ``W exp(lambda t)`` satisfy ``W'''' + beta (1 - s) W'' = -lambda W``.  The straight state
    loses stability when a complex pair ``lambda = +-i Omega`` crosses the imaginary axis; the
    real and imaginary parts of ``Delta(beta, mu = -i Omega) = 0`` are solved for
    ``(beta, Omega)`` by ``mpmath.findroot``, seeded by Chebyshev collocation.

    Parameters
    ----------
    dps : int, optional
        Decimal digits (default 30).
    method : {"base-series", "tip-series", "shooting"}
        As for `leipholz_critical_load` (complex ``mu``).
    as_mpf : bool, optional
        Return mpmath numbers.

    Returns
    -------
    (beta_cr, Omega_cr)
        Critical ``F L**3 / EI`` and the onset angular frequency in units ``EI/(zeta L**4)``.
    """
    _check_dps(dps)
    t, om = _hopf(dps, method)
    return _out(t, as_mpf), _out(om, as_mpf)


# --------------------------------------------------------------------------------------------
# 6. Clamped-clamped planar elastica (first, symmetric mode)
# --------------------------------------------------------------------------------------------

def elastica_clamped_clamped_k(k, dps: int = 30, *, as_mpf: bool = False) -> dict:
    """Closed-form clamped-clamped elastica (first symmetric mode) for elliptic modulus ``k``.

    With ``theta'' = -lam**2 sin(theta)``, ``lam**2 = P/EI`` and ``theta(0) = theta(L) = 0``,
    the first mode is ``sin(theta/2) = k sn(lam s | k**2)`` with ``lam L = 4 K(k)`` (one full
    period of sn).  Integrating ``w' = sin(theta) = 2 k sn dn`` and ``x' = cos(theta) =
    2 dn**2 - 1`` gives ``w(s) = (2k/lam) (1 - cn(lam s))``, hence the midspan (maximum)
    deflection ``delta = 4k/lam``, and ``x(L) = (8 E(k) - 4 K(k))/lam``.  So

        P L**2/EI = 16 K**2,   L_ee/L = 2 E/K - 1,   delta/L = k/K,

    with ``K = mpmath.ellipk(k**2)``, ``E = mpmath.ellipe(k**2)`` (mpmath takes the parameter
    ``m = k**2``).  ``k = 0`` is the bifurcation point ``P L**2/EI = 4 pi**2``.

    Returns
    -------
    dict
        ``k``, ``compression`` (``P L**2/EI``), ``max_deflection`` (``delta/L``),
        ``end_to_end`` (``L_ee/L``), ``theta_max`` (``2 asin k``, the largest tangent angle,
        at ``s = L/4``), ``curvature_end`` (``theta'(0) L = 8 k K``).
    """
    _check_dps(dps)
    mp = mpmath.mp
    with mp.workdps(dps + _GUARD):
        k = mp.mpf(k)
        if not 0 <= k < 1:
            raise ValueError(f"k must be in [0, 1), got {k}")
        K, E = mp.ellipk(k * k), mp.ellipe(k * k)
        res = {
            "k": k,
            "compression": 16 * K * K,
            "max_deflection": k / K,
            "end_to_end": 2 * E / K - 1,
            "theta_max": 2 * mp.asin(k),
            "curvature_end": 8 * k * K,
        }
    return {key: _out(v, as_mpf) for key, v in res.items()}


@functools.lru_cache(maxsize=None)
def _k_from_r(r, dps):
    mp = mpmath.mp
    with mp.workdps(dps + _GUARD):
        r = mp.mpf(r)
        if r == 1:
            return mp.zero

        def g(m):  # r(m) - target, m = k**2; dr/dm -> -1 as m -> 0, well conditioned
            return 2 * mp.ellipe(m) / mp.ellipk(m) - 1 - r
        m_hi = mp.mpf("0.95")  # r(0.95) < 0 < target
        m = mp.findroot(g, (mp.zero, m_hi), solver="anderson")
        m = mp.findroot(g, m)
        return mp.sqrt(m)


def elastica_k_from_end_to_end(end_to_end: float, dps: int = 30, *, as_mpf: bool = False):
    """Elliptic modulus ``k`` of the clamped-clamped elastica with ``L_ee/L = end_to_end``.

    Inverts ``r = 2 E(k)/K(k) - 1`` (decreasing from 1 at ``k = 0``) with ``mpmath.findroot``
    in the parameter ``m = k**2``.  ``end_to_end`` must be in ``(0, 1]``; a float is taken
    at its exact binary value (``0.9`` is ``0.90000000000000002220...``), pass a string or an
    mpmath number for an exact decimal.
    """
    _check_dps(dps)
    r = end_to_end if isinstance(end_to_end, (str, mpmath.mpf)) else float(end_to_end)
    with mpmath.mp.workdps(dps + _GUARD):
        ok = 0 < mpmath.mpf(r) <= 1
    if not ok:
        raise ValueError(f"end_to_end must be in (0, 1], got {end_to_end!r}")
    return _out(_k_from_r(r, dps), as_mpf)


def elastica_clamped_clamped(end_to_end: float, dps: int = 30, *, as_mpf: bool = False) -> dict:
    """Planar clamped-clamped elastica (first, symmetric mode) at a given end-to-end ratio.

    Parameters
    ----------
    end_to_end : float, str or mpmath.mpf
        ``r = L_ee / L`` in ``(0, 1]`` (``1`` is the Euler load ``4 pi**2``; below ``r = 0``
        the ends pass each other).  See `elastica_k_from_end_to_end` for float inputs.
    dps : int, optional
        Decimal digits (default 30).
    as_mpf : bool, optional
        Return mpmath numbers.

    Returns
    -------
    dict
        ``k``, ``compression`` (``P L**2/EI``, the chord force), ``max_deflection``
        (``delta/L`` at midspan), ``end_to_end`` (recomputed from ``k``), ``theta_max``,
        ``curvature_end``; see `elastica_clamped_clamped_k`.
    """
    k = elastica_k_from_end_to_end(end_to_end, dps, as_mpf=True)
    return elastica_clamped_clamped_k(k, dps, as_mpf=as_mpf)


def elastica_clamped_clamped_shooting(end_to_end: float, rtol: float = 1e-12) -> dict:
    """The same elastica by numerical integration of ``theta'' = -lam**2 sin(theta)`` (scipy).

    Independent of the elliptic-function formulas.  In ``u = lam s`` the equation is the
    pendulum ``theta_uu = -sin(theta)``; starting from ``theta = 0``, ``theta_u = a``
    (``0 < a < 2``, below the separatrix), DOP853 at ``rtol`` integrates
    ``(theta, theta_u, x, w)`` until ``theta`` next returns to zero upward (an event): that
    is the first symmetric clamped-clamped shape, so ``lam L = U`` (the event time),
    ``L_ee/L = x(U)/U`` and the maximum deflection is ``w/U`` at the interior downward zero
    of ``theta`` (also an event, not assumed to be at midspan).  ``a`` is found by
    ``scipy.optimize.brentq`` on the end-to-end ratio.  Finally the shape is re-integrated in
    ``s`` from the clamp with ``P L**2/EI = U**2`` to confirm the far-end clamp conditions.

    Returns
    -------
    dict
        ``compression``, ``max_deflection``, ``end_to_end``, ``curvature_end``
        (``theta'(0) L``), ``s_max`` (where the maximum is), and the residuals of the
        re-integration at s = 1: ``theta_end`` (``theta(1)``), ``w_end`` (``w(1)``),
        ``curvature_mismatch`` (``theta'(1) - theta'(0)``).
    """
    from scipy.integrate import solve_ivp
    from scipy.optimize import brentq

    r = float(end_to_end)
    if not 0 < r < 1:
        raise ValueError(f"end_to_end must be in (0, 1), got {end_to_end!r}")

    def pend(u, y):
        return [y[1], -math.sin(y[0]), math.cos(y[0]), math.sin(y[0])]

    def up(u, y):
        return y[0]
    up.direction = 1
    up.terminal = False

    def period(a):
        sol = solve_ivp(pend, (0.0, 50.0), [0.0, a, 0.0, 0.0], method="DOP853", rtol=rtol,
                        atol=1e-15, events=(up, down))
        ups = [(u, y) for u, y in zip(sol.t_events[0], sol.y_events[0]) if u > 1e-9]
        downs = [(u, y) for u, y in zip(sol.t_events[1], sol.y_events[1]) if u > 1e-9]
        U, yU = ups[0]
        return U, yU, downs[0]

    def down(u, y):
        return y[0]
    down.direction = -1

    def g(a):
        U, yU, _ = period(a)
        return yU[2] / U - r

    a = brentq(g, 1e-3, 2.0 - 1e-6, xtol=1e-15, rtol=1e-15, maxiter=200)
    U, yU, (u_max, y_max) = period(a)
    lam2 = U * U

    def rhs(s, y):
        return [y[1], -lam2 * math.sin(y[0]), math.cos(y[0]), math.sin(y[0])]
    chk = solve_ivp(rhs, (0.0, 1.0), [0.0, a * U, 0.0, 0.0], method="DOP853", rtol=rtol,
                    atol=1e-15)
    return {
        "compression": float(lam2),
        "max_deflection": float(y_max[3] / U),
        "end_to_end": float(yU[2] / U),
        "curvature_end": float(a * U),
        "s_max": float(u_max / U),
        "theta_end": float(chk.y[0, -1]),
        "w_end": float(chk.y[3, -1]),
        "curvature_mismatch": float(chk.y[1, -1] - a * U),
    }
