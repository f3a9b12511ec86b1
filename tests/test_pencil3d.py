"""The Chebyshev pencil about 3D rest states (`rodstab.stability.pencil3d`) against the
simulator's discrete pencil (`rodstab.sim.linearize`), which must converge to it at O(h^2)."""
import numpy as np
import pytest

from rodstab.scene import scene_from_dict
from rodstab.sim.linearize import discrete_spectrum
from rodstab.sim.static3d import refine, resolved_band, spatial_rest_state, turns_freely
from rodstab.stability.pencil3d import least_stable, spatial_spectrum
from rodstab.stability.statics3d import chebyshev_rest_state, solve_degree

STATES = {"twisted 0.9, half a turn": {"prestress.end_to_end": 0.9, "prestress.twist": 0.5},
          "untwisted 0.35 (S-shaped)": {"prestress.end_to_end": 0.35}}


def grid_least_stable(scene, state, band):
    lam = discrete_spectrum(scene, state, np.arange(12))
    lam = lam[np.abs(lam) < band]
    if turns_freely(scene):
        lam = np.delete(lam, int(np.argmin(np.abs(lam))))
    return lam[np.argmax(lam.real)]


@pytest.mark.parametrize("name", list(STATES))
def test_discrete_pencil_converges_to_the_chebyshev_pencil_at_second_order(name):
    """The least stable resolved pair of the full 3D pencil about the 3D rest state: the
    Chebyshev value is settled to 1e-8 between degrees 48 and 64 (twisted: -1.0393059 +-
    29.863818i 1/s; S-shaped: -0.9411431 +- 14.035287i); the simulator's on 65 and 129 points
    approaches it at O(h^2) (the error ratio is 4.0) and its Richardson value meets it to
    1e-4.  The pencil has one zero eigenvalue, the turn about the chord, and no other: the
    right end is held by its linearised closure."""
    sc = scene_from_dict({"drag": {"law": "stokes"}}).with_values(**STATES[name])
    grid = spatial_rest_state(sc, 65)
    band = resolved_band(sc, 33)
    c48 = chebyshev_rest_state(sc, grid, rtol=1e-6, degrees=(32, 48))
    c64 = solve_degree(sc, 64, c48)
    ref = least_stable(sc, c64, band)
    assert abs(least_stable(sc, c48, band) - ref) < 1e-8 * abs(ref)
    low = spatial_spectrum(sc, c64)
    assert np.sum(np.abs(low) < 1e-6) == 1 and np.sort(np.abs(low))[1] > 1.0
    values = [grid_least_stable(sc, grid.state, band),
              grid_least_stable(sc, refine(sc, grid, 129).state, band)]
    errors = [abs(v - ref) for v in values]
    assert errors[0] / errors[1] == pytest.approx(4.0, rel=0.05)
    assert abs((4 * values[1] - values[0]) / 3 - ref) < 1e-4 * abs(ref)
