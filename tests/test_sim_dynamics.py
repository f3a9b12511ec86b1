"""Time integration: order, energy, numerical and physical dissipation, planarity, stability."""
import numpy as np
import pytest

from conftest import cantilever_mode, unit_rod, velocity_start
from rodstab.galpha import GeneralizedAlpha
from rodstab.sim import RecordSpec, simulate

BETA1 = 1.8751040687119611


def first_mode_start(n, amp):
    return velocity_start(amp * cantilever_mode(BETA1, np.linspace(0, 1, n))[1])


@pytest.mark.parametrize("rho", [0.0, 0.5])
def test_second_order_in_time_large_amplitude(cantilever, rho):
    """Tip position at t = 1 of a large (0.6 L) swing, against dt = 1/3200."""
    y0 = first_mode_start(33, 1.0)

    def tip(dt):
        tr = simulate(cantilever.with_values(**{"numerics.newton_tol": 1e-12}), initial=y0, dt=dt,
                      t_end=1.0, nodes=33, rho_inf=rho, record=RecordSpec(positions_at=(1.0,)))
        return tr.records["positions"][:, 0], tr.records["positions"][-1, 0]

    swing, ref = tip(1 / 3200)
    assert np.ptp(swing[:, 0]) > 0.5          # nonlinear regime: the tip swings over half of L
    dts = np.array([1 / 50, 1 / 100, 1 / 200, 1 / 400])
    errs = np.array([np.linalg.norm(tip(dt)[1] - ref) for dt in dts])
    slope = np.polyfit(np.log(dts), np.log(errs), 1)[0]
    assert slope == pytest.approx(2.0, abs=0.1)


def test_energy_conserved_without_dissipation(cantilever):
    n, periods, per = 33, 100, 50
    omega = BETA1 ** 2
    T = 2 * np.pi / omega
    tr = simulate(cantilever, initial=first_mode_start(n, 1e-3), dt=T / per, t_end=periods * T,
                  nodes=n, rho_inf=1.0, record=RecordSpec(energy=True, shear_midspan=False))
    E = tr.records["kinetic"] + tr.records["elastic"]
    assert np.ptp(E) / E[0] < 1e-6


def principal_decay(rho, z):
    """|principal root| of generalized-alpha's amplification on y' = i z y / dt."""
    ga = GeneralizedAlpha.from_rho_inf(rho)
    am, af, g = ga.alpha_m, ga.alpha_f, ga.gamma
    A = np.array([[-af * 1j * z, am], [1.0, -g]])
    B = np.array([[(1 - af) * 1j * z, -(1 - am)], [1.0, 1 - g]])
    lam = np.linalg.eigvals(np.linalg.solve(A, B))
    return abs(lam[np.argmin(abs(lam - np.exp(1j * z)))])


@pytest.mark.parametrize("rho", [0.0, 0.5])
def test_numerical_dissipation_matches_the_scheme(cantilever, rho):
    n, per, periods = 33, 20, 10
    omega = BETA1 ** 2
    dt = 2 * np.pi / omega / per
    steps = per * periods
    tr = simulate(cantilever, initial=first_mode_start(n, 1e-3), dt=dt, t_end=steps * dt,
                  nodes=n, rho_inf=rho, record=RecordSpec(energy=True, shear_midspan=False))
    E = tr.records["kinetic"] + tr.records["elastic"]
    # after one period the small content of unresolved modes is gone (they decay like rho^n);
    # from there on the energy of the first mode decays as |principal root|^(2 n)
    predicted = principal_decay(rho, omega * dt) ** (2 * (steps - per))
    assert predicted < 0.99                                # it does decay
    assert np.log(E[-1] / E[per]) == pytest.approx(np.log(predicted), rel=1e-2)


def test_stokes_decay_rate_matches_linear_theory():
    # c_n = rho_f d C_n / 2 = 0.1: amplitude decays as exp(-c_n t / (2 m))
    scene = unit_rod(ends={"left": "clamped", "right": "free"},
                     drag={"law": "stokes", "Cn": 0.2, "Ct": 0.0})
    n = 65
    omega = BETA1 ** 2
    T = 2 * np.pi / omega
    tr = simulate(scene, initial=first_mode_start(n, 1e-4), dt=T / 100, t_end=20 * T, nodes=n,
                  rho_inf=1.0, record=RecordSpec(positions_at=(1.0,), shear_midspan=False))
    x = tr.records["positions"][:, 0, 0]
    t = tr.t
    k = np.flatnonzero((x[1:-1] > x[:-2]) & (x[1:-1] >= x[2:])) + 1
    # parabolic refinement of each crest
    a, b, c = x[k - 1], x[k], x[k + 1]
    peak = b - 0.25 * (a - c) ** 2 / (a - 2 * b + c)
    tp = t[k] + 0.5 * (a - c) / (a - 2 * b + c) * (t[1] - t[0])
    rate = -np.polyfit(tp, np.log(peak), 1)[0]
    assert rate == pytest.approx(0.05, rel=1e-2)


def test_planar_scene_stays_planar_in_the_3d_solver():
    scene = unit_rod(prestress={"end_to_end": 0.8}, loads={"follower_density": 20.0},
                     drag={"law": "stokes", "Cn": 2.0}, perturbation={"amplitude": 0.01})
    tr = simulate(scene, dt=0.01, t_end=10.0, nodes=17, planar=False,
                  record=RecordSpec(out_of_plane=True, positions_at=(0.5,)))
    assert tr.stats["steps"] == 1000
    assert np.ptp(tr.records["positions"][:, 0, 0]) > 1e-4    # it moves in the plane
    assert np.max(tr.records["out_of_plane"]) < 1e-12


@pytest.mark.parametrize("dt", [0.05, 1.0])
def test_huge_steps_stay_bounded_and_closed(dt):
    """dt far above the period of the highest resolved mode (about 2 pi / (pi N)^2 = 6e-4)."""
    scene = unit_rod(prestress={"end_to_end": 0.8}, perturbation={"amplitude": 0.02})
    tr = simulate(scene, dt=dt, t_end=1000 * dt, nodes=33, rho_inf=0.5,
                  record=RecordSpec(energy=True, closure=True))
    E = tr.records["kinetic"] + tr.records["elastic"]
    assert tr.stats["steps"] == 1000
    assert np.all(np.isfinite(E)) and E.max() <= E[0] * (1 + 1e-6)
    assert np.max(tr.records["closure"]) < 1e-8
