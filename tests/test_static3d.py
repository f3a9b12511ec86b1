"""3D rest states of the discrete rod (`rodstab.sim.static3d`).

References: the spectral module's load-free out-of-plane limit (an independent discretisation),
the pitchfork's square-root law, the planar clamped-clamped state (a hinge is a clamp out of the
rod's plane), the simulator's pencil about the 3D state, and a 3D time run that settles there.
"""
import numpy as np
import pytest
from scipy.optimize import brentq

from rodstab.sim import RecordSpec, simulate
from rodstab.sim.linearize import discrete_spectrum
from rodstab.sim.static import static_state
from rodstab.sim.static3d import out_of_plane_growth, spatial_rest_state
from rodstab.studies.common import paper_scene

NODES = 33


def _limit(nodes):
    """L_ee/L below which the unloaded planar clamped-clamped rod has a growing real out-of-plane
    mode (the simulator's pencil)."""
    def growth(e):
        sc = paper_scene(e, 0.0)
        return out_of_plane_growth(sc, static_state(sc, nodes).state_vector())[0]
    return brentq(growth, 0.38, 0.45, xtol=1e-10)


def _stable(scene, state):
    """Largest real part (1/s) of the resolved non-neutral eigenvalues of the full 3D pencil.

    Resolved: below the frequency of the bending mode of N/4 half-waves,
    (pi N / 4L)^2 sqrt(EI/m).  Above it the box scheme's pencil has grid modes (undamped torsion
    and axial waves at 10^3 to 10^6 rad/s) whose real parts come out slightly positive, growing
    with the grid (0.078 at 1.2e3 rad/s on 33 nodes, 379 at 6.8e5 rad/s on 65, at L_ee/L 0.38):
    an artefact of the discretisation, which the time integrator's dissipation removes."""
    rod = scene.rod
    N = state.shape[0] - 1
    resolved = (np.pi * N / (4 * rod.length)) ** 2 * np.sqrt(rod.EI2 / rod.mass_per_length)
    lam = discrete_spectrum(scene, state, np.arange(12))
    lam = lam[(np.abs(lam) < resolved) & (np.abs(lam) > 1e-9)]     # and not the neutral turn
    return float(np.max(lam.real))


def test_unloaded_clamped_rod_below_the_out_of_plane_limit_rests_twisted_out_of_its_plane():
    """GJ/EI = 0.8: the planar buckled rod is stable in 3D only above L_ee/L = 0.410 (spectral,
    0.4103912 at Chebyshev N = 40); the pencil's limit at 33 and 65 nodes (0.4100353,
    0.4103050), Richardson-extrapolated to 0.4103949, meets it to 4e-6 (asserted 2e-5).  Just
    below, the non-planar rest state grows as the square root of the distance (a supercritical
    pitchfork: non-planarity^2 at twice the distance is 1.984 times as large, asserted to 5 %)
    and is stable (every resolved non-neutral eigenvalue of its full 3D pencil in the left
    half-plane)."""
    from rodstab.stability.outofplane import load_free_stability
    e_33, e_65 = _limit(33), _limit(65)
    extrapolated = e_65 + (e_65 - e_33) / 3
    spectral = float(load_free_stability(paper_scene(0.5, 0.0), ratios=(0.8,)).end_to_end_critical[0])
    assert extrapolated == pytest.approx(spectral, abs=2e-5)
    sizes = []
    for d in (0.004, 0.008):
        sc = paper_scene(e_33 - d, 0.0)
        rest = spatial_rest_state(sc, NODES)
        assert not rest.planar and rest.growth > 0
        assert _stable(sc, rest.state) < 0
        sizes.append(rest.non_planarity)
    assert sizes[1] ** 2 / sizes[0] ** 2 == pytest.approx(2.0, rel=0.05)


def test_a_hinged_rod_past_its_divergence_rests_buckled_in_the_perpendicular_plane():
    """At L_ee/L = 0.9 and 7.8 N/m the planar clamped-hinged rod diverges out of its plane
    (`test_hinged`); the branch from that pitchfork ends on the rod buckled in the plane through
    the hinge axis, where the hinge holds the end's turn: the clamped-clamped planar state turned
    by 90 degrees about the chord, node for node."""
    F = 7.8
    sc = paper_scene(0.9, F).with_values(**{"ends.right": "hinged"})
    rest = spatial_rest_state(sc, NODES)
    assert rest.planar and rest.plane_angle == pytest.approx(90.0, abs=1e-6)
    clamped = static_state(paper_scene(0.9, F), NODES)
    side = np.sign(rest.positions[NODES // 2, 1]) * np.sign(clamped.x[NODES // 2])
    assert np.max(np.abs(rest.positions[:, 1] - side * clamped.x)) < 1e-9 * sc.rod.length
    assert np.max(np.abs(rest.positions[:, 2] - clamped.z)) < 1e-9 * sc.rod.length
    assert _stable(sc, rest.state) < 0


def test_a_3d_run_from_the_planar_state_settles_on_the_3d_rest_state():
    """L_ee/L = 0.38, no load, Stokes drag: a 3D run from the disturbed planar state ends at the
    non-planar rest state, up to the free turn about the chord (compared by each node's
    distance from the chord and its height)."""
    sc = paper_scene(0.38, 0.0).with_values(**{"perturbation.plane": "both"})
    rest = spatial_rest_state(sc, NODES)
    tr = simulate(sc, t_end=40.0, dt=0.01, nodes=NODES, planar=False,
                  record=RecordSpec(every=50, shapes_at=(40.0,)))
    shape = tr.records["shapes"][-1]
    L = sc.rod.length
    assert np.max(np.abs(np.hypot(shape[:, 0], shape[:, 1])
                         - np.hypot(rest.positions[:, 0], rest.positions[:, 1]))) < 1e-4 * L
    assert np.max(np.abs(shape[:, 2] - rest.positions[:, 2])) < 1e-4 * L
