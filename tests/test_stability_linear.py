"""Base states, operators and critical loads of rodstab.stability against independent references.

References: ``rodstab.reference`` (mpmath determinants, series and elliptic integrals, written
separately from the solvers).  Rotary inertia is switched off where the
reference is an Euler-Bernoulli beam (rod.I1 tiny, so I_m2 = m I1 / A ~ 1e-20).
"""
import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # small dense matrices: threads only contend

import numpy as np
import pytest

from rodstab.scene import scene_from_dict
from rodstab.stability import base_state as bs
from rodstab.stability import bifurcation as bf
from rodstab.stability import eigen, linear

from rodstab import reference as ref

# rotary inertia m d^2/16 ~ 1e-17: negligible against the Euler-Bernoulli references
EB_ROD = {"length": 1.0, "mass_per_length": 1.0, "bending_stiffness": 1.0, "diameter": 1e-8}
CANTILEVER = {"left": "clamped", "right": "free"}


def _elastica(e):
    """Clamped-clamped elastica: P L^2/EI = 16 K(k)^2, L_ee/L = 2 E(k)/K(k) - 1, delta/L = k/K."""
    out = ref.elastica_clamped_clamped(e)
    return out["compression"], out["max_deflection"]


@pytest.mark.parametrize("e", [0.9, 0.5])
def test_clamped_clamped_elastica(e):
    sc = scene_from_dict({"rod": {"length": 2.0, "bending_stiffness": 3.0},
                          "prestress": {"end_to_end": e}})
    st = bs.equilibrium(sc, N=48)
    P_ref, d_ref = _elastica(e)
    L, EI = 2.0, 3.0
    assert abs(st.compression * L ** 2 / EI / P_ref - 1) < 1e-8
    assert abs(st.max_deflection / L / d_ref - 1) < 1e-8
    assert abs(st.z[-1] - e * L) < 1e-12 and abs(st.theta[-1]) < 1e-12
    assert st.residual < 1e-9


def test_jacobian_and_second_derivative_against_finite_differences():
    sc = scene_from_dict({"rod": {"length": 1.0, "bending_stiffness": 1.0}, "ends": CANTILEVER})
    d = bs.Discretization(sc, 10)
    rng = np.random.default_rng(1)
    u, v = 0.3 * rng.standard_normal(d.size), rng.standard_normal(d.size)
    args, h = (3.0, 2.0, 1.0), 1e-6
    E = np.eye(d.size)
    J_fd = np.column_stack([(d.residual(u + h * ek, *args) - d.residual(u - h * ek, *args)) / (2 * h)
                            for ek in E])
    H_fd = np.column_stack([(d.jacobian(u + h * ek, *args) @ v - d.jacobian(u - h * ek, *args) @ v)
                            / (2 * h) for ek in E])
    assert np.max(np.abs(d.jacobian(u, *args) - J_fd)) < 1e-6
    assert np.max(np.abs(d.jacobian_derivative(u, v, *args) - H_fd)) < 1e-5


@pytest.mark.parametrize("ends,support", [(("clamped", "free"), "clamped-free"),
                                          (("clamped", "clamped"), "clamped-clamped")])
def test_straight_rod_natural_frequencies(ends, support):
    sc = scene_from_dict({"rod": EB_ROD, "ends": {"left": ends[0], "right": ends[1]}})
    sp = eigen.spectrum(sc, N=32)
    lam = sp.trusted_eigenvalues
    w = np.sort(lam.imag[lam.imag > 0])[:5]
    roots = np.array([float(r) for r in ref.beam_roots(support, 5)])
    assert np.max(np.abs(w / roots ** 2 - 1)) < 1e-10
    assert np.all(np.abs(lam.real) < 1e-8 * np.abs(lam))  # undamped: neutral


def _beck():
    return ref.beck_critical_load()


def test_beck_column_flutter():
    sc = scene_from_dict({"rod": EB_ROD, "ends": CANTILEVER, "loads": {"tip_follower": 1.0}})
    cp = bf.critical_load(sc, N=24)
    p_ref, w_ref = _beck()
    assert cp.param == "tip_follower" and cp.units == "N" and cp.kind == "flutter"
    assert abs(cp.value / p_ref - 1) < 1e-9
    assert abs(cp.frequency / w_ref - 1) < 1e-9
    assert cp.error_estimate < 1e-9 * p_ref


def test_leipholz_column_flutter():
    q_ref, w_ref = ref.leipholz_critical_load()
    sc = scene_from_dict({"rod": EB_ROD, "ends": CANTILEVER, "loads": {"follower_density": 1.0}})
    cp = bf.critical_load(sc, N=24)
    assert cp.kind == "flutter" and cp.units == "N/m"
    assert abs(cp.value / q_ref - 1) < 1e-8
    assert abs(cp.frequency / w_ref - 1) < 1e-8


def test_overdamped_filament_hopf():
    """m = 0, Stokes drag with the paper's Cn = 0.1, Ct = 0.01: about the straight rod only the
    transverse coefficient zeta_n = rho_f d Cn / 2 enters (the axial motion decouples), so
    beta_cr = F L^3/EI is drag-free and the onset frequency is Omega_cr EI / (zeta_n L^4)."""
    b_ref, w_ref = ref.overdamped_follower_filament()
    sc = scene_from_dict({"rod": {"length": 1.0, "mass_per_length": 0.0, "bending_stiffness": 1.0},
                          "ends": CANTILEVER, "loads": {"follower_density": 1.0},
                          "drag": {"law": "stokes"}})
    zn, _ = linear.drag_coefficients(sc)
    assert zn == pytest.approx(0.5 * 1000.0 * 0.0096 * 0.1)
    cp = bf.critical_load(sc, N=24)
    assert cp.kind == "hopf"
    assert abs(cp.value / b_ref - 1) < 1e-9
    assert abs(cp.frequency * zn / w_ref - 1) < 1e-9


def test_beck_spectral_convergence_to_plateau():
    """The located flutter load converges geometrically in N to a plateau below 1e-10."""
    p_ref, _ = _beck()
    sc = scene_from_dict({"rod": EB_ROD, "ends": CANTILEVER, "loads": {"tip_follower": 1.0}})
    errs = []
    # below N = 12 the two-resolution trust test (N, 1.5 N) does not hold the lowest modes
    for N in (12, 14, 16, 20, 24):
        cp = bf.critical_load(sc, N=N, N_refine=N)  # no refinement: the value at N itself
        errs.append(abs(cp.value / p_ref - 1))
    assert errs[0] > 1e-9  # a visibly unconverged start (measured 2.3e-8) ...
    assert errs[2] < 1e-3 * errs[0]  # ... geometric decay (1.3e-12 at N = 16) ...
    assert max(errs[-2:]) < 1e-12  # ... to the rounding plateau (~3e-14)


def test_table1_fold_is_resolved():
    """Table 1 rod, clamped-clamped, L_ee/L = 0.9, Stokes drag: the static branch has a limit
    point in follower_density before any Hopf; check it is a zero eigenvalue with dp/ds = 0."""
    sc = scene_from_dict({"prestress": {"end_to_end": 0.9}, "drag": {"law": "stokes"}})
    cp = bf.critical_load(sc, N=32)
    assert cp.kind == "fold" and cp.frequency == 0.0 and cp.units == "N/m"
    assert cp.error_estimate < 1e-6 * cp.value
    scale = bs.load_scale(sc, "follower_density")
    below = bs.equilibrium(sc.with_values(**{"loads.follower_density": cp.value * (1 - 1e-4)}), N=32)
    with pytest.raises(Exception):
        bs.solve_at(sc, {"follower_density": cp.value * (1 + 1e-3)}, below)
    lam = eigen.spectrum(sc, below).eigenvalues
    # the soft real eigenvalue ~ sqrt(distance to the fold) -> tiny here
    assert np.min(np.abs(lam)) < 0.05 * np.sort(np.abs(lam))[2]
    assert cp.dimensionless == pytest.approx(cp.value / scale)
