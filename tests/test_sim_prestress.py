"""Pre-stress the paper's way: move one clamp towards the other in time, let drag settle it."""
import numpy as np
import pytest

from conftest import unit_rod
from rodstab.sim import RecordSpec, simulate, static_state


def test_moving_clamp_reaches_the_static_buckled_state():
    r_start, r_end, T_move, T_end, dt = 0.999, 0.8, 4.0, 24.0, 0.01
    scene = unit_rod(prestress={"end_to_end": r_start}, drag={"law": "stokes", "Cn": 4.0, "Ct": 0.5},
                     perturbation={"amplitude": 0.0})
    dL = r_start - r_end

    def speed(t):
        return dL * np.pi / (2 * T_move) * np.sin(np.pi * t / T_move) if t < T_move else 0.0

    traj = simulate(scene, dt=dt, t_end=T_end, nodes=65, rho_inf=0.5, end_speed=speed,
                    record=RecordSpec(closure=True, every=100))
    # the clamp travels by the trapezoidal sum of the speed on the step grid
    t = np.arange(int(round(T_end / dt)) + 1) * dt
    v = np.array([speed(x) for x in t])
    travel = np.sum(0.5 * dt * (v[1:] + v[:-1]))
    assert travel == pytest.approx(dL, rel=1e-4)
    target = static_state(unit_rod(prestress={"end_to_end": r_start - travel}), nodes=65)
    compression = abs(traj.state[0, 8])
    assert compression == pytest.approx(target.compression, rel=1e-6)
    assert np.max(np.abs(traj.state[:, 10] - target.kappa[:, 1])) < 1e-6 * np.max(np.abs(target.kappa[:, 1]))
    assert np.max(traj.records["closure"]) < 1e-10


@pytest.mark.parametrize("ends", [("pinned", "pinned"), ("pinned", "clamped"), ("clamped", "pinned")])
@pytest.mark.parametrize("planar", [True, False])
def test_held_ends_with_a_pin_settle_back_to_the_static_state(ends, planar):
    """A disturbed buckled rod with a pin (whose frame turns) returns to its rest state.

    In 3D the out-of-plane kick also turns the rod about its chord, a neutral motion (both ends
    on the chord): it comes to rest in the same shape in a turned plane, so the bending
    curvature's magnitude, not its components, is compared, and the twist vanishes."""
    scene = unit_rod(ends={"left": ends[0], "right": ends[1]}, prestress={"end_to_end": 0.8},
                     loads={"follower_density": 5.0}, drag={"law": "stokes", "Cn": 8.0, "Ct": 1.0},
                     perturbation={"plane": "in" if planar else "both", "amplitude": 0.01})
    rest = static_state(scene, nodes=33)
    traj = simulate(scene, nodes=33, dt=0.02, t_end=30.0, planar=planar,
                    record=RecordSpec(closure=True, every=50))
    assert abs(traj.state[:, 8]).max() == pytest.approx(abs(rest.f[:, 2]).max(), rel=1e-6)
    bend = np.hypot(traj.state[:, 9], traj.state[:, 10]) * np.sign(traj.state[:, 10])
    assert np.max(np.abs(bend - rest.kappa[:, 1])) < 1e-6 * np.max(np.abs(rest.kappa))
    assert np.max(np.abs(traj.state[:, 11])) < 1e-6 * np.max(np.abs(rest.kappa))   # no twist
    assert np.max(np.abs(traj.state[:, 0:6])) < 1e-6                           # at rest
    assert np.max(traj.records["closure"]) < 1e-9
