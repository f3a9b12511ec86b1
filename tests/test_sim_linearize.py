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


def test_discrete_modes_are_eigenvectors_of_the_pencil_and_the_neutral_mode_a_rotation():
    from rodstab.sim.linearize import discrete_modes, discrete_pencil
    scene = scene_from_dict({"prestress": {"end_to_end": 0.5}, "loads": {"follower_density": 6.0},
                             "drag": {"law": "stokes"}})
    nodes = 33
    st = static_state(scene, nodes)
    y = st.state_vector()
    lam, modes = discrete_modes(scene, y, OUT_OF_PLANE)
    # the same eigenvalues with and without vectors below 1e3 1/s (above the resolved band);
    # the shifted standard problem loses relative accuracy as |lambda| grows (4e-9 at 7e3,
    # and the pencil's near-infinite eigenvalues, 1e7 and beyond, are rounding)
    low = np.abs(lam) < 1e3
    alone = discrete_spectrum(scene, y, OUT_OF_PLANE)
    np.testing.assert_allclose(np.sort_complex(lam[low]),
                               np.sort_complex(alone[np.abs(alone) < 1e3]), rtol=1e-10,
                               atol=1e-10)
    lam, modes = lam[low], modes[low]
    A, B = discrete_pencil(scene, y, OUT_OF_PLANE)
    V = modes.reshape(lam.size, -1).T
    res = np.linalg.norm(A @ V - (B @ V) * lam, axis=0) / (np.linalg.norm(A, 1) + np.abs(lam)
                                                           * np.linalg.norm(B, 1))
    assert res.max() < 1e-12
    # the zero mode is the turn about the chord, seen in body-frame unknowns: the material
    # frame turned by a constant angle phi about the tangent, delta f2 = phi f1 and
    # delta kappa1 = -phi kappa2 of the base state, no velocity (measured: 4e-12 off)
    k = int(np.argmin(np.abs(lam)))
    assert abs(lam[k]) < 1e-9
    m = np.real(modes[k])
    f2, k1 = m[:, 3], m[:, 4]
    f1, kappa2 = st.f[:, 0], st.kappa[:, 1]
    phi = f2 @ f1 / (f1 @ f1)
    assert np.linalg.norm(f2 - phi * f1) < 1e-9 * np.linalg.norm(f2)
    assert np.linalg.norm(k1 + phi * kappa2) < 1e-9 * np.linalg.norm(k1)
    assert np.max(np.abs(m[:, :3])) < 1e-9         # v2, w1, w3
