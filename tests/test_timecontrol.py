"""Local error control in time: the scheme's error constant (against mpmath and against the
simulator's own phase error), the controller's convergence in its tolerance, resuming a
controlled run, bad input."""
import mpmath as mp
import numpy as np
import pytest

from conftest import cantilever_mode, velocity_start
from rodstab.errors import SceneError
from rodstab.galpha import GeneralizedAlpha
from rodstab.sim import RecordSpec, simulate
from rodstab.sim.timecontrol import error_constant

BETA1 = 1.8751040687119611


def first_mode_start(n, amp):
    return velocity_start(amp * cantilever_mode(BETA1, np.linspace(0, 1, n))[1])


def principal_root(rho, z):
    """The principal root of the scheme's amplification on y' = (z / dt) y, in mpmath."""
    ga = GeneralizedAlpha.from_rho_inf(rho)
    am, af, g = (mp.mpf(ga.alpha_m), mp.mpf(ga.alpha_f), mp.mpf(ga.gamma))
    # unknowns (y_{n+1}, ydot_{n+1}) from (y_n, ydot_n):
    #   am ydot1 + (1 - am) ydot0 = z [af y1 + (1 - af) y0]      (dt = 1)
    #   y1 = y0 + (1 - g) ydot0 + g ydot1
    A = mp.matrix([[-af * z, am], [1, -g]])
    B = mp.matrix([[(1 - af) * z, -(1 - am)], [1, 1 - g]])
    eig = mp.eig(mp.inverse(A) * B)[0]
    return min(eig, key=lambda r: abs(r - mp.e ** z))


@pytest.mark.parametrize("rho", [0.0, 0.5, 1.0])
def test_error_constant_is_the_principal_roots(rho):
    mp.mp.dps = 40
    z = mp.mpf("1e-8")
    measured = (principal_root(rho, z) - mp.e ** z) / z ** 3
    assert error_constant(GeneralizedAlpha.from_rho_inf(rho)) == pytest.approx(float(measured),
                                                                                rel=1e-6)


def _crossing_frequency(t, x):
    """Frequency (Hz) from a least-squares fit of the zero-crossing times of x(t)."""
    i = np.flatnonzero(np.sign(x[1:]) * np.sign(x[:-1]) < 0)
    tc = t[i] - x[i] * (t[i + 1] - t[i]) / (x[i + 1] - x[i])
    return 1.0 / (2.0 * np.polyfit(np.arange(tc.size), tc, 1)[0])


@pytest.mark.parametrize("rho", [0.5, 1.0])
def test_phase_error_of_a_step_follows_the_error_constant(cantilever, rho):
    # a local error C dt^3 y''' per step shifts the frequency of a vibration by -C (omega dt)^2:
    # the cantilever's first mode (16 nodes, small amplitude: linear) at three steps
    y0 = first_mode_start(16, 1e-4)
    f = {}
    for dt in (0.08, 0.04):
        tr = simulate(cantilever, initial=y0, nodes=16, dt=dt, t_end=30.0, rho_inf=rho,
                      record=RecordSpec(positions_at=(1.0,)))
        f[dt] = _crossing_frequency(tr.t, tr.records["positions"][:, 0, 0])
    omega = 2 * np.pi * f[0.04]
    measured = -(f[0.08] - f[0.04]) / f[0.04] / (omega ** 2 * (0.08 ** 2 - 0.04 ** 2))
    assert measured == pytest.approx(error_constant(GeneralizedAlpha.from_rho_inf(rho)), rel=0.03)


def _tip(cantilever, y0, **numerics):
    tr = simulate(cantilever.with_values(**{"numerics.newton_tol": 1e-12}), initial=y0,
                  nodes=17, t_end=2.0, record=RecordSpec(positions_at=(1.0,)), **numerics)
    return tr.records["positions"][-1, 0], tr


def test_controlled_error_falls_as_the_tolerance_to_two_thirds(cantilever):
    # a large swing (0.6 L of tip travel); reference: fixed steps of 1/1600 and 1/3200 s with
    # one Richardson step (second order).  Local error ~ rtol per step and h ~ rtol^(1/3) give
    # a global error ~ h^2 ~ rtol^(2/3): a factor 4.6 per decade
    y0 = first_mode_start(17, 1.0)
    fine, half = _tip(cantilever, y0, dt=1 / 1600)[0], _tip(cantilever, y0, dt=1 / 3200)[0]
    ref = half + (half - fine) / 3
    errors, steps = [], []
    for rtol in (1e-3, 1e-4):
        tip, tr = _tip(cantilever, y0, dt=0.1, time_rtol=rtol)
        errors.append(np.linalg.norm(tip - ref))
        steps.append(tr.stats["time_control"]["accepted"])
    # measured: 9.3e-3 and 2.6e-3 m in 48 and 94 steps
    assert 2.5 < errors[0] / errors[1] < 9.0
    assert 1.6 < steps[1] / steps[0] < 3.0             # 10^(1/3) = 2.15
    # the global error stays below the sum of the local tolerances (rtol L per step)
    for rtol, error, n in zip((1e-3, 1e-4), errors, steps):
        assert error < n * rtol


def test_controlled_run_resumes_bit_for_bit(cantilever, tmp_path):
    y0 = first_mode_start(17, 0.5)
    opts = dict(initial=y0, nodes=17, dt=0.1, time_rtol=1e-3, checkpoint_every=0.5,
                checkpoint_path=tmp_path / "ck.npz")
    whole = simulate(cantilever, t_end=2.0, **opts)
    simulate(cantilever, t_end=1.0, **opts)
    resumed = simulate(cantilever, t_end=2.0, resume_from=tmp_path / "ck.npz", **opts)
    assert np.array_equal(whole.state, resumed.state)
    assert whole.stats["time_control"] == resumed.stats["time_control"]


def test_time_rtol_must_be_a_fraction(cantilever):
    with pytest.raises(SceneError, match=r"^time_rtol: must be a number in \(0, 1\), got 2"):
        simulate(cantilever, t_end=0.1, nodes=9, time_rtol=2)
