"""Planar rest states of the simulator against the elastica in closed form."""
import mpmath as mp
import numpy as np
import pytest

from conftest import unit_rod
from rodstab.errors import SceneError
from rodstab.sim import static_state
from rodstab.sim.integrator import operator_for


def elastica_compression(end_to_end):
    """P L^2 / EI = 16 K(k)^2 with L_ee / L = 2 E(k) / K(k) - 1 (mpmath, parameter m = k^2)."""
    m = mp.findroot(lambda m: 2 * mp.ellipe(m) / mp.ellipk(m) - 1 - end_to_end, 0.5)
    return float(16 * mp.ellipk(m) ** 2)


@pytest.mark.parametrize("r", [0.5, 0.7, 0.9, 0.98])
def test_clamped_clamped_elastica(r):
    state = static_state(unit_rod(prestress={"end_to_end": r}), nodes=2049)
    assert state.compression == pytest.approx(elastica_compression(r), rel=1e-5)
    # the reconstructed shape closes on the clamp and the symmetric mode's midpoint is extremal
    assert state.z[-1] == pytest.approx(r, abs=1e-12)
    assert abs(state.theta[-1]) < 1e-12
    assert np.argmax(np.abs(state.x)) == 1024


def test_static_error_is_second_order_in_h():
    ref = elastica_compression(0.8)
    errs = [abs(static_state(unit_rod(prestress={"end_to_end": 0.8}), nodes=n).compression - ref)
            for n in (65, 129, 257)]
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert orders == pytest.approx([2.0, 2.0], abs=0.05)


def test_static_state_is_a_rest_state_of_the_dynamic_equations():
    scene = unit_rod(prestress={"end_to_end": 0.8}, loads={"follower_density": 10.0})
    state = static_state(scene, nodes=65)
    op = operator_for(scene, 65)
    y = state.state_vector()
    r = op.residual(np.zeros_like(y), y)
    assert np.max(np.abs(r)) < 1e-8 * state.compression


def test_cantilever_under_follower_load_stays_straight():
    state = static_state(unit_rod(ends={"left": "clamped", "right": "free"},
                                  loads={"follower_density": 3.0, "tip_follower": 2.0}), nodes=33)
    # axial force -F (L - s) - P, compression F L + P at the clamp
    assert state.compression == pytest.approx(5.0, rel=1e-12)
    assert np.allclose(state.f[:, 2], -3.0 * (1 - state.s) - 2.0, atol=1e-12)
    assert state.max_deflection < 1e-14


def test_straight_held_rod_with_load_is_rejected():
    with pytest.raises(SceneError, match="prestress.end_to_end"):
        static_state(unit_rod(loads={"follower_density": 1.0}))


def test_pinned_free_rod_turns_freely_under_follower_loads():
    from rodstab.errors import ConvergenceError
    scene = unit_rod(ends={"left": "pinned", "right": "free"}, loads={"follower_density": 4.0})
    state = static_state(scene, nodes=33)
    assert state.compression == pytest.approx(4.0, rel=1e-12)
    assert np.max(np.abs(state.kappa)) < 1e-12
    # a transverse load that follows the rod has a net moment about the pin: no rest state
    with pytest.raises(ConvergenceError, match="net moment"):
        static_state(scene, nodes=33, normal_load=lambda s: 1e-3 * np.ones_like(s))
