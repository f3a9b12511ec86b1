"""Small vibrations of straight rods against Euler-Bernoulli theory and torsional waves."""
import numpy as np
import pytest

from conftest import cantilever_mode, unit_rod, velocity_start
from rodstab.analysis import fit_frequencies
from rodstab.sim import RecordSpec, simulate
from rodstab.sim.linearize import TRANSVERSE_IN_PLANE, discrete_spectrum

CF_ROOTS = [1.8751040687119611, 4.6940911329741745]
CC_ROOTS = [4.7300407448627040, 7.8532046240958376]


def run_mode(scene, y0, omega, planar, nodes, periods=20, steps=200, record=None):
    T = 2 * np.pi / omega
    return simulate(scene, initial=y0, dt=T / steps, t_end=periods * T, nodes=nodes, rho_inf=1.0,
                    planar=planar, record=record or RecordSpec(positions_at=(1.0,)))


@pytest.mark.parametrize("k", [0, 1])
def test_cantilever_bending_in_plane(cantilever, k):
    n = 129
    s = np.linspace(0, 1, n)
    omega = CF_ROOTS[k] ** 2
    y0 = velocity_start(1e-4 * cantilever_mode(CF_ROOTS[k], s)[1])
    traj = run_mode(cantilever, y0, omega, True, n)
    w = fit_frequencies(traj.t, traj.records["positions"][:, 0, 0])[0]
    assert w == pytest.approx(omega, rel=1e-3)


def test_cantilever_bending_out_of_plane_equals_in_plane(cantilever):
    n = 65
    s = np.linspace(0, 1, n)
    omega = CF_ROOTS[0] ** 2
    slope = 1e-4 * cantilever_mode(CF_ROOTS[0], s)[1]
    traj_out = run_mode(cantilever, velocity_start(slope, "out"), omega, False, n, periods=10)
    traj_in = run_mode(cantilever, velocity_start(slope, "in"), omega, True, n, periods=10)
    w_out = fit_frequencies(traj_out.t, traj_out.records["positions"][:, 0, 1])[0]
    w_in = fit_frequencies(traj_in.t, traj_in.records["positions"][:, 0, 0])[0]
    assert w_out == pytest.approx(omega, rel=1e-3)
    assert w_out == pytest.approx(w_in, rel=1e-9)   # isotropic section: the same discrete mode


def test_torsional_frequency_cantilever():
    scene = unit_rod(ends={"left": "clamped", "right": "free"})
    n = 65
    s = np.linspace(0, 1, n)
    omega = 0.5 * np.pi * np.sqrt(scene.rod.GJ / scene.rod.rotary_inertia[2])
    y0 = np.zeros((n, 12))
    y0[:, 5] = 1e-3 * np.sin(0.5 * np.pi * s)   # twist rate w3: E3 holds (it has no w3)
    traj = run_mode(scene, y0, omega, False, n, periods=10,
                    record=RecordSpec(state_at=(0.5,), closure=False))
    w = fit_frequencies(traj.t, traj.records["state"][:, 0, 5])[0]
    assert w == pytest.approx(omega, rel=1e-3)


def test_torsional_frequencies_clamped_clamped_spectrum():
    scene = unit_rod()
    speed = np.sqrt(scene.rod.GJ / scene.rod.rotary_inertia[2])
    lam = discrete_spectrum(scene, np.zeros((129, 12)), np.array([5, 11]))
    w = np.sort(lam.imag[lam.imag > 1e-6])[:3]
    assert w == pytest.approx(np.pi * np.arange(1, 4) * speed, rel=1e-3)


@pytest.mark.parametrize("ends,roots", [(("clamped", "clamped"), CC_ROOTS),
                                        (("clamped", "free"), CF_ROOTS)])
def test_discrete_spectrum_of_straight_rod(ends, roots):
    """The simulator's own linearisation (its Jacobian pencil) against Euler-Bernoulli.

    About the straight clamped-clamped rod the inextensible tension is undetermined and any
    finite transverse motion shortens the chord, so the held straight rod cannot vibrate at finite
    amplitude in this model; its small-vibration frequencies are those of the linearised
    transverse equations, computed here from the simulator's Jacobian.
    """
    scene = unit_rod(ends={"left": ends[0], "right": ends[1]})
    lam = discrete_spectrum(scene, np.zeros((257, 12)), TRANSVERSE_IN_PLANE)
    w = np.sort(lam.imag[(lam.imag > 1e-6) & (np.abs(lam) < 1e4)])[:2]
    assert w == pytest.approx(np.array(roots) ** 2, rel=1e-3)
