"""The spectral module against the simulator (rodstab.sim), both ways (issue 3, items 5 and 6).

* Base state: the Chebyshev equilibrium of the pre-buckled clamped-clamped rod against the
  simulator's `static_state`, Richardson-extrapolated from 1025 and 2049 nodes (its box scheme is
  second order in h, so X_R = (4 X_h/2 - X_h) / 3 removes the h^2 term; every node of the 1025
  grid is a node of the 2049 grid), and both against the closed-form elastica.
* Spectrum: the eigenvalues of the simulator's own discrete Jacobian at its static state converge
  to the spectral ones as O(h^2).
"""
import mpmath as mp
import numpy as np
import pytest

from rodstab import reference as ref
from rodstab.scene import scene_from_dict
from rodstab.sim import static_state
from rodstab.sim.discrete import PLANAR
from rodstab.sim.linearize import discrete_spectrum
from rodstab.stability import base_state as bs
from rodstab.stability import cheb, eigen

E2E = 0.9


def _scene(F=0.0, drag="none"):
    return scene_from_dict({"prestress": {"end_to_end": E2E}, "loads": {"follower_density": F},
                            "drag": {"law": drag}})


def _richardson(sc):
    """Simulator static state extrapolated to h -> 0 on the 1025-node grid."""
    coarse, fine = static_state(sc, nodes=1025), static_state(sc, nodes=2049)
    ext = {k: (4 * getattr(fine, k)[::2] - getattr(coarse, k)) / 3 for k in ("x", "z", "theta")}
    ext["compression"] = (4 * fine.compression - coarse.compression) / 3
    return coarse, fine, ext


def _spectral_on(st, s):
    """Spectral base-state fields interpolated to arc lengths s (barycentric, exact order)."""
    P = cheb.interp_matrix(st.N, st.s[-1], s)
    return {"x": P @ st.x, "z": P @ st.z, "theta": P @ st.theta}


def _elastica_x(s, L, e):
    """Transverse deflection w(s) = (2 k / lam)(1 - cn(lam s | k^2)), lam = 4 K(k) / L."""
    k = mp.mpf(ref.elastica_clamped_clamped(e, as_mpf=True)["k"])
    lam = 4 * mp.ellipk(k * k) / L
    return np.array([float(2 * k / lam * (1 - mp.ellipfun("cn", lam * si, m=k * k))) for si in s])


def test_base_state_matches_simulator_and_elastica_unloaded():
    sc = _scene()
    L, EI = sc.rod.length, sc.rod.EI2
    coarse, fine, ext = _richardson(sc)
    st = bs.equilibrium(sc, N=40)
    el = ref.elastica_clamped_clamped(E2E)
    P_ref = el["compression"] * EI / L ** 2
    # the raw simulator is O(h^2) off (7.6e-6 at 1025 nodes, 1.9e-6 at 2049); extrapolated it
    # agrees with the elastica to 1.2e-11 (the issue asks 1e-6)
    assert abs(coarse.compression / P_ref - 1) > 1e-6
    assert abs(ext["compression"] / P_ref - 1) < 1e-9
    assert abs(st.compression / P_ref - 1) < 1e-10
    assert abs(st.compression / ext["compression"] - 1) < 1e-9
    # shape at the 1025 simulator nodes, relative to the largest deflection (measured 7e-13)
    s = coarse.s
    spec = _spectral_on(st, s)
    sign = np.sign(spec["x"][512])
    xe = sign * _elastica_x(s[::16], L, E2E)
    delta = el["max_deflection"] * L
    assert abs(st.max_deflection / delta - 1) < 1e-10
    sim_sign = np.sign(ext["x"][512])
    assert np.max(np.abs(spec["x"][::16] - xe)) / delta < 1e-10
    assert np.max(np.abs(sim_sign * sign * ext["x"] - spec["x"])) / delta < 1e-9
    assert np.max(np.abs(ext["z"] - spec["z"])) / L < 1e-9


def test_base_state_matches_simulator_under_follower_load():
    sc = _scene(F=8.0)          # below the fold (11.18 N/m): asymmetric, loaded buckled shape
    coarse, fine, ext = _richardson(sc)
    st = bs.equilibrium(sc, N=40)
    # second order: the two raw grids differ from the extrapolation in the ratio 4
    e1, e2 = (abs(c.compression - ext["compression"]) for c in (coarse, fine))
    assert e1 / e2 == pytest.approx(4.0, rel=0.02)
    assert abs(st.compression / ext["compression"] - 1) < 1e-9      # measured 2.3e-12
    spec = _spectral_on(st, coarse.s)
    sign = np.sign(spec["x"][512]) * np.sign(ext["x"][512])
    delta = st.max_deflection
    assert np.max(np.abs(sign * ext["x"] - spec["x"])) / delta < 1e-9   # measured 5.8e-12
    assert np.max(np.abs(ext["theta"] * sign - spec["theta"])) < 1e-9
    # the simulator's max_deflection is the largest |x| at a node (no interpolation): agreement
    # to its O(h^2) resolution of the peak
    assert abs(fine.max_deflection / delta - 1) < 1e-5


def _lowest(lam, count, floor):
    lam = lam[np.isfinite(lam) & (lam.imag > 0) & (np.abs(lam) > floor)]
    return lam[np.argsort(lam.imag)][:count]


def test_discrete_jacobian_spectrum_converges_to_spectral_as_h_squared():
    sc = _scene(F=5.0, drag="stokes")
    sp = eigen.spectrum(sc, N=40)
    rate = sp.rate
    ref_lam = _lowest(sp.trusted_eigenvalues, 4, 1e-6 * rate)
    errs, lams = [], []
    for nodes in (33, 65, 129):
        st = static_state(sc, nodes=nodes)
        lam = discrete_spectrum(sc, st.state_vector(), PLANAR)
        # the velocity-form pencil has three exact zeros (static perturbations that move the held
        # end, which the simulator excludes by its position closure) and huge spurious values of
        # the singular mass matrix: keep the low, nonzero ones
        lam = _lowest(lam[np.abs(lam) < 1e6], 4, 1e-6 * rate)
        lams.append(lam)
        errs.append(np.abs(lam - ref_lam) / np.abs(ref_lam))
    errs = np.array(errs)
    ratios = errs[:-1] / errs[1:]
    assert np.all(np.abs(ratios - 4.0) < 0.3), ratios          # O(h^2)
    # Richardson on the last two grids removes the h^2 term: the remaining error is O(h^4)
    lam_r = (4 * lams[2] - lams[1]) / 3
    err_r = np.abs(lam_r - ref_lam) / np.abs(ref_lam)
    # measured: errs[-1] = 1.1e-3 .. 3.2e-3 (modes 1-4), err_r = 2.3e-6 .. 3.2e-5
    assert np.all(err_r < 2e-2 * errs[-1]) and np.all(err_r < 5e-5)


def _pole_fit(t, x):
    """Growth rate and frequency of a sampled exponentially growing sinusoid.

    Linear prediction x[n+2] = a1 x[n+1] + a2 x[n] by least squares (exact for a pure
    A e^{sigma t} cos(omega t + phi)); the roots z of z^2 - a1 z - a2 give lambda = log(z) / dt.
    """
    dt = t[1] - t[0]
    a1, a2 = np.linalg.lstsq(np.column_stack([x[1:-1], x[:-2]]), x[2:], rcond=None)[0]
    lam = np.log(np.roots([1.0, -a1, -a2]).astype(complex)) / dt
    return lam[np.argmax(lam.imag)]


@pytest.mark.parametrize("beta", [60.0, 95.0])
def test_simulated_perturbation_grows_at_the_least_stable_eigenvalue(beta):
    """Overdamped clamped-free filament (m = 0, Stokes, zeta_n = 1), straight under a follower
    load beta = F L^3/EI below (60) and above (95) its Hopf point 76.10.  The simulation starts at
    rest in the straight state with the curvature of the least-stable spectral mode (1e-5): v = w
    = 0 satisfies the constraint E3.  The tip deflection, after the other modes (decay rates
    >= 1546 / s) are gone, is fitted by one damped sinusoid.  Measured at 129 nodes, dt = 1e-4:
    growth rate within 0.22 % (beta 60) and 0.30 % (beta 95) - the simulator's O(h^2) error -
    and frequency within 1e-4."""
    from rodstab.sim import RecordSpec, simulate
    sc = scene_from_dict({"rod": {"length": 1.0, "mass_per_length": 0.0, "bending_stiffness": 1.0,
                                  "diameter": 0.01},
                          "ends": {"left": "clamped", "right": "free"},
                          "loads": {"follower_density": beta},
                          "drag": {"law": "stokes", "Cn": 0.2, "Ct": 0.01}})
    sp = eigen.spectrum(sc, N=32)
    lam0, k = sp.least_stable()
    assert (lam0.real > 0) == (beta > 76.10211907)
    theta = sp.modes[:sp.N + 1, k]
    theta = (theta / theta[np.argmax(np.abs(theta))]).real
    kappa = cheb.diff_matrix(sp.N, 1.0) @ theta
    nodes = 129
    s = np.linspace(0.0, 1.0, nodes)
    y0 = np.zeros((nodes, 12))
    y0[:, 8] = -beta * (1.0 - s)                      # f3 of the straight loaded state
    y0[:, 10] = 1e-5 * cheb.evaluate(kappa, 1.0, s)   # k2 of the mode
    period = 2 * np.pi / abs(lam0.imag)
    tr = simulate(sc, initial=y0, dt=1e-4, t_end=4 * period, nodes=nodes,
                  record=RecordSpec(positions_at=(1.0,), shear_midspan=False))
    keep = tr.t > 0.25 * period
    lam = _pole_fit(tr.t[keep], tr.records["positions"][keep, 0, 0])
    assert abs(lam.real / lam0.real - 1) < 1e-2
    assert abs(lam.imag / abs(lam0.imag) - 1) < 1e-3
