"""The simulator, perturbed out of plane, against the out-of-plane eigenvalues.

Paper rod (Table 1, Stokes), clamped-clamped at L_ee/L = 0.5, whose out-of-plane drift point is
F = 7.199 N/m.  Below it (F = 6 N/m) the mode that turns into the drift is a damped swing about
the chord, lambda = -1.1887 +- 1.856i 1/s; above it (F = 8 N/m) it is a real growing mode,
lambda = +1.1010 1/s (Chebyshev N = 40).  Three checks:

* the simulator's own discrete eigenvalues (`discrete_spectrum`, out-of-plane subset) converge
  to the spectral ones as O(h^2) over 33 / 65 / 129 nodes;
* started from the discrete eigenvector of that mode (a clean initial state: it excites neither
  the neutral rotation about the chord nor any other mode at linear order), the simulated
  mid-span R2 decays / grows at that discrete eigenvalue within 1% (Prony fit of the samples,
  no eigenvalue used in the fit);
* the scene's generic out-of-plane disturbance (slow tests, below).
"""
import numpy as np
import pytest

from rodstab.scene import load_scene
from rodstab.sim import RecordSpec, simulate, static_state
from rodstab.sim.linearize import discrete_modes, discrete_spectrum
from rodstab.stability import outofplane as oop

OUT_OF_PLANE = np.array([1, 3, 5, 7, 9, 11])   # v2, w1, w3, f2, k1, k3
NODES = 65


#: out-of-plane drift loads (N/m, Chebyshev N = 56) at L_ee/L = 0.5, right end clamped / pinned
DRIFT = {"clamped": 7.199, "pinned": 6.4219}


def scene(F, right="clamped"):
    return load_scene("rodstab/scenes/prestressed_stokes.toml").with_values(
        **{"prestress.end_to_end": 0.5, "loads.follower_density": F, "ends.right": right,
           "perturbation.plane": "out", "perturbation.amplitude": 1e-5})


def target(lam, F, right="clamped"):
    """Index of the mode that becomes the drift: the slow complex pair (upper half) below the
    drift point, the growing real eigenvalue above it."""
    slow = np.isfinite(lam) & (np.abs(lam) < 10) & (np.abs(lam) > 1e-6)
    if F < DRIFT[right]:
        cand = np.where(slow & (lam.imag > 0.5))[0]
    else:
        cand = np.where(slow & (lam.real > 0))[0]
    assert cand.size == 1
    return int(cand[0])


def spectral_target(F, right="clamped"):
    lam = oop.spectrum(scene(F, right), N=40).trusted_eigenvalues
    return lam[target(lam, F, right)]


def discrete_mode(F, nodes, right="clamped"):
    sc = scene(F, right)
    y = static_state(sc, nodes).state_vector()
    lam, modes = discrete_modes(sc, y, OUT_OF_PLANE)
    i = target(lam, F, right)
    return sc, y, lam[i], np.real(modes[i])


def prony(t, x):
    """The two exponents of a uniformly sampled x = Re(c e^{lambda t}) (order-2 linear
    prediction by least squares)."""
    c = np.linalg.lstsq(np.stack([x[1:-1], x[:-2]], 1), x[2:], rcond=None)[0]
    z = np.roots([1.0, -c[0], -c[1]]).astype(complex)
    return np.log(z) / (t[1] - t[0])


def simulated_mode(F, nodes, t_end, dt=0.005, right="clamped"):
    sc, y, lam, dy = discrete_mode(F, nodes, right)
    y0 = y.copy()
    # small: curvature change 1e-6 1/m, mid-span R2 ~ 2e-6 m (L = 8 m)
    y0[:, OUT_OF_PLANE] += 1e-6 / np.max(np.abs(dy[:, 4:6])) * dy
    L = sc.rod.length
    tr = simulate(sc, t_end=t_end, dt=dt, nodes=nodes, planar=False, initial=y0,
                  record=RecordSpec(every=2, shear_midspan=False, closure=False,
                                    positions_at=(0.5 * L,)))
    return tr.t, tr.records["positions"][:, 0, 1], lam


@pytest.mark.parametrize("F", [6.0, 8.0])
def test_discrete_eigenvalue_converges_to_spectral_as_h2(F):
    ref = spectral_target(F)
    # the reference itself is converged far below the discrete errors
    lam56 = oop.spectrum(scene(F), N=56).trusted_eigenvalues
    assert abs(lam56[target(lam56, F)] - ref) < 1e-6   # measured 1.1e-7 (F = 8)
    err = [abs(discrete_mode(F, n)[2] - ref) for n in (33, 65, 129)]
    # h halves: the error falls by 4 (measured 3.86, 3.96 at F = 6; 4.17, 4.04 at F = 8)
    assert err[0] / err[1] == pytest.approx(4.0, rel=0.1)
    assert err[1] / err[2] == pytest.approx(4.0, rel=0.1)
    assert err[2] < 0.02 * abs(ref)


def test_decay_below_the_drift_point_matches_the_discrete_eigenvalue():
    t, x, lam = simulated_mode(6.0, NODES, 5.0)
    fit = prony(t, x)
    fit = fit[np.argmax(fit.imag)]
    # measured -1.18855 + 1.90687i against -1.18870 + 1.90706i (dt = 0.005 s)
    assert fit.real == pytest.approx(lam.real, rel=1e-2)
    assert fit.imag == pytest.approx(lam.imag, rel=1e-2)
    # and the spectral swing about the chord, within the O(h^2) error at 65 nodes (2.7 %)
    assert fit.imag == pytest.approx(spectral_target(6.0).imag, rel=0.04)


def test_growth_above_the_drift_point_matches_the_discrete_eigenvalue():
    t, x, lam = simulated_mode(8.0, NODES, 4.0)
    rate = np.polyfit(t, np.log(np.abs(x)), 1)[0]
    # measured 1.039230 against 1.039227 1/s: no neutral rotation, no other mode excited
    assert rate == pytest.approx(lam.real, rel=1e-2)
    fit = prony(t, x)
    assert np.max(fit.real) == pytest.approx(lam.real, rel=1e-2)
    assert rate == pytest.approx(spectral_target(8.0).real, rel=0.07)


def test_clamped_pinned_rod_drifts_out_of_plane_at_the_spectral_load():
    # pinned right end (a ball joint): the same neutral turn about the chord and the same drift,
    # at 6.4219 N/m, before the in-plane fold at 10.687 N/m.  Both sides in the time domain.
    cp = oop.critical_load_out_of_plane(scene(0.0, "pinned"), N=40)
    assert cp.kind == "drift" and cp.value == pytest.approx(DRIFT["pinned"], abs=1e-4)
    t, x, lam = simulated_mode(6.0, NODES, 5.0, right="pinned")
    fit = prony(t, x)
    fit = fit[np.argmax(fit.imag)]
    assert lam.real < 0 and fit.real == pytest.approx(lam.real, rel=1e-2)
    assert fit.imag == pytest.approx(lam.imag, rel=1e-2)
    t, x, lam = simulated_mode(7.0, NODES, 4.0, right="pinned")
    rate = np.polyfit(t, np.log(np.abs(x)), 1)[0]
    assert lam.real > 0 and rate == pytest.approx(lam.real, rel=1e-2)
    # the discrete eigenvalue against the spectral one: the O(h^2) error at 65 nodes
    assert rate == pytest.approx(spectral_target(7.0, "pinned").real, rel=0.07)


@pytest.mark.slow
@pytest.mark.parametrize("F", [6.0, 8.0])
def test_finest_grid_time_domain_matches_its_eigenvalue(F):
    t, x, lam = simulated_mode(F, 129, 4.0)
    fit = prony(t, x)
    fit = fit[np.argmax(fit.imag)] if F < DRIFT["clamped"] else fit[np.argmax(fit.real)]
    assert abs(fit - lam) < 1e-2 * abs(lam)
    assert abs(fit - spectral_target(F)) < 2e-2 * abs(lam)


def simulated_rate(sc, t_end, t_from, remove_neutral=False):
    """Exponential rate of the out-of-plane excursion over t >= t_from.  ``remove_neutral``:
    of the increments of the mid-span R2 instead, which removes the constant part the generic
    disturbance puts into the neutral rotation about the chord (with it, max |R2| = a + b e^{rt}
    and its log slope is 1.6 % low at t in [4, 8] s)."""
    L = sc.rod.length
    tr = simulate(sc, t_end=t_end, dt=0.005, nodes=NODES, planar=False,
                  record=RecordSpec(every=4, shear_midspan=False, closure=False,
                                    out_of_plane=True, positions_at=(0.5 * L,)))
    if remove_neutral:
        t, x = tr.t[:-1], np.abs(np.diff(tr.records["positions"][:, 0, 1]))
    else:
        t, x = tr.t, tr.records["out_of_plane"]
    w = t >= t_from
    return np.polyfit(t[w], np.log(x[w]), 1)[0]


def discrete_rate(sc):
    lam = discrete_spectrum(sc, static_state(sc, NODES).state_vector(), OUT_OF_PLANE)
    return np.max(lam.real[np.abs(lam) < 50])


@pytest.mark.slow
def test_growth_above_the_drift_point_matches_the_eigenvalue():
    # F = 8 N/m > F_drift = 7.199 N/m at L_ee/L = 0.5: one real growing out-of-plane mode
    # from the scene's generic disturbance (measured 1.039227 against 1.039227 1/s)
    sc = scene(8.0)
    rate = simulated_rate(sc, 8.0, 4.0, remove_neutral=True)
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
