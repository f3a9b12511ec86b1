"""The localised helical buckle of a twisted clamped rod against its closed form (van der Heijden
& Thompson 2000; the clamped rod of van der Heijden, Neukirch, Goss & Thompson 2003).

An infinitely long isotropic rod under tension T and twisting moment M, scaled by a length L as
tau = T L^2 / EI and m = M L / EI (4 tau > m^2), has the localised solution, with
k = sqrt(tau - m^2 / 4), a = m / 2, A = 2 k / tau and sigma = s / L - 1/2,

    x = A sin(a sigma) sech(k sigma),  y = -A cos(a sigma) sech(k sigma),
    z = sigma - A tanh(k sigma),

whose ends approach by d = 4 k / tau (times L) and turn relative to each other by
R = m / gamma + 4 arccos(m / (2 sqrt(tau))), gamma = GJ / EI.  A clamped rod of length L held at
L_ee / L = 1 - d with its clamp turned R / (2 pi) turns carries that buckle, up to the
exponentially small effect of the ends (sech(k / 2)).  The test imposes (d, R) and asks rodstab
for (tau, m).
"""
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from rodstab.scene import scene_from_dict
from rodstab.stability import cheb
from rodstab.stability.branch3d import grid_state
from rodstab.stability.statics3d import ChebyshevRest3D, solve_degree

#: the buckle: tension and moment (scaled), decay rate k = 25.1 per rod length
M_SCALED, TAU = 38.38, 1000.0


def geometry(m, tau, gamma):
    """(d, R): the ends' approach over L and their relative turn (rad) of the closed form."""
    k = np.sqrt(tau - m * m / 4)
    return 4 * k / tau, m / gamma + 4 * np.arccos(m / (2 * np.sqrt(tau)))


def tangent(m, tau, sigma):
    a, k = m / 2, np.sqrt(tau - m * m / 4)
    A = 2 * k / tau
    S, Th = 1 / np.cosh(k * sigma), np.tanh(k * sigma)
    return np.stack([A * (a * np.cos(a * sigma) * S - k * np.sin(a * sigma) * S * Th),
                     A * (a * np.sin(a * sigma) * S + k * np.cos(a * sigma) * S * Th),
                     1 - A * k * S * S], axis=-1)


def position(m, tau, sigma):
    a, k = m / 2, np.sqrt(tau - m * m / 4)
    A = 2 * k / tau
    S = 1 / np.cosh(k * sigma)
    return np.stack([A * np.sin(a * sigma) * S, -A * np.cos(a * sigma) * S,
                     sigma - A * np.tanh(k * sigma)], axis=-1)


def darboux(m, tau, gamma, sigma):
    """The frame's spatial angular rate: the twist m / gamma about the tangent t (the twisting
    moment is constant along an isotropic rod) plus t x t' (t' by complex step)."""
    h = 1e-30
    t = tangent(m, tau, sigma)
    dt = tangent(m, tau, sigma + 1j * h).imag / h
    return (m / gamma) * t + np.cross(t, dt)


def frames(m, tau, gamma, sigma):
    """Directors (columns) along sigma, integrated from sigma = -1/2 (d1 there along e1)."""
    t0 = tangent(m, tau, -0.5)
    d1 = np.array([1.0, 0.0, 0.0]) - t0[0] * t0
    d1 /= np.linalg.norm(d1)
    start = np.stack([d1, np.cross(t0, d1), t0], axis=1)

    def rate(s, y):
        w = darboux(m, tau, gamma, np.array([s]))[0]
        return np.cross(w[None, :], y.reshape(3, 3).T).T.ravel()

    sol = solve_ivp(rate, (-0.5, 0.5), start.ravel(), t_eval=sigma, rtol=1e-12, atol=1e-13,
                    method="DOP853")
    return sol.y.T.reshape(-1, 3, 3)


def buckled_scene():
    sc = scene_from_dict({})
    d, R = geometry(M_SCALED, TAU, sc.rod.GJ / sc.rod.EI1)
    return sc.with_values(**{"prestress.end_to_end": 1.0 - d,
                             "prestress.twist": R / (2 * np.pi)})


def closed_form_start(sc, N):
    """The closed form at the Lobatto points of degree N, as a start for Newton."""
    L, EI, gamma = sc.rod.length, sc.rod.EI1, sc.rod.GJ / sc.rod.EI1
    sigma = cheb.points(N, 1.0) - 0.5
    lam = frames(M_SCALED, TAU, gamma, sigma)
    pos = position(M_SCALED, TAU, sigma)
    force = np.einsum("nji,j->ni", lam, np.array([0.0, 0.0, TAU]))     # tension along e3
    curvature = np.einsum("nji,nj->ni", lam, darboux(M_SCALED, TAU, gamma, sigma))
    return ChebyshevRest3D.guess(L, force * EI / L ** 2, curvature / L, lam,
                                 (pos - pos[0]) * L)


def scaled(sc, tension, torque):
    L, EI = sc.rod.length, sc.rod.EI1
    return tension * L ** 2 / EI, torque * L / EI


def test_closed_form_is_an_inextensible_rod_meeting_its_end_conditions():
    """The closed form's tangent has unit length, its ends approach by d and its frame turns by
    R: the reference is what it claims before it is used."""
    sigma = np.linspace(-0.5, 0.5, 2001)
    assert np.max(np.abs(np.linalg.norm(tangent(M_SCALED, TAU, sigma), axis=1) - 1)) < 1e-14
    d, R = geometry(M_SCALED, TAU, 0.8)
    ends = position(M_SCALED, TAU, np.array([-0.5, 0.5]))
    assert ends[1, 2] - ends[0, 2] == pytest.approx(1.0 - d, abs=1e-9)
    lam = frames(M_SCALED, TAU, 0.8, np.array([-0.5, 0.5]))
    relative = lam[0].T @ lam[1]
    assert abs(relative[2, 2] - 1.0) < 1e-9           # both ends along the chord
    turn = np.arctan2(relative[1, 0], relative[0, 0])
    assert np.angle(np.exp(1j * (turn - R))) == pytest.approx(0.0, abs=1e-8)


def test_chebyshev_statics_carries_the_localised_buckle_of_the_closed_form():
    """Held at the closed form's approach and turn (d = 0.1005, 8.22 turns), the clamped rod's
    Chebyshev rest state from the closed form carries its tension and moment to 1e-8 (measured
    6.3e-9 and 2.6e-10: the ends' effect) and its shape to 2e-6 L (measured 5.5e-7), at degree
    192; degree 128 agrees with it to 2e-8."""
    sc = buckled_scene()
    coarse = solve_degree(sc, 128, closed_form_start(sc, 128))
    fine = solve_degree(sc, 192, coarse)
    tau, m = scaled(sc, -fine.compression, fine.torque)
    assert tau == pytest.approx(TAU, rel=1e-8)
    assert m == pytest.approx(M_SCALED, rel=1e-8)
    assert scaled(sc, -coarse.compression, 0.0)[0] == pytest.approx(tau, rel=2e-8)
    L = sc.rod.length
    s = np.linspace(0.0, L, 2001)
    ref = position(M_SCALED, TAU, s / L - 0.5)
    assert np.max(np.abs(fine.at(s)["positions"] / L - (ref - ref[0]))) < 2e-6


@pytest.mark.slow
def test_simulator_statics_converges_to_the_localised_buckle_at_second_order():
    """The simulator's 3D statics on 257, 513 and 1025 points, started from the Chebyshev
    state, converges to the closed form's tension at O(h^2) (errors 1.8e-2, 4.7e-3, 1.2e-3;
    orders 1.89, 1.97), and Richardson on the last two meets it to 1e-4 (measured 2.9e-5)."""
    sc = buckled_scene()
    rest = solve_degree(sc, 192, solve_degree(sc, 128, closed_form_start(sc, 128)))
    tensions = []
    for n in (257, 513, 1025):
        grid = grid_state(sc, rest, n)
        tensions.append(scaled(sc, grid.state[0, 8], 0.0)[0])
    error = np.abs(np.array(tensions) - TAU)
    orders = np.log2(error[:-1] / error[1:])
    assert orders[-1] == pytest.approx(2.0, abs=0.05)
    assert orders[0] > 1.8
    assert (4 * tensions[-1] - tensions[-2]) / 3 == pytest.approx(TAU, rel=1e-4)
