"""The simulator, perturbed out of plane, against the out-of-plane eigenvalues (slow)."""
import numpy as np
import pytest

from rodstab.scene import load_scene
from rodstab.sim import RecordSpec, simulate, static_state
from rodstab.sim.linearize import discrete_spectrum
from rodstab.stability import outofplane as oop

OUT_OF_PLANE = np.array([1, 3, 5, 7, 9, 11])
NODES = 65


def scene(F):
    return load_scene("rodstab/scenes/prestressed_stokes.toml").with_values(
        **{"prestress.end_to_end": 0.5, "loads.follower_density": F,
           "perturbation.plane": "out", "perturbation.amplitude": 1e-5})


def simulated_rate(sc, t_end, t_from):
    tr = simulate(sc, t_end=t_end, dt=0.005, nodes=NODES, planar=False,
                  record=RecordSpec(every=4, shear_midspan=False, closure=False,
                                    out_of_plane=True))
    w = tr.t >= t_from
    return np.polyfit(tr.t[w], np.log(tr.records["out_of_plane"][w]), 1)[0]


def discrete_rate(sc):
    lam = discrete_spectrum(sc, static_state(sc, NODES).state_vector(), OUT_OF_PLANE)
    return np.max(lam.real[np.abs(lam) < 50])


@pytest.mark.slow
def test_growth_above_the_drift_point_matches_the_eigenvalue():
    # F = 8 N/m > F_drift = 7.199 N/m at L_ee/L = 0.5: one real growing out-of-plane mode
    sc = scene(8.0)
    rate = simulated_rate(sc, 8.0, 4.0)
    assert rate == pytest.approx(discrete_rate(sc), rel=1e-2)
    # and, within the box scheme's O(h^2) error at 65 nodes (7 %), the spectral eigenvalue
    lam = oop.spectrum(sc, N=40).least_stable()[0].real
    assert rate == pytest.approx(lam, rel=0.08)


@pytest.mark.slow
def test_below_the_drift_point_the_neutral_rotation_is_kept():
    # F = 6 N/m < F_drift: the out-of-plane oscillations decay at -zeta/2m = -1.1887 1/s (all
    # modes: the drag is mass-proportional) and what is left is the neutral rotation about the
    # chord, eigenvalue 0: the simulated out-of-plane excursion stays constant
    sc = scene(6.0)
    rate = simulated_rate(sc, 30.0, 10.0)
    assert abs(rate) < 1e-6
    spec = oop.spectrum(sc, N=40)
    assert spec.neutral_eigenvalues.size == 1
    slow = spec.trusted_eigenvalues[np.abs(spec.trusted_eigenvalues) < 60]  # bending modes
    assert np.max(slow.real) == pytest.approx(-1.18866, abs=1e-4)
