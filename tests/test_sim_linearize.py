"""The simulator's linearisation keeps the symmetry of the clamped-clamped rod."""
import numpy as np
import pytest

from rodstab.scene import scene_from_dict
from rodstab.sim import static_state
from rodstab.sim.linearize import discrete_spectrum

OUT_OF_PLANE = np.array([1, 3, 5, 7, 9, 11])   # v2, w1, w3, f2, k1, k3


@pytest.mark.parametrize("nodes", [33, 65])
def test_rotation_about_the_chord_is_exactly_neutral(nodes):
    """Clamp tangents on the chord: turning the buckled rod about it costs nothing, so the
    out-of-plane pencil has an exact zero eigenvalue when the right end is held by position, as
    in the time integrator (velocity conditions break the symmetry at O(h^2))."""
    scene = scene_from_dict({"prestress": {"end_to_end": 0.5}, "loads": {"follower_density": 6.0},
                             "drag": {"law": "stokes"}})
    y = static_state(scene, nodes).state_vector()
    lam = discrete_spectrum(scene, y, OUT_OF_PLANE)
    lam = lam[np.abs(lam) < 1e3]
    assert np.min(np.abs(lam)) < 1e-9 * np.sort(np.abs(lam))[1]
    assert np.max(lam.real) < 1e-9
    broken = discrete_spectrum(scene, y, OUT_OF_PLANE, held="velocity")
    assert np.max(broken[np.abs(broken) < 1e3].real) > 1e-3       # the O(h^2) artefact
