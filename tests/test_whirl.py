"""Whirls (`rodstab.stability.whirl`): Chebyshev collocation of the steady state of the
turning frame, for the overdamped clamped-free filament and for the swirl about the chord of
the Table 1 rod held at both ends, against the simulator's time runs and its own discrete
pencil (the box scheme, converging at O(h^2)), the spectral Hopf and drift points, and the
boundary layer's rate law."""
import numpy as np
import pytest

from rodstab.errors import SceneError
from rodstab.sim import RecordSpec, simulate
from rodstab.sim.linearize import discrete_spectrum
from rodstab.sim.static3d import resolved_band
from rodstab.stability import cheb
from rodstab.stability.statics3d import _rotation
from rodstab.stability.whirl import (leading_exponent, whirl, whirl_branch, whirl_from_run,
                                     whirl_motion)
from rodstab.studies.filaments3d import NODES, STEPS_PER_PERIOD, filament, onset
from rodstab.studies.whirls import top_exponent

TIP = "clamped-free, overdamped, tip follower"


@pytest.fixture(scope="module")
def tip_whirl():
    """The whirl at 1.1 x onset, from the last state of a 3D run from a 3D disturbance (150
    Hopf periods on 32 nodes, as the regimes3d study runs it)."""
    crit = onset(TIP)
    sc, param = filament(TIP)
    sc = sc.with_values(**{f"loads.{param}": 1.1 * crit["value"], "perturbation.plane": "both"})
    period = 2 * np.pi / crit["frequency"]
    run = simulate(sc, t_end=150 * period, dt=period / STEPS_PER_PERIOD, nodes=NODES,
                   planar=False, record=RecordSpec(every=10 ** 6, shear_midspan=False,
                                                   closure=False))
    sc = sc.with_values(**{"perturbation.amplitude": 0.0})
    return sc, param, crit, whirl(sc, *whirl_from_run(sc, run.state))


def grid_state(w, n):
    """The whirl's body velocity, spin, force and curvature on n grid points."""
    L = float(w.shape.s[-1])
    s = np.linspace(0.0, L, n)
    fields = w.shape.at(s)
    q = cheb.evaluate(w.shape.quaternion, L, s)
    frame = _rotation(q / np.linalg.norm(q, axis=1, keepdims=True))
    y = np.zeros((n, 12))
    y[:, :3] = np.einsum("nji,nj->ni", frame, w.omega * np.cross([0.0, 0.0, 1.0],
                                                                 fields["positions"]))
    y[:, 3:6] = w.omega * frame[:, 2, :]
    y[:, 6:9], y[:, 9:12] = fields["force"], fields["curvature"]
    return y


def grid_exponent(scene, w, n):
    """The least stable eigenvalue of the simulator's discrete pencil about the whirl on n
    points (the neutral turn left out)."""
    lam = discrete_spectrum(scene, grid_state(w, n), np.arange(12))
    lam = lam[np.abs(lam) < resolved_band(scene, 33)]
    lam = np.delete(lam, int(np.argmin(np.abs(lam))))
    return lam[int(np.argmax(lam.real))]


def test_time_runs_from_the_whirl_turn_at_its_rate_at_second_order(tip_whirl):
    """3D time runs (box scheme, generalized-alpha, 200 steps a turn) started from the
    Chebyshev whirl keep turning; their rates on 17, 33 and 65 points approach its rate as
    h^2 (error ratios 4.1 and 4.2 measured), and the Richardson value of the last two lies
    within 3e-4 of it (1.3e-4 measured).  The tip's distance from the axis converges alike."""
    sc, _, _, w = tip_whirl
    period = 2 * np.pi / abs(w.omega)
    rates, radii = [], []
    for n in (17, 33, 65):
        run = simulate(sc, t_end=6 * period, dt=period / 200, nodes=n, planar=False,
                       initial=grid_state(w, n),
                       record=RecordSpec(every=1, shear_midspan=False, closure=False,
                                         positions_at=(1.0,)))
        tip = run.records["positions"][:, 0]
        half = tip.shape[0] // 2
        angle = np.unwrap(np.arctan2(tip[:, 1], tip[:, 0]))
        rates.append(np.polyfit(run.t[half:], angle[half:], 1)[0])
        radii.append(np.mean(np.hypot(tip[half:, 0], tip[half:, 1])))
    err = np.array(rates) - w.omega
    assert 3.6 < err[0] / err[1] < 4.6 and 3.6 < err[1] / err[2] < 4.6
    assert (4 * rates[2] - rates[1]) / 3 == pytest.approx(w.omega, rel=3e-4)
    rerr = np.array(radii) - w.tip_radius
    assert 3.6 < rerr[1] / rerr[2] < 4.6


def test_whirl_exponents_meet_the_simulators_pencil_and_the_whirl_loses_stability(tip_whirl):
    """The whirl's Floquet exponents (the Chebyshev pencil in the turning frame) against the
    simulator's own discrete pencil about the whirl on 65, 129 and 257 points: O(h^2) (ratios
    4.0-4.7 measured) and within 1e-3 of the modulus at 257 points, at 1.1 x onset (stable,
    -16.56 +- 382.6i 1/s) and on both sides of the located loss of stability (13.46 x onset):
    at 12.5 x both discretisations say stable, at 14.5 x both unstable."""
    sc, param, crit, w = tip_whirl
    cases = {1.1: w}
    for m in (12.5, 14.5):
        cases[m] = whirl_branch(sc, param, crit["value"] * np.geomspace(1.1, m, 25)[1:], w)[-1]
    signs = {}
    for m, wm in cases.items():
        scm = sc.with_values(**{f"loads.{param}": m * crit["value"]})
        cheb_lam = leading_exponent(scm, wm)
        grid = [grid_exponent(scm, wm, n) for n in (65, 129, 257)]
        err = [abs(g - cheb_lam) for g in grid]
        assert 3.5 < err[0] / err[1] < 5.0 and 3.5 < err[1] / err[2] < 5.0
        assert err[2] < 1e-3 * abs(cheb_lam)
        signs[m] = (cheb_lam.real < 0.0, grid[2].real < 0.0)
    assert signs[1.1] == (True, True) and signs[12.5] == (True, True)
    assert signs[14.5] == (False, False)


def test_the_whirl_is_born_at_the_hopf_point(tip_whirl):
    """Lowered towards the spectral onset (`critical_load`, an independent module: planar
    base state, in-plane pencil), the whirl's rate tends to the Hopf frequency (the line
    through 1.001-1.004 x onset meets it at onset to 1e-6) and its tip radius vanishes as the
    square root of the distance to onset (r^2 / (m - 1) constant to 1 %): a supercritical
    Hopf, whose rotating wave is the whirl."""
    sc, param, crit, w = tip_whirl
    mults = np.array([1.08, 1.05, 1.03, 1.02, 1.01, 1.004, 1.003, 1.002, 1.001])
    down = whirl_branch(sc, param, crit["value"] * mults, w)
    assert len(down) == mults.size
    near = mults <= 1.004
    om = np.array([abs(x.omega) for x in down])[near] / crit["frequency"]
    slope, intercept = np.polyfit(mults[near] - 1.0, om, 1)
    assert intercept == pytest.approx(1.0, abs=1e-6)
    r2 = np.array([x.tip_radius ** 2 for x in down])[near] / (mults[near] - 1.0)
    assert np.ptp(r2) < 0.01 * np.mean(r2)


def test_tip_loaded_whirl_rate_follows_the_boundary_layer_square_law(tip_whirl):
    """Far above onset the tip force P bends the rod within (EI/P)^(1/2) of its end, so the
    whirl's rate, EI / (zeta l^4), grows as P^2: the exponent over 18-60 x onset is 2 within
    0.01 (1.996 measured)."""
    sc, param, crit, w = tip_whirl
    mults = np.geomspace(1.1, 60.0, 30)
    branch = [w] + whirl_branch(sc, param, crit["value"] * mults[1:], w)
    assert len(branch) == mults.size
    rows = [{"multiple": m, "omega_rad_s": x.omega} for m, x in zip(mults, branch)]
    assert top_exponent(rows) == pytest.approx(2.0, abs=0.01)


@pytest.mark.slow
def test_a_kicked_whirl_decays_at_its_leading_exponent(tip_whirl):
    """A 3D time run on 129 points from the grid's own whirl (settled over 10 turns), its
    curvature kicked by 2 %: the tip radius's deviation decays at the leading exponent's real
    part, -16.561 1/s, within 1 % (-16.566 measured; 65 points: -16.38)."""
    from scipy.signal import find_peaks
    sc, _, _, w = tip_whirl
    n = 129
    period = 2 * np.pi / abs(w.omega)
    base = simulate(sc, t_end=10 * period, dt=period / 300, nodes=n, planar=False,
                    initial=grid_state(w, n),
                    record=RecordSpec(every=10 ** 6, shear_midspan=False, closure=False))
    kicked = base.state.copy()
    kicked[:, 9] *= 1.02
    run = simulate(sc, t_end=0.4, dt=period / 300, nodes=n, planar=False, initial=kicked,
                   record=RecordSpec(every=1, shear_midspan=False, closure=False,
                                     positions_at=(1.0,)))
    tip = run.records["positions"][:, 0]
    dev = np.hypot(tip[:, 0], tip[:, 1])
    dev = dev - dev[-200:].mean()
    peaks, _ = find_peaks(np.abs(dev))
    keep = (run.t[peaks] > 0.1) & (run.t[peaks] < 0.35)
    rate = np.polyfit(run.t[peaks][keep], np.log(np.abs(dev[peaks][keep])), 1)[0]
    assert rate == pytest.approx(leading_exponent(sc, w).real, rel=1e-2)


def test_a_whirl_needs_an_isotropic_rod_free_to_turn_about_the_axis():
    """Bad input names the key: a hinge (which holds the turn), an anisotropic section."""
    sc, _ = filament(TIP)
    with pytest.raises(SceneError, match="ends"):
        whirl(sc.with_values(**{"ends.right": "hinged"}), None, 1.0)
    from rodstab.studies.common import paper_scene
    paper = paper_scene(0.5, 9.0)
    with pytest.raises(SceneError, match="rod.I2"):
        whirl(paper.with_values(**{"rod.I2": 0.5 * paper.rod.I1}), None, 1.0)


def test_whirl_motion_is_the_rigid_turn(tip_whirl):
    """The body velocity of the whirl is Omega e_z x r seen in the body frame: its inertial
    speed at each point is |Omega| times the distance from the axis."""
    _, _, _, w = tip_whirl
    v, _, _ = whirl_motion(w)
    r = w.shape.positions
    assert np.allclose(np.linalg.norm(v, axis=1), abs(w.omega) * np.hypot(r[:, 0], r[:, 1]),
                       rtol=1e-12, atol=1e-12)


@pytest.fixture(scope="module")
def paper_swirl():
    """The Table 1 rod held at both ends at L_ee/L = 0.5 under 9 N/m, past its out-of-plane
    drift: the swirl about the chord from the last state of a 3D run (33 nodes, 30 s)."""
    from rodstab.studies.common import paper_scene
    sc = paper_scene(0.5, 9.0).with_values(**{"perturbation.plane": "both",
                                               "perturbation.amplitude": 1e-2})
    run = simulate(sc, t_end=30.0, dt=0.01, nodes=33, planar=False,
                   record=RecordSpec(every=10 ** 6, shear_midspan=False, closure=False))
    return sc, whirl(sc, *whirl_from_run(sc, run.state))


def test_the_swirl_is_born_at_the_spectral_drift(paper_swirl):
    """Lowered towards the planar state's out-of-plane drift (`critical_load_3d`: the planar
    base state's deflated out-of-plane operators, an independent module, 7.1991354583 N/m),
    the swirl's rate vanishes as the square root of the distance: Omega^2 is linear in the load
    over the last 0.04 N/m and vanishes at the drift load to 2e-5 (5.9e-6 measured)."""
    from rodstab.stability.outofplane import critical_load_3d
    from rodstab.studies.common import paper_scene
    sc, w = paper_swirl
    drift = critical_load_3d(paper_scene(0.5, 0.0))
    assert drift.kind == "drift"
    near = drift.value + np.array([0.04, 0.03, 0.02, 0.01, 0.005])
    branch = whirl_branch(sc, "follower_density",
                          np.r_[np.linspace(9.0, drift.value + 0.05, 12)[1:], near], w)
    assert len(branch) == 11 + near.size
    slope, intercept = np.polyfit(near, [x.omega ** 2 for x in branch[-near.size:]], 1)
    assert -intercept / slope == pytest.approx(drift.value, rel=2e-5)


def test_the_swirl_exponents_meet_the_simulators_pencil(paper_swirl):
    """With inertia and both ends held: the swirl's leading Floquet exponent (-0.2718 -+ 3.0247i
    1/s, stable) against the simulator's discrete pencil about it on 33, 65 and 129 points,
    whose errors fall at O(h^2) (ratios 3.9 and 4.0 measured) to 1 % of the modulus at 129
    points (0.76 %)."""
    sc, w = paper_swirl
    cheb_lam = leading_exponent(sc, w)
    assert cheb_lam.real < 0.0
    grid = [grid_exponent(sc, w, n) for n in (33, 65, 129)]
    err = [abs(g - cheb_lam) for g in grid]
    assert 3.5 < err[0] / err[1] < 4.6 and 3.5 < err[1] / err[2] < 4.6
    assert err[2] < 1e-2 * abs(cheb_lam)


@pytest.mark.slow
def test_time_runs_swirl_at_the_rate_of_the_chebyshev_swirl(paper_swirl):
    """3D runs of the rod held at both ends from a 3D disturbance (60 s, dt = 0.01 s) settle
    on swirls whose rates on 33, 65 and 129 points approach the Chebyshev swirl's,
    1.6295254 rad/s, at O(h^2) (ratios 4.2 and 4.15 measured; the quick map's 32-node run is
    6 % low), their Richardson value within 5e-4 (1.7e-4 measured)."""
    sc, w = paper_swirl
    L = sc.rod.length
    rates = []
    for n in (33, 65, 129):
        run = simulate(sc, t_end=60.0, dt=0.01, nodes=n, planar=False,
                       record=RecordSpec(every=5, shear_midspan=False, closure=False,
                                         positions_at=(0.5 * L,)))
        mid = run.records["positions"][:, 0]
        angle = np.unwrap(np.arctan2(mid[:, 1], mid[:, 0]))
        late = 2 * angle.size // 3
        rates.append(np.polyfit(run.t[late:], angle[late:], 1)[0])
    err = np.array(rates) - w.omega
    assert 3.6 < err[0] / err[1] < 4.6 and 3.6 < err[1] / err[2] < 4.6
    assert (4 * rates[2] - rates[1]) / 3 == pytest.approx(w.omega, rel=5e-4)
