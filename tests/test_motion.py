"""The motion classifier against motions whose kind and frequencies are known in closed form."""
import numpy as np
import pytest

from rodstab.motion import classify_motion, regularity

L = 1.0
S = np.array([0.5, 0.25, 0.75])                       # mid-span first
T = np.arange(0.0, 120.0, 0.01)


def _track(radius, angle, z=None):
    """Points (n, 3, 3) at distances radius (n, 3) from the axis and angles angle (n, 3)."""
    z = np.broadcast_to(S, radius.shape) if z is None else z
    return np.stack([radius * np.cos(angle), radius * np.sin(angle), z], axis=2)


def _ones():
    return np.ones((T.size, S.size))


def test_rigid_rotation_of_a_bent_shape_is_a_whirl_at_its_rate():
    rate = 0.7
    r = 0.2 * S ** 2 * _ones()
    m = classify_motion(T, _track(r, 2 * np.pi * rate * T[:, None] + 0.3 * S), L)
    assert m.label == "whirling" and not m.planar and m.settled
    assert m.frequencies["rotation"] == pytest.approx(rate, rel=1e-6)
    # the other sense of rotation
    m = classify_motion(T, _track(r, -2 * np.pi * rate * T[:, None] + 0.3 * S), L)
    assert m.label == "whirling" and m.frequencies["rotation"] == pytest.approx(-rate, rel=1e-6)


def test_beating_in_a_turned_plane_is_planar_at_its_frequency():
    f = 1.37
    x = (0.3 + 0.05 * np.sin(2 * np.pi * f * T) + 0.01 * np.cos(4 * np.pi * f * T))[:, None]
    r = x * np.sin(np.pi * S) * (1 + 0.2 * np.sin(2 * np.pi * f * T)[:, None] * S)
    m = classify_motion(T, _track(r, 0.4 * _ones()), L)
    assert m.label == "planar-beating" and m.planar and m.settled
    assert m.frequencies["shape"] == pytest.approx(f, rel=1e-6)
    assert m.misfit < 1e-6


def test_a_turning_plane_of_beating_is_a_swirl_with_both_frequencies():
    f, rate = 1.3, 0.1
    r = (0.2 + 0.05 * np.sin(2 * np.pi * f * T))[:, None] * np.sin(np.pi * S)
    m = classify_motion(T, _track(r, 2 * np.pi * rate * T[:, None] * _ones()), L)
    assert m.label == "swirling" and not m.planar
    assert m.frequencies["rotation"] == pytest.approx(rate, rel=1e-4)
    assert m.frequencies["shape"] == pytest.approx(f, rel=1e-5)


def test_swirl_reversals_are_counted_at_their_times():
    period = 16.0                                      # of the swirl direction: flips every 8 s
    omega = 2 * np.pi * 0.5 * np.tanh(5 * np.sin(2 * np.pi * T / period))
    theta = np.concatenate([[0.0], np.cumsum(0.5 * (omega[1:] + omega[:-1]) * np.diff(T))])
    r = 0.2 * np.sin(np.pi * S) * _ones()
    m = classify_motion(T, _track(r, theta[:, None] * _ones()), L,
                        twist=np.sin(2 * np.pi * T / period))
    assert m.label == "swirl-flip"
    expected = np.arange(64.0, 120.0, 8.0)             # sign changes of the rate in (60, 120)
    assert m.flips.count == expected.size
    assert np.allclose(m.flips.times, expected, atol=0.02)
    assert m.flips.mean_interval_s == pytest.approx(8.0, abs=1e-2)
    assert m.flips.interval_spread < 1e-2
    assert m.flips.twist.size and abs(m.flips.to_dict()["twist_at_flip"]) < 1e-2


def test_a_swing_about_the_chord_is_periodic_out_of_the_plane():
    f = 0.9
    angle = 0.8 * np.sin(2 * np.pi * f * T)[:, None] * _ones()
    m = classify_motion(T, _track(0.2 * np.sin(np.pi * S) * _ones(), angle), L)
    assert m.label == "non-planar-periodic" and not m.planar and m.flips is None
    assert m.frequencies["shape"] == pytest.approx(f, rel=1e-6)


def test_two_incommensurate_frequencies_are_quasi_periodic():
    golden = 0.5 * (1 + np.sqrt(5))
    x = 0.3 + 0.05 * np.sin(2 * np.pi * T) + 0.03 * np.sin(2 * np.pi * golden * T + 1.0)
    m = classify_motion(T, _track(x[:, None] * np.sin(np.pi * S), 0 * _ones()), L)
    assert m.label == "quasi-periodic" and m.planar
    assert m.frequencies["shape"] == pytest.approx(1.0, rel=1e-4)
    assert m.frequencies["second"] == pytest.approx(golden, rel=1e-4)


def test_a_period_doubled_cycle_is_periodic_at_half_the_frequency():
    f = 1.2
    x = 0.3 + 0.05 * np.sin(2 * np.pi * f * T) + 0.02 * np.sin(np.pi * f * T + 0.4)
    reg = regularity(T[T > 60], x[T > 60])
    assert reg["kind"] == "periodic" and reg["shape"] == pytest.approx(f / 2, rel=1e-5)


def test_a_chaotic_signal_is_irregular():
    from scipy.integrate import solve_ivp
    sol = solve_ivp(lambda t, u: [10 * (u[1] - u[0]), u[0] * (28 - u[2]) - u[1],
                                  u[0] * u[1] - 8 / 3 * u[2]],
                    (0, T[-1]), [1.0, 1.0, 1.0], t_eval=T, rtol=1e-9, atol=1e-9)
    x = 0.3 + 0.005 * sol.y[0]
    m = classify_motion(T, _track(x[:, None] * np.sin(np.pi * S), 0 * _ones()), L)
    assert m.label == "irregular"


def test_a_still_shape_is_rest_and_a_twisted_one_not_planar():
    r = 0.2 * np.sin(np.pi * S) * _ones()
    m = classify_motion(T, _track(r, 0.5 * S * _ones()), L)
    assert m.label == "rest" and not m.planar


def test_a_growing_out_of_plane_part_leaves_planar_beating_unsettled():
    f, growth = 1.0, 0.05
    x = (0.3 + 0.05 * np.sin(2 * np.pi * f * T))[:, None] * np.sin(np.pi * S)
    pts = _track(x, 0 * _ones())
    pts[:, :, 1] = 1e-7 * np.exp(growth * T)[:, None] * np.sin(2 * np.pi * f * T)[:, None]
    m = classify_motion(T, pts, L)
    assert m.label == "planar-beating" and m.planar and not m.settled
    assert m.out_of_plane_growth == pytest.approx(growth, rel=0.1)


# -- real runs: the classifier's labels and frequencies against the linear theory --------------

def _discrete_hopf(nodes):
    """Hopf point (beta, omega) of the simulator's own linearised rod: the finite eigenvalues of
    its discrete pencil about the straight state, an independent solver of the same equations."""
    from scipy.optimize import brentq
    from rodstab.sim.linearize import TRANSVERSE_IN_PLANE, discrete_spectrum
    from rodstab.sim.static import static_state
    from rodstab.studies.filaments import overdamped_rod

    def lead(beta):
        sc = overdamped_rod(beta, nodes)
        lam = discrete_spectrum(sc, static_state(sc, nodes=nodes).state_vector(),
                                TRANSVERSE_IN_PLANE)
        return lam[np.argmax(lam.real)]

    beta = brentq(lambda b: lead(b).real, 60.0, 100.0, xtol=1e-10)
    return beta, abs(lead(beta).imag)


def _whirl_run(beta, nodes, dt, t_end):
    from rodstab.sim import RecordSpec, simulate
    from rodstab.studies.filaments import overdamped_rod
    sc = overdamped_rod(beta, nodes).with_values(**{"perturbation.plane": "both"})
    rec = RecordSpec(positions_at=(0.5, 0.25, 0.75, 1.0), shear_midspan=False, closure=False)
    tr = simulate(sc, t_end=t_end, dt=dt, nodes=nodes, planar=False, record=rec)
    return classify_motion(tr.t, tr.records["positions"], 1.0, start=0.7)


@pytest.mark.slow            # about a minute; the default run keeps the other checks
def test_overdamped_filament_whirls_at_the_hopf_frequency_near_onset():
    """Past its Hopf point the 3D overdamped clamped-free filament (uniform follower load) leaves
    planar beating for a whirl, a rigid rotation, as its planar cycle's out-of-plane multiplier
    (about 2.9, `test_orbit`) says it must; near onset the whirl turns at the Hopf frequency.
    Reference: the discrete pencil's Hopf point of the same grid (16 nodes: beta_h = 79.218,
    omega_h = 208.19).  The whirl's rate at 1.06 and 1.12 beta_h, extrapolated linearly to
    beta_h, meets omega_h / 2 pi to 1.7e-3 with dt = T / 60 and to 9e-4 with T / 100 (the
    extrapolation's own error is near 5e-4); asserted to 3e-3."""
    nodes = 16
    beta_h, omega_h = _discrete_hopf(nodes)
    dt = 2 * np.pi / omega_h / 60
    rates = []
    for ratio in (1.06, 1.12):
        m = _whirl_run(ratio * beta_h, nodes, dt, 6.0)
        assert m.label == "whirling" and m.settled and not m.planar
        rates.append(abs(m.frequencies["rotation"]))
    at_onset = 2 * rates[0] - rates[1]
    assert at_onset == pytest.approx(omega_h / (2 * np.pi), rel=3e-3)


def test_a_decaying_oscillation_is_rest_not_settled():
    x = (0.3 + 0.05 * np.exp(-0.1 * T) * np.sin(2 * np.pi * T))[:, None] * np.sin(np.pi * S)
    m = classify_motion(T, _track(x, 0 * _ones()), L)
    assert m.label == "rest" and not m.settled and m.amplitude_ratio == pytest.approx(
        np.exp(-0.1 * 30), rel=2e-2)
