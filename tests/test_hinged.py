"""The hinged end (a revolute joint about the normal to the rod's plane) in every solver.

References: the closed-form frequencies of the uniform beam (a hinge is a pin for motion in the
plane and a clamp out of it), the simulator's discrete pencil against the spectral module (two
discretisations and two implementations of the hinge), and a 3D time run against the pencil.
"""
import numpy as np
import pytest
from scipy.optimize import brentq

from rodstab import reference
from rodstab.scene import scene_from_dict
from rodstab.sim import RecordSpec, simulate
from rodstab.sim.linearize import TRANSVERSE_IN_PLANE, discrete_spectrum
from rodstab.sim.static import static_state
from rodstab.studies.common import paper_scene

#: transverse out-of-plane unknowns (v2, w1, f2, k1): they decouple from the rest about a
#: straight unloaded rod, as TRANSVERSE_IN_PLANE does in the plane
TRANSVERSE_OUT_OF_PLANE = np.array([1, 3, 7, 9])
#: every out-of-plane unknown (v2, w1, w3, f2, k1, k3)
OUT_OF_PLANE = np.array([1, 3, 5, 7, 9, 11])


def _frequencies(scene, comps, nodes, count):
    """The lowest angular frequencies of the unloaded straight rod's discrete pencil."""
    lam = discrete_spectrum(scene, np.zeros((nodes, 12)), comps)
    return np.sort(lam.imag[lam.imag > 1e-6])[:count]


def test_a_hinged_free_rod_vibrates_as_a_pin_in_plane_and_as_a_clamp_out_of_it():
    """Unit hinged-free rod: in the plane the pinned-free beam (beta L = 3.9266, 7.0686 after
    the rigid turn about the hinge), out of it the cantilever (1.8751, 4.6941).  The box
    scheme's O(h^2) error (5e-4 at 129 nodes) is removed by Richardson over 65 and 129 nodes."""
    sc = scene_from_dict({"rod": {"length": 1.0, "mass_per_length": 1.0,
                                  "bending_stiffness": 1.0, "diameter": 1e-3},
                          "ends": {"left": "hinged", "right": "free"}})

    def extrapolated(comps):
        coarse, fine = (_frequencies(sc, comps, n, 2) for n in (65, 129))
        return fine + (fine - coarse) / 3

    inplane = extrapolated(TRANSVERSE_IN_PLANE)
    outplane = extrapolated(TRANSVERSE_OUT_OF_PLANE)
    pin = [float(b) ** 2 for b in reference.beam_roots("pinned-free", 2)]
    clamp = [float(b) ** 2 for b in reference.beam_roots("clamped-free", 2)]
    assert inplane == pytest.approx(pin, rel=2e-5)
    assert outplane == pytest.approx(clamp, rel=2e-5)


def _discrete_divergence(e, nodes):
    """Load (N/m) where the simulator's out-of-plane pencil of the clamped-hinged rod has a real
    eigenvalue crossing zero."""
    def growth(F):
        sc = paper_scene(e, F).with_values(**{"ends.right": "hinged"})
        lam = discrete_spectrum(sc, static_state(sc, nodes).state_vector(), OUT_OF_PLANE)
        return float(np.max(lam.real[np.abs(lam) < 50]))
    return brentq(growth, 7.0, 7.8, xtol=1e-7)


def test_clamped_hinged_rod_diverges_out_of_its_plane_where_both_solvers_say():
    """At L_ee/L = 0.9 a hinge at s = L, unlike a ball joint, makes the planar rod diverge out of
    its plane before the in-plane fold (spectral: 7.3986 against the fold's 8.1350 N/m).  The
    simulator's pencil at 65 and 129 nodes (7.41707, 7.40324), Richardson-extrapolated (box
    scheme O(h^2)) to 7.398636, meets the spectral value to 7e-7 (asserted 1e-5)."""
    from rodstab.stability.outofplane import critical_load_3d
    cp = critical_load_3d(paper_scene(0.9, 0.0).with_values(**{"ends.right": "hinged"}), N=40)
    assert cp.family == "out-of-plane" and cp.kind == "divergence"
    assert cp.other["family"] == "in-plane" and cp.other["value"] > cp.value
    coarse, fine = _discrete_divergence(0.9, 65), _discrete_divergence(0.9, 129)
    extrapolated = fine + (fine - coarse) / 3
    assert extrapolated == pytest.approx(cp.value, rel=1e-5)
    # the ball joint has no such crossing there: its planar branch folds first
    pinned = critical_load_3d(paper_scene(0.9, 0.0).with_values(**{"ends.right": "pinned"}),
                              N=40)
    assert pinned.family == "in-plane" and pinned.kind == "fold"


def test_a_3d_run_leaves_the_plane_at_the_rate_of_the_hinged_pencil():
    """The time integrator's hinge (the end's axis a2 kept on e2 by the geometric closure) past
    the divergence: the out-of-plane excursion grows at the discrete pencil's real eigenvalue."""
    F, nodes = 8.0, 65
    sc = paper_scene(0.9, F).with_values(**{"ends.right": "hinged", "perturbation.plane": "out",
                                            "perturbation.amplitude": 1e-6})
    lam = discrete_spectrum(sc, static_state(sc, nodes).state_vector(), OUT_OF_PLANE)
    rate = float(np.max(lam.real[np.abs(lam) < 50]))
    tr = simulate(sc, t_end=12.0, dt=0.005, nodes=nodes, planar=False,
                  record=RecordSpec(every=4, shear_midspan=False, out_of_plane=True))
    t, x = tr.t, tr.records["out_of_plane"]
    w = t >= 6.0
    measured = np.polyfit(t[w], np.log(x[w]), 1)[0]
    assert measured == pytest.approx(rate, rel=1e-2)


@pytest.mark.parametrize("pin", ["pinned", "hinged"])
def test_follower_load_pointing_to_the_pin_leaves_both_families_stable(pin):
    """PRE 2021: reversing the follower load of the clamped-pinned rod quenches its instability.
    Pinned (or hinged) at s = 0 and clamped at s = L, the load (toward s = 0) points to the pin.
    Both families' spectral searches (N = 40) find no loss up to 500 EI/L^3 (28.5 N/m, 3.5 x the
    forward rod's fold at 8.135 N/m), and a 3D run from a small 3D disturbance at 1.3 x that fold
    comes to rest (32 nodes, 20 s): the two solvers agree."""
    from rodstab.stability.bifurcation import NoInstability
    from rodstab.stability.outofplane import critical_load_3d
    from rodstab.studies.regimes3d import run_case
    sc = paper_scene(0.9, 0.0).with_values(**{"ends.left": pin, "ends.right": "clamped"})
    with pytest.raises(NoInstability, match="in-plane family: stable.*out-of-plane family: "
                                            "stable"):
        critical_load_3d(sc, N=40, load_max=500.0)
    run = run_case(0.9, 10.58, {"nodes": 32, "dt": 0.01, "t_end": 20.0}, 1e-2, "clamped", pin)
    assert run["regime"] == "rest" and run["out_of_plane_max"] < 1e-6 * sc.rod.length
