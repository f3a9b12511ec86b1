"""The Chebyshev 3D statics (`rodstab.stability.statics3d`) against the simulator's discrete
statics (box scheme, Richardson), the planar Chebyshev statics and Greenhill's closed form."""
import numpy as np
import pytest

from rodstab.accuracy import rest_state
from rodstab.errors import SceneError
from rodstab.sim.discrete import F3, K3
from rodstab.sim.static3d import refine, spatial_rest_state
from rodstab.stability.statics3d import chebyshev_rest_state, solve_degree

from test_twist import greenhill_compression, twisted

SCENES = {
    # the twisted rod: non-planar at any slack
    "twisted 0.9, half a turn": ({"prestress.end_to_end": 0.9, "prestress.twist": 0.5}, 1.0),
    # below the load-free out-of-plane limit: the S-shaped state, free to turn about the chord
    "untwisted 0.35": ({"prestress.end_to_end": 0.35}, 1.0),
    # a stiffer second axis holds the turn, so a follower load leaves a rest state
    "I2 = 1.5 I1, twisted, 0.5 N/m": ({"prestress.end_to_end": 0.9, "prestress.twist": 0.5,
                                       "loads.follower_density": 0.5}, 1.5),
}


def scene_for(values, i2_over_i1):
    sc = twisted(0.0, 0.9).with_values(**values)
    return sc.with_values(**{"rod.I2": i2_over_i1 * sc.rod.I1}) if i2_over_i1 != 1.0 else sc


def numbers(scene, state):
    """Compression, moment about the chord, and the mid-span node's distance from the chord
    (a node on every grid here; the largest distance over the nodes is not smooth in h)."""
    mid = state.positions[(state.s.size - 1) // 2]
    return np.array([-state.state[0, F3], scene.rod.GJ * state.state[0, K3],
                     np.hypot(mid[0], mid[1])])


@pytest.mark.parametrize("name", list(SCENES))
def test_simulator_statics_converge_to_chebyshev_at_second_order(name):
    """The simulator's 3D rest state on 65, 129 and 257 points converges to the Chebyshev one
    at O(h^2), and the twice-extrapolated (Romberg) value meets it to 1e-8 in the compression,
    the moment about the chord and the mid-span distance from the chord.  The Chebyshev value
    is what `rest_state` reports (here asked to 1e-10), with its error estimate."""
    sc = scene_for(*SCENES[name])
    spectral = rest_state(sc, rtol=1e-10)
    assert spectral.method == "chebyshev" and not spectral.planar and spectral.converged
    mid = np.interp(0.5 * sc.rod.length, spectral.s, np.hypot(spectral.positions[:, 0],
                                                                spectral.positions[:, 1]))
    reference = np.array([spectral.compression, spectral.torque, mid])
    state = spatial_rest_state(sc, 65)
    grid = [numbers(sc, state)]
    for n in (129, 257):
        state = refine(sc, state, n)
        grid.append(numbers(sc, state))
    grid = np.array(grid)
    error = np.abs(grid[:, 0] - reference[0])
    orders = np.log2(error[:-1] / error[1:])
    assert orders == pytest.approx([2.0, 2.0], abs=0.05)
    once = (4 * grid[1:] - grid[:-1]) / 3
    twice = (16 * once[1] - once[0]) / 15
    np.testing.assert_allclose(twice, reference, rtol=1e-8)


def test_planar_state_in_3d_meets_the_planar_chebyshev_statics():
    """A planar rest state under a follower load (0.9, 2 N/m) solved as a 3D state (13 fields,
    quaternion frames) meets the planar Chebyshev statics (angle formulation) to 1e-10."""
    sc = twisted(0.0, 0.9).with_values(**{"loads.follower_density": 2.0})
    planar = rest_state(sc)
    assert planar.method == "chebyshev" and planar.planar
    spatial = chebyshev_rest_state(sc, spatial_rest_state(sc, 33))
    assert spatial.compression == pytest.approx(planar.compression, rel=1e-10)
    assert np.max(np.abs(spatial.positions[:, 1])) < 1e-12 * sc.rod.length


@pytest.mark.parametrize("turns, guess", [(1.0, 24.0), (2.5, -25.8)])
def test_chebyshev_twisted_rod_meets_greenhill_to_1e_7(turns, guess):
    """At slacks 1e-4 and 2e-4 the twisted rod is barely buckled; its compression, extrapolated
    linearly to zero slack, is Greenhill's critical one at the end moment 2 pi T GJ / L
    (mpmath) to 1e-7, the O(slack^2) remainder: the spectral statics leaves no grid error."""
    values = []
    for slack in (1e-4, 2e-4):
        sc = twisted(turns, 1.0 - slack)
        c = chebyshev_rest_state(sc)
        values.append(c.compression * sc.rod.length ** 2 / sc.rod.EI1)
    m = 2 * np.pi * turns * sc.rod.GJ / sc.rod.EI1
    reference = greenhill_compression(m, guess)
    assert 2 * values[0] - values[1] == pytest.approx(reference, rel=1e-7)
    # and without the extrapolation the O(slack) shift shows: the extrapolation is needed
    assert abs(values[0] - reference) > 1e-6 * abs(reference)


def test_error_estimate_bounds_the_error_against_a_refined_degree():
    """The ladder's error estimate (the difference of its last two degrees) is at least the
    actual error of the value against degree 128."""
    sc = scene_for(*SCENES["untwisted 0.35"])
    c = chebyshev_rest_state(sc, rtol=1e-6)
    fine = solve_degree(sc, 128, c)
    assert abs(c.compression - fine.compression) <= c.compression_error
    assert abs(c.torque - fine.torque) <= c.torque_error


def test_chebyshev_statics_refuses_a_pinned_left_end():
    sc = twisted(0.0, 0.9).with_values(**{"ends.left": "pinned"})
    with pytest.raises(SceneError, match="ends.left"):
        solve_degree(sc, 16, None)
