"""Tests of rodstab.reference: every value is checked against an independent computation.

Literature values appear only as loose sanity bounds.
"""
import math

import mpmath
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rodstab import reference as R

mp = mpmath.mp


def rel(a, b):
    return abs(a - b) / abs(b)


# --------------------------------------------------------------------------------------------
# beam roots
# --------------------------------------------------------------------------------------------

def _bc_matrix(support, lam):
    """4x4 boundary-condition matrix of w = A cos + B sin + C e^{-lam s} + D e^{lam (s-1)}.

    Built from the support conditions directly (not from the reduced frequency equation):
    clamped w = w' = 0, pinned w = w'' = 0, free w'' = w''' = 0.  The exponential basis keeps
    every entry O(1), so the determinant is a well-scaled residual.
    """
    def derivs(s):
        # rows: d^j/ds^j / lam^j of the four basis functions, j = 0..3
        c, sn = mp.cos(lam * s), mp.sin(lam * s)
        em, ep = mp.exp(-lam * s), mp.exp(lam * (s - 1))
        return [[c, sn, em, ep], [-sn, c, -em, ep], [-c, -sn, em, ep], [sn, -c, -em, ep]]
    orders = {"clamped": (0, 1), "pinned": (0, 2), "free": (2, 3)}
    left, right = support.split("-")
    d0, d1 = derivs(0), derivs(1)
    return mp.matrix([d0[j] for j in orders[left]] + [d1[j] for j in orders[right]])


@pytest.mark.parametrize("support", R.BEAM_SUPPORTS)
def test_beam_roots_satisfy_boundary_conditions(support):
    roots = R.beam_roots(support, 6, as_mpf=True)
    assert all(a < b for a, b in zip(roots, roots[1:]))
    with mp.workdps(40):
        for lam in roots:
            det0 = abs(mp.det(_bc_matrix(support, lam)))
            assert det0 < mpmath.mpf("1e-28")
            # the residual test is meaningful: a 1e-6 shift gives a determinant ~1e-6
            assert abs(mp.det(_bc_matrix(support, lam * (1 + mpmath.mpf("1e-6"))))) > 1e-7


def test_beam_roots_known_digits_and_asymptotics():
    cf = R.beam_roots("clamped-free", 12)
    cc = R.beam_roots("clamped-clamped", 12)
    cp = R.beam_roots("clamped-pinned", 3)
    assert rel(cf[0], 1.8751040687119611) < 1e-13
    assert rel(cf[1], 4.6940911329741745) < 1e-13
    assert rel(cc[0], 4.7300407448627040) < 1e-13
    assert rel(cc[1], 7.8532046240958376) < 1e-13
    assert rel(cp[0], 3.9266023120479187) < 1e-13
    assert R.beam_roots("pinned-free", 3) == cp
    assert R.beam_roots("free-free", 3) == cc[:3]
    assert R.beam_roots("pinned-pinned", 3) == pytest.approx([math.pi, 2 * math.pi, 3 * math.pi],
                                                            rel=1e-15)
    # large-k asymptotics: (2k -/+ 1) pi / 2 up to ~2 exp(-lam); also catches a wrong bracket
    for k in (8, 12):
        assert abs(cf[k - 1] - (2 * k - 1) * math.pi / 2) < 4 * math.exp(-cf[k - 1])
        assert abs(cc[k - 1] - (2 * k + 1) * math.pi / 2) < 4 * math.exp(-cc[k - 1])


def test_beam_roots_precision_and_collocation():
    hi = R.beam_roots("clamped-free", 4, dps=60, as_mpf=True)
    lo = R.beam_roots("clamped-free", 4, dps=30, as_mpf=True)
    assert all(abs(a - b) < mpmath.mpf("1e-30") for a, b in zip(hi, lo))
    # an independent discretisation: Chebyshev collocation of w'''' = Omega^2 w
    ev = R.collocation_eigenvalues(0.0, 0.0)
    for k, lam in enumerate(R.beam_roots("clamped-free", 3)):
        assert abs(ev[k].imag) < 1e-6 * abs(ev[k])
        assert rel(ev[k].real, lam ** 4) < 1e-7


def test_beam_roots_rejects_bad_arguments():
    with pytest.raises(ValueError):
        R.beam_roots("clamped-sliding", 2)
    with pytest.raises(ValueError):
        R.beam_roots("clamped-free", 0)


def test_torsion_frequencies():
    assert R.torsion_frequencies("clamped-free", 3) == pytest.approx(
        [math.pi / 2, 3 * math.pi / 2, 5 * math.pi / 2], rel=1e-15)
    for s in ("clamped-clamped", "free-free"):
        assert R.torsion_frequencies(s, 2) == pytest.approx([math.pi, 2 * math.pi], rel=1e-15)
    with mp.workdps(40):
        for kappa in R.torsion_frequencies("clamped-free", 5, as_mpf=True):
            assert abs(mp.cos(kappa)) < 1e-35  # theta(0) = 0, theta'(1) = 0
    with pytest.raises(ValueError):
        R.torsion_frequencies("pinned-pinned", 2)


# --------------------------------------------------------------------------------------------
# characteristic determinants
# --------------------------------------------------------------------------------------------

def test_determinant_identities():
    with mp.workdps(40):
        # closed-form Beck function == (p^2 + 4 mu) x power-series determinant
        for p, mu in ((0, 12), (7, 50), (19.5, 130), (25, 600)):
            p, mu = mpmath.mpf(p), mpmath.mpf(mu)
            d_closed = R.beck_determinant(p, mu)
            d_series = R.follower_determinant(p, 0, mu)
            assert abs(d_closed - (p * p + 4 * mu) * d_series) < 1e-30 * (1 + abs(d_closed))
        # series about the clamp and about the tip: equal (unit Wronskian), complex arguments
        for p, q, mu in ((0, 40, 121), (3, 5, mpmath.mpc(52, 2)), (0, 76, mpmath.mpc(0, -196))):
            a = R.follower_determinant(p, q, mu, method="base-series")
            b = R.follower_determinant(p, q, mu, method="tip-series")
            assert abs(a - b) < 1e-30 * abs(a)
        # analytic mu-derivative from the differentiated recurrence
        d, dd = R.follower_determinant(2, 30, mpmath.mpf(100), derivative=True)
        num = mp.diff(lambda m: R.follower_determinant(2, 30, m), mpmath.mpf(100))
        assert abs(dd - num) < 1e-25 * abs(num)
        # p = q = 0 reduces to the cantilever frequency equation 1 + cos cosh = 0
        lam = mpmath.mpf(3)
        assert abs(R.beck_determinant(0, lam ** 4)
                   - 2 * lam ** 4 * (1 + mp.cos(lam) * mp.cosh(lam))) < 1e-30
    # the double-precision shooting determinant agrees with the series
    d_sh, dd_sh = R._shoot(0.0, 40.0, 121.0)
    with mp.workdps(30):
        d, dd = R.follower_determinant(0, 40, 121, derivative=True)
    assert rel(d_sh, float(d)) < 1e-10 and rel(dd_sh, float(dd)) < 1e-10


def _check_coalescence(delta, load, mu_c, p_dir, q_dir):
    """At load - eps two real roots straddle mu_c; at load + eps none below the next mode."""
    with mp.workdps(40):
        eps = mpmath.mpf("1e-4")
        d2 = mp.diff(lambda m: delta(load, m), mu_c, 2)
        assert abs(d2) > 1e-6 * abs(mp.diff(lambda m: delta(load, m), mu_c + 1, 1))
        below = delta(load - eps, mu_c)
        assert below * d2 < 0  # a pair of real roots either side of mu_c
        # and those roots are close to mu_c (square-root splitting ~ sqrt(eps))
        r1 = mp.findroot(lambda m: delta(load - eps, m), mu_c - 1)
        r2 = mp.findroot(lambda m: delta(load - eps, m), mu_c + 1)
        assert r1 < mu_c < r2 and r2 - r1 < 2
        ev = R.collocation_eigenvalues(float(load + eps) * p_dir, float(load + eps) * q_dir)
        top = 0.9 * float(ev[2].real)
        grid = [mpmath.mpf(x) for x in np.linspace(0.5, top, 120)]
        signs = {mp.sign(delta(load + eps, m)) for m in grid}
        assert signs == {mp.sign(d2)}  # no real Omega^2 left below the third mode
    # collocation: the two lowest Omega^2 are real just below and complex just above
    lo = R.collocation_eigenvalues(float(load - 1e-3) * p_dir, float(load - 1e-3) * q_dir)[:2]
    hi = R.collocation_eigenvalues(float(load + 1e-3) * p_dir, float(load + 1e-3) * q_dir)[:2]
    assert np.all(np.abs(lo.imag) < 1e-8 * np.abs(lo))
    assert np.all(np.abs(hi.imag) > 1e-4 * np.abs(hi))


# --------------------------------------------------------------------------------------------
# Beck
# --------------------------------------------------------------------------------------------

def test_beck_two_methods():
    p1, om1 = R.beck_critical_load(method="closed-form", as_mpf=True)
    p2, om2 = R.beck_critical_load(method="base-series", as_mpf=True)
    p3, om3 = R.beck_critical_load(method="tip-series", as_mpf=True)
    p4, om4 = R.beck_critical_load(method="shooting")
    assert abs(p1 - p2) < 1e-25 * p1 and abs(om1 - om2) < 1e-25 * om1
    assert abs(p1 - p3) < 1e-25 * p1 and abs(om1 - om3) < 1e-25 * om1
    assert rel(p4, float(p1)) < 1e-10 and rel(om4, float(om1)) < 1e-10
    # more digits agree with the 30-digit result
    p5, om5 = R.beck_critical_load(dps=50, as_mpf=True)
    assert abs(p5 - p1) < 1e-29 * p1 and abs(om5 - om1) < 1e-29 * om1
    # literature (loose): p_cr ~ 20.05 (the paper's "20.51" is a typo), Omega_cr^2 ~ 121
    assert 20.0 < p1 < 20.1 and 120 < om1 ** 2 < 123
    p, om = R.beck_critical_load()
    assert isinstance(p, float) and isinstance(om, float)


def test_beck_is_a_coalescence():
    p, om = R.beck_critical_load(as_mpf=True)
    with mp.workdps(40):
        _check_coalescence(R.beck_determinant, p, om ** 2, 1.0, 0.0)


# --------------------------------------------------------------------------------------------
# Leipholz
# --------------------------------------------------------------------------------------------

def test_leipholz_two_methods():
    q1, om1 = R.leipholz_critical_load(method="base-series", as_mpf=True)
    q2, om2 = R.leipholz_critical_load(method="tip-series", as_mpf=True)
    q3, om3 = R.leipholz_critical_load(method="shooting")
    assert abs(q1 - q2) < 1e-25 * q1 and abs(om1 - om2) < 1e-25 * om1
    assert rel(q3, float(q1)) < 1e-10 and rel(om3, float(om1)) < 1e-10
    q5, om5 = R.leipholz_critical_load(dps=45, as_mpf=True)
    assert abs(q5 - q1) < 1e-29 * q1 and abs(om5 - om1) < 1e-29 * om1
    assert 40.0 < q1 < 40.1  # literature ~40.05


def test_leipholz_is_a_coalescence():
    q, om = R.leipholz_critical_load(as_mpf=True)

    def delta(t, m):
        return R.follower_determinant(0, t, m)
    _check_coalescence(delta, q, om ** 2, 0.0, 1.0)


# --------------------------------------------------------------------------------------------
# overdamped filament
# --------------------------------------------------------------------------------------------

def test_overdamped_two_methods():
    b1, om1 = R.overdamped_follower_filament(method="base-series", as_mpf=True)
    b2, om2 = R.overdamped_follower_filament(method="tip-series", as_mpf=True)
    b3, om3 = R.overdamped_follower_filament(method="shooting")
    assert abs(b1 - b2) < 1e-25 * b1 and abs(om1 - om2) < 1e-25 * om1
    assert rel(b3, float(b1)) < 1e-8 and rel(om3, float(om1)) < 1e-8
    # lambda = +- i Omega is an eigenvalue at beta_cr
    with mp.workdps(40):
        d = R.follower_determinant(0, b1, mpmath.mpc(0, -om1))
        d_off = R.follower_determinant(0, b1, mpmath.mpc(0, -om1 * (1 + 1e-3)))
        assert abs(d) < 1e-25 * abs(d_off)
    assert 75.0 < b1 < 78.0  # literature: ~75.5 (bead model) to ~78 (continuum models)


def test_overdamped_is_the_first_hopf_crossing():
    b, om = R.overdamped_follower_filament()
    # growth rate lambda = -mu: all modes decay just below, one complex pair grows just above
    below = R.collocation_eigenvalues(0.0, b - 1e-3)
    above = R.collocation_eigenvalues(0.0, b + 1e-3)
    assert below[0].real > 0
    assert above[0].real < 0 and above[1].real < 0 and abs(above[0].imag) > 100
    assert rel(abs(above[0].imag), om) < 1e-4
    # and it is a transversal crossing through the leading eigenvalue of the collocation model
    assert above[2].real > 0
    # the straight filament is stable for all lower loads (spot checks)
    for beta in (10.0, 40.0, 60.0, 75.0):
        assert R.collocation_eigenvalues(0.0, beta)[0].real > 0


# --------------------------------------------------------------------------------------------
# elastica
# --------------------------------------------------------------------------------------------

def _integrate_elastica(compression, curvature0):
    def rhs(s, y):
        return [y[1], -compression * math.sin(y[0]), math.cos(y[0]), math.sin(y[0])]
    return solve_ivp(rhs, (0.0, 1.0), [0.0, curvature0, 0.0, 0.0], method="DOP853",
                     rtol=1e-13, atol=1e-15, dense_output=True)


@pytest.mark.parametrize("r", [0.97, 0.6, 0.15])
def test_elastica_against_ode(r):
    res = R.elastica_clamped_clamped(r)
    assert rel(res["end_to_end"], r) < 1e-15
    # (a) integrate the closed-form shape from the clamp: the far clamp is met
    sol = _integrate_elastica(res["compression"], res["curvature_end"])
    th, ka, x, w = sol.y[:, -1]
    assert abs(th) < 1e-9 and abs(w) < 1e-9
    assert abs(ka - res["curvature_end"]) < 1e-8 * res["curvature_end"]
    assert abs(x - r) < 1e-9
    s = np.linspace(0, 1, 2001)
    ws = sol.sol(s)[3]
    assert abs(ws.max() - res["max_deflection"]) < 1e-8 * res["max_deflection"]
    assert abs(s[ws.argmax()] - 0.5) < 1e-3
    assert rel(sol.sol(0.5)[3], res["max_deflection"]) < 1e-8
    assert abs(sol.sol(0.25)[0] - res["theta_max"]) < 1e-8
    # (b) solve the boundary-value problem by shooting, knowing only r
    sh = R.elastica_clamped_clamped_shooting(r)
    for key in ("compression", "max_deflection", "end_to_end", "curvature_end"):
        assert rel(sh[key], res[key]) < 1e-8, key
    assert abs(sh["s_max"] - 0.5) < 1e-8
    assert abs(sh["theta_end"]) < 1e-9 and abs(sh["w_end"]) < 1e-9
    assert abs(sh["curvature_mismatch"]) < 1e-8 * sh["curvature_end"]


def test_elastica_elliptic_convention_and_inverse():
    with mp.workdps(40):
        k = mpmath.mpf("0.7")
        res = R.elastica_clamped_clamped_k(k, as_mpf=True)
        # K(k) by quadrature, to pin down mpmath's parameter convention m = k^2
        K = mp.quad(lambda ph: 1 / mp.sqrt(1 - k * k * mp.sin(ph) ** 2), [0, mp.pi / 2])
        E = mp.quad(lambda ph: mp.sqrt(1 - k * k * mp.sin(ph) ** 2), [0, mp.pi / 2])
        assert abs(res["compression"] - 16 * K ** 2) < 1e-30
        assert abs(res["end_to_end"] - (2 * E / K - 1)) < 1e-30
        assert abs(res["max_deflection"] - k / K) < 1e-30
        # round trip r -> k -> r
        for r in ("0.999999", "0.5", "0.01"):
            kk = R.elastica_k_from_end_to_end(mpmath.mpf(r), as_mpf=True)
            back = R.elastica_clamped_clamped_k(kk, as_mpf=True)["end_to_end"]
            assert abs(back - mpmath.mpf(r)) < 1e-28
    # bifurcation limit: P L^2/EI -> 4 pi^2, delta/L ~ 2 sqrt(1 - r)/pi
    assert R.elastica_clamped_clamped(1.0)["compression"] == pytest.approx(4 * math.pi ** 2,
                                                                          rel=1e-15)
    near = R.elastica_clamped_clamped(1 - 1e-8)
    assert rel(near["compression"], 4 * math.pi ** 2) < 1e-7
    assert rel(near["max_deflection"], 2 * math.sqrt(1e-8) / math.pi) < 1e-7
    for bad in (0.0, -0.2, 1.5):
        with pytest.raises(ValueError):
            R.elastica_clamped_clamped(bad)
