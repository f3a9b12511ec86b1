"""Out-of-plane (bend-twist) stability: closed forms, an independent shooting reference, the
neutral rotation about the chord, the drift point, and the simulator's own Jacobian."""
import math

import mpmath
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from rodstab.errors import SceneError
from rodstab.reference import beam_roots, leipholz_critical_load, torsion_frequencies
from rodstab.scene import load_scene, scene_from_dict
from rodstab.sim import static_state
from rodstab.sim.linearize import discrete_spectrum
from rodstab.stability import critical_load, outofplane as oop
from rodstab.stability.base_state import equilibrium
from rodstab.stability.eigen import eigenvalues
from rodstab.stability.linear import operators as inplane_operators
from regression_values import DRIFT_AT_HALF

OUT_OF_PLANE = np.array([1, 3, 5, 7, 9, 11])  # v2, w1, w3, f2, k1, k3


def paper_scene(**values):
    return load_scene("rodstab/scenes/prestressed_stokes.toml").with_values(**values)


def positive_frequencies(ops, count):
    lam, _ = eigenvalues(ops, vectors=False)
    w = np.sort(lam.imag[lam.imag > 1e-9])
    return w[:count]


def test_straight_rod_spectra_coincide_and_torsion_closed_form():
    # clamped-clamped, straight, unloaded, undamped: out-of-plane = in-plane bending + torsion
    sc = paper_scene(**{"prestress.end_to_end": 1.0, "loads.follower_density": 0.0,
                        "drag.law": "none"})
    base = equilibrium(sc, N=40)
    w_out = positive_frequencies(oop.operators(sc, base), 40)
    w_in = positive_frequencies(inplane_operators(sc, base), 5)
    rod, L = sc.rod, sc.rod.length
    torsion = [k / L * math.sqrt(rod.GJ / rod.rotary_inertia[2])
               for k in torsion_frequencies("clamped-clamped", 3)]
    for w in list(w_in) + torsion:
        assert np.min(np.abs(w_out - w)) / w < 1e-10
    # and the Euler-Bernoulli roots (the rotary inertia correction is ~1e-6 for this rod)
    eb = [(b / L) ** 2 * math.sqrt(rod.EI2 / rod.mass_per_length)
          for b in beam_roots("clamped-clamped", 3)]
    assert np.allclose(w_out[:3], eb, rtol=5e-6)


def test_leipholz_out_of_plane_equals_in_plane_closed_form():
    # straight clamped-free rod under a follower density: out-of-plane flutter at Leipholz's
    # load (the isotropic rod's out-of-plane bending equation is the in-plane one)
    sc = scene_from_dict({"rod": {"length": 1.0, "bending_stiffness": 1.0,
                                  "mass_per_length": 1.0, "diameter": 1e-3},
                          "ends": {"right": "free"}, "loads": {"follower_density": 1.0}})
    cp = oop.critical_load_out_of_plane(sc, N=24, N_refine=32, step=4.0)
    assert cp.kind == "flutter"
    # the Euler-Bernoulli reference has no rotary inertia (m d^2/16 here: a 5e-7 shift)
    assert cp.value == pytest.approx(leipholz_critical_load()[0], rel=1e-6)
    inplane = critical_load(sc, N=24, N_refine=32, step=4.0)
    assert cp.value == pytest.approx(inplane.value, rel=1e-10)


def test_neutral_mode_is_exact_and_deflation_removes_only_it():
    sc = paper_scene(**{"prestress.end_to_end": 0.7, "loads.follower_density": 5.0})
    base = equilibrium(sc, N=32)
    ops = oop.operators(sc, base)
    x0 = oop.neutral_mode(sc, base)
    assert np.linalg.norm(ops.K @ x0) / np.linalg.norm(ops.K) < 1e-9
    lam, _ = eigenvalues(ops, vectors=False)
    dops, defl = oop.deflate(ops, x0, int(np.argmax(np.abs(x0[:33]))))
    lam_d, _ = eigenvalues(dops, vectors=False)
    small = lam[np.abs(lam) < 60]
    small_d = lam_d[np.abs(lam_d) < 60]
    # one eigenvalue fewer (the exact zero), all others unchanged
    assert small.size == small_d.size + 1
    assert np.min(np.abs(small)) < 1e-6
    rest = np.delete(small, np.argmin(np.abs(small)))
    assert all(np.min(np.abs(small_d - z)) < 1e-7 * max(1.0, abs(z)) for z in rest)
    # no symmetry for an anisotropic section
    aniso = sc.with_values(**{"rod.I2": 5.0e-10})
    assert oop.neutral_mode(aniso, equilibrium(aniso, N=32)) is None


def _shooting_minor(k, g):
    """Independent reference: the load-free clamped-clamped elastica (elliptic closed form for
    the load P = 16 K^2 and the end curvature 8 k K) integrated with the out-of-plane static
    equations by DOP853.  The neutral rotation starts with M1(0) only, so the two other clamped
    starts (M3(0), N2(0)) span the rest; a second static mode exists where the 2x2 minor of
    (u2(1), phi3(1)) vanishes."""
    K = float(mpmath.ellipk(k * k))
    P, k0 = 16 * K * K, 8 * k * K

    def rhs(s, y):
        th, ka = y[0], y[1]
        f1, f3 = P * math.sin(th), -P * math.cos(th)
        out = [ka, -P * math.sin(th)]
        for j in range(2):
            u2, p1, p3, M1, M3, N2 = y[2 + 6 * j:8 + 6 * j]
            out += [-p1, M1, (M3 - (1 - g) * ka * p1) / g, -ka * M3 + N2 + f3 * p1,
                    ka * M1 - f1 * p1, 0.0]
        return out

    y0 = [0.0, k0] + [0, 0, 0, 0, 1.0, 0] + [0, 0, 0, 0, 0, 1.0]
    y = solve_ivp(rhs, (0, 1), y0, method="DOP853", rtol=1e-12, atol=1e-13).y[:, -1]
    return y[2] * y[10] - y[8] * y[4]


def _shooting_critical(g, k_lo, k_hi):
    k = brentq(lambda k: _shooting_minor(k, g), k_lo, k_hi, xtol=1e-14)
    m = k * k
    return float(2 * mpmath.ellipe(m) / mpmath.ellipk(m) - 1)


def test_load_free_out_of_plane_limit_against_shooting():
    sc = paper_scene(**{"loads.follower_density": 0.0})
    res = oop.load_free_stability(sc, ratios=(0.5, 1.0), N=32, e_min=0.25, e_step=0.08)
    ref_half = _shooting_critical(0.5, 0.6, 0.75)
    ref_one = _shooting_critical(1.0, 0.7, 0.85)
    assert res.end_to_end_critical[0] == pytest.approx(ref_half, abs=1e-8)
    assert res.end_to_end_critical[1] == pytest.approx(ref_one, abs=1e-8)
    # GJ = EI: the limit is L_ee/L = 1/3 (both methods, to 1e-8)
    assert ref_one == pytest.approx(1.0 / 3.0, abs=1e-10)
    assert np.all(res.error_estimate < 1e-7)


def test_load_free_needs_held_ends():
    sc = scene_from_dict({"ends": {"right": "free"}})
    with pytest.raises(SceneError, match="ends"):
        oop.load_free_stability(sc, ratios=(1.0,))


def test_drift_point_of_the_paper_rod_at_half_end_to_end():
    sc = paper_scene(**{"prestress.end_to_end": 0.5})
    cp = oop.critical_load_out_of_plane(sc, N=40)
    assert cp.kind == "drift" and cp.frequency == 0.0
    assert cp.error_estimate < 1e-5
    # the defining system at the located load: K y = -C x0 is solvable (Jordan chain), i.e.
    # the deflated stiffness is singular while K itself keeps a one-dimensional kernel
    st = equilibrium(sc.with_values(**{"loads.follower_density": cp.value}), N=56)
    ops = oop.operators(sc, st)
    x0 = oop.neutral_mode(sc, st)
    y = np.linalg.lstsq(ops.K, -ops.C @ x0, rcond=None)[0]
    assert np.linalg.norm(ops.K @ y + ops.C @ x0) < 1e-6 * np.linalg.norm(ops.C @ x0)
    assert cp.value == pytest.approx(DRIFT_AT_HALF, abs=2e-6)


def test_drift_within_half_a_thousandth_of_the_fold_is_found():
    # at L_ee/L = 0.75 the drift lies 5e-3 N/m (4e-4 of the load) below the in-plane fold, closer
    # than the sweep's natural-parameter Newton reaches; the near-fold stretch finds it, and
    # direct eigenvalues on states continued by arclength change sign across it
    from rodstab.studies.regimes3d import branch_growth
    cp = oop.critical_load_3d(paper_scene(**{"prestress.end_to_end": 0.75}), N=40)
    assert cp.family == "out-of-plane" and cp.kind == "drift"
    fold = cp.other["value"]
    assert cp.other["kind"] == "fold" and 3e-4 < 1 - cp.value / fold < 6e-4
    below, above = branch_growth(0.75, [11.0, cp.value * (1 - 5e-5), cp.value * (1 + 5e-5)],
                                 40)[1:]
    assert below < 0 < above


def test_simulator_jacobian_converges_to_spectral_out_of_plane_eigenvalues():
    # past the drift point: one real growing out-of-plane eigenvalue; the box scheme's O(h^2)
    # error is removed by Richardson extrapolation from 65 and 129 nodes
    sc = paper_scene(**{"prestress.end_to_end": 0.5, "loads.follower_density": 8.0})
    lam_spec = oop.spectrum(sc, N=40).least_stable()[0]
    rates = []
    for nodes in (65, 129):
        lam = discrete_spectrum(sc, static_state(sc, nodes).state_vector(), OUT_OF_PLANE)
        rates.append(np.max(lam.real[np.abs(lam) < 50]))
    extrapolated = rates[1] + (rates[1] - rates[0]) / 3.0
    assert abs(lam_spec.imag) < 1e-9
    assert extrapolated == pytest.approx(lam_spec.real, rel=1e-3)
    assert abs(rates[1] - lam_spec.real) < abs(rates[0] - lam_spec.real) / 3.5


def test_straight_isotropic_cantilever_loses_both_families_at_once():
    """Beck's column of the Table 1 rod: out of the plane is the same flutter as in the plane."""
    from rodstab.scene import scene_from_dict
    from rodstab.stability.outofplane import critical_load_3d
    scene = scene_from_dict({"ends": {"left": "clamped", "right": "free"},
                             "loads": {"tip_follower": 1.0}})
    cp = critical_load_3d(scene)
    assert cp.kind == "flutter"
    assert cp.other["value"] == pytest.approx(cp.value, rel=1e-9)
    assert cp.other["frequency"] == pytest.approx(cp.frequency, rel=1e-9)
