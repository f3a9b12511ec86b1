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
