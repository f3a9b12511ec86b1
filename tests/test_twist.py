"""The twisted rod (``prestress.twist``): its rest state against Greenhill's closed form for a
clamped rod under compression and end moment, and a time run about it against its pencil."""
import mpmath as mp
import numpy as np
import pytest

from rodstab.errors import SceneError
from rodstab.motion import classify_motion
from rodstab.scene import Scene, scene_from_dict
from rodstab.sim import simulate
from rodstab.sim.discrete import FULL, F3, K3
from rodstab.sim.integrator import RecordSpec
from rodstab.sim.linearize import discrete_modes
from rodstab.sim.critical3d import drift_rate, spatial_critical_load
from rodstab.sim.static3d import refine, resolved_band, twisted_rest_state


def greenhill_determinant(p, m):
    """Clamped-clamped rod of unit length, compression p = P L^2 / EI and moment about the
    chord m = M L / EI: the linearised lateral displacement u = x + i y solves
    u'''' + i m u''' + p u'' = 0, so u = c0 + c1 s + c2 e^{i a1 s} + c3 e^{i a2 s} with
    a = (m +- sqrt(m^2 + 4 p)) / 2, and u = u' = 0 at both ends.  The determinant times
    e^{-i m / 2} is imaginary; its imaginary part vanishes at the critical p."""
    r = mp.sqrt(m * m + 4 * p)
    a1, a2 = (m + r) / 2, (m - r) / 2
    e1, e2 = mp.exp(1j * a1), mp.exp(1j * a2)
    M = mp.matrix([[1, 0, 1, 1], [0, 1, 1j * a1, 1j * a2], [1, 1, e1, e2],
                   [0, 1, 1j * a1 * e1, 1j * a2 * e2]])
    return mp.im(mp.det(M) * mp.exp(-1j * m / 2))


def greenhill_compression(m, guess):
    """Critical p at moment m (the root near ``guess``)."""
    with mp.workdps(30):
        return float(mp.findroot(lambda p: greenhill_determinant(p, m), guess))


def test_greenhill_reference_meets_its_two_classical_limits():
    """No moment: Euler's clamped load 4 pi^2.  No compression: m = 2 x with tan x = x (the
    clamped rod under end moment alone, m L / EI = 8.9868)."""
    assert greenhill_compression(0.0, 39.0) == pytest.approx(4 * np.pi ** 2, rel=1e-12)
    with mp.workdps(30):
        x = mp.findroot(lambda x: mp.tan(x) - x, 4.49)
        m0 = mp.findroot(lambda m: greenhill_determinant(mp.mpf("1e-12"), m), 9.0)
    assert float(m0) == pytest.approx(float(2 * x), rel=1e-9)


def twisted(turns, end_to_end, **values):
    data = {"prestress": {"end_to_end": end_to_end, "twist": turns}, "drag": {"law": "stokes"}}
    return scene_from_dict(data).with_values(**values) if values else scene_from_dict(data)


@pytest.mark.parametrize("turns, guess", [(1.0, 24.0), (2.5, -25.8)])
def test_barely_slack_twisted_rod_sits_on_greenhills_curve(turns, guess):
    """At L_ee / L = 1 - 1e-5 the twisted rod is barely buckled, so its compression is
    Greenhill's critical one at its end moment (to O(slack)).  Two grids: the box scheme's
    O(h^2) order, and the Richardson value to 1e-4 (the O(slack) shift measures 3.0e-5 at
    2.5 turns, 1e-5 at one turn; the grid's part is 1e-6 past 129 points).  2.5 turns is past the moment alone
    (m = 12.57 > 8.99): the rod buckles under tension.  The moment, 2 pi T GJ / L to O(slack),
    shows the path counted the clamp's full turns (the clamp condition sees them modulo 1)."""
    scene = twisted(turns, 1.0 - 1e-5)
    rod = scene.rod
    L, EI = rod.length, rod.EI2
    coarse = twisted_rest_state(scene, 33)
    states = [refine(scene, coarse, 65)]
    states.append(refine(scene, states[0], 129))
    p = np.array([-st.state[0, F3] * L ** 2 / EI for st in states])
    m = rod.GJ * states[-1].state[0, K3] * L / EI
    assert m == pytest.approx(2 * np.pi * turns * rod.GJ / EI, rel=1e-4)
    ref = greenhill_compression(m, guess)
    err = np.abs(p - ref)
    assert np.log2(err[0] / err[1]) == pytest.approx(2.0, abs=0.1)
    assert (4 * p[1] - p[0]) / 3 == pytest.approx(ref, rel=1e-4)


def test_time_run_near_a_twisted_rest_state_decays_at_its_least_stable_rate():
    """The paper's rod at L_ee / L = 0.9, half a turn, Stokes drag: disturbed along the
    least-stable resolved mode of the simulator's pencil about its twisted rest state (the
    neutral turn about the chord left out), a 3D run decays at that mode's rate, within 1 %
    (measured -0.12 % at dt = 0.002 s, -0.46 % at 0.004 s: the time step's error)."""
    scene = twisted(0.5, 0.9)
    nodes = 33
    rest = twisted_rest_state(scene, nodes)
    lam, modes = discrete_modes(scene, rest.state, FULL)
    resolved = np.abs(lam) < resolved_band(scene, nodes)
    lam, modes = lam[resolved], modes[resolved]
    order = np.argsort(-lam.real)
    assert abs(lam[order[0]]) < 1e-9                    # the turn about the chord
    k = order[1]
    L = scene.rod.length
    run = simulate(scene, t_end=6.0, dt=0.002, nodes=nodes, planar=False,
                   initial=rest.state + 1e-4 * np.real(modes[k]),
                   record=RecordSpec(shear_midspan=False, closure=False, state_at=(L / 2,)))
    mid = np.argmin(np.abs(rest.s - L / 2))
    a = np.abs(run.records["state"][:, 0, 9] - rest.state[mid, 9])     # k1 at mid-span
    peaks = np.flatnonzero((a[1:-1] > a[:-2]) & (a[1:-1] >= a[2:])) + 1
    peaks = peaks[run.t[peaks] > 1.0]
    rate = np.polyfit(run.t[peaks], np.log(a[peaks]), 1)[0]
    assert rate == pytest.approx(lam[k].real, rel=0.01)


def test_follower_load_turns_the_twisted_rod_at_the_rate_its_statics_predict():
    """A twisted rest state is non-planar at any slack, so a follower load has a moment about
    the chord and the rod has no rest state under it: it whirls.  The rate from the pencil and
    the load's residual (`drift_rate`, 33 points) against a 3D time run under 1 N/m on the
    same grid, over its last 20 s (the rate is linear in the load at first: measured 0.08 %
    apart under 0.5 N/m, 0.33 % under 1 N/m); the
    extrapolated rate, -0.3593 rad/s per N/m, carries an estimate below 1e-4 of it."""
    scene = twisted(0.5, 0.9, **{"loads.follower_density": 1.0})
    critical = spatial_critical_load(scene, "follower_density")
    assert critical.kind == "drift" and critical.value == 0.0
    assert critical.drift_rate_error < 1e-4 * abs(critical.drift_rate)
    unloaded = twisted(0.5, 0.9)
    predicted = drift_rate(unloaded, twisted_rest_state(unloaded, 33), "follower_density")
    assert abs(predicted - critical.drift_rate) < 0.05 * abs(critical.drift_rate)
    L = scene.rod.length
    run = simulate(scene, t_end=40.0, dt=0.02, nodes=33, planar=False,
                   record=RecordSpec(every=5, shear_midspan=False, closure=False,
                                     positions_at=(0.5 * L, 0.25 * L, 0.75 * L)))
    assert run.settings["initial_state"].startswith("unloaded twisted rest state")
    motion = classify_motion(run.t, run.records["positions"], L)
    assert motion.label == "whirling"
    measured = 2 * np.pi * motion.frequencies["rotation"] / 1.0       # rad/s per N/m
    assert measured == pytest.approx(predicted, rel=0.01)


def test_undisturbed_twisted_rod_stays_at_its_rest_state_in_a_time_run():
    """The time stepper holds the turned clamp as the statics does: from the twisted rest state
    with no disturbance, 200 steps stay on it to 1e-9 of its curvature."""
    scene = twisted(0.5, 0.9, **{"perturbation.amplitude": 0.0})
    rest = twisted_rest_state(scene, 33)
    run = simulate(scene, t_end=0.4, dt=0.002, nodes=33, planar=False)
    assert run.settings["initial_state"].startswith("twisted rest state under")
    scale = np.max(np.abs(rest.state[:, 9:12]))
    assert np.max(np.abs(run.state[:, 9:12] - rest.state[:, 9:12])) < 1e-9 * scale


def test_twisted_rod_refuses_a_planar_run_in_one_line_naming_the_key():
    scene = twisted(0.5, 0.9)
    with pytest.raises(SceneError, match=r"prestress\.twist.*3D"):
        simulate(scene, t_end=0.01, dt=0.001, nodes=17, planar=True)


def test_twist_needs_both_ends_clamped():
    with pytest.raises(SceneError, match=r"prestress\.twist"):
        scene_from_dict({"prestress": {"end_to_end": 0.9, "twist": 0.5},
                         "ends": {"right": "pinned"}})
    assert Scene().is_planar and not twisted(0.5, 0.9).is_planar


def test_static_of_a_twisted_rod_reports_the_3d_state_its_compression_and_its_end_moment():
    """`rest_state` (the `static` command) on the barely slack rod twisted one turn: the
    Richardson ladder's compression meets Greenhill's at its end moment (to the O(slack)
    shift, 1e-5), and the moment meets 2 pi T GJ / L; both converged with their estimates."""
    from rodstab.accuracy import rest_state
    scene = twisted(1.0, 1.0 - 1e-5)
    rod = scene.rod
    L, EI = rod.length, rod.EI2
    st = rest_state(scene)
    assert st.state == "non-planar" and not st.planar and st.converged
    assert st.torque == pytest.approx(2 * np.pi * rod.GJ / L, rel=1e-4)
    assert st.torque_error < 1e-6 * st.torque
    ref = greenhill_compression(st.torque * L / EI, 24.0) * EI / L ** 2
    assert st.compression == pytest.approx(ref, rel=1e-4)


def test_static_of_a_loaded_twisted_rod_says_it_has_no_rest_state():
    """Under a follower load the twisted rod whirls (the test above): `rest_state` says so in
    one physical statement, from the Fredholm condition on its unloaded state."""
    from rodstab.accuracy import rest_state
    from rodstab.sim.static3d import NoRestState
    with pytest.raises(NoRestState, match="no rest state, the rod whirls"):
        rest_state(twisted(0.5, 0.9, **{"loads.follower_density": 1.0}))
