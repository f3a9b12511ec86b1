"""Periodic orbits: the tangent of the period map, shooting and Floquet multipliers.

References are independent of the code under test: central finite differences of the nonlinear
period map, a long time run of `simulate` at the orbit's own numerics, and the growth of a small
perturbation integrated by the nonlinear map.
"""
import numpy as np
import pytest

from rodstab.analysis import dominant_frequency
from rodstab.orbit import PeriodMap, periodic_orbit
from rodstab.orbit.period_map import OUT_OF_PLANE
from rodstab.scene import load_scene
from rodstab.sim.integrator import simulate

SCENE = "rodstab/scenes/prestressed_stokes.toml"


@pytest.fixture(scope="module")
def scene():
    return load_scene(SCENE)


@pytest.fixture(scope="module")
def near_orbit(scene):
    """A state on the 24-node rod's beating motion and a period guess."""
    traj = simulate(scene, nodes=24, dt=0.02, t_end=6.0)
    pmap = PeriodMap(scene, 24, 20)
    return pmap, pmap.start(traj.state, 0.8)


@pytest.fixture(scope="module")
def orbit(scene):
    """The 64-node cycle without the error check (both families); a stable one."""
    return periodic_orbit(scene, nodes=64, dt=0.01, check=False)


def test_tangent_matches_finite_differences(near_orbit):
    pmap, x0 = near_orbit
    T = 0.8
    pmap.advance(x0, T, linearise=True)
    v = np.random.default_rng(1).standard_normal(x0.size)
    exact = pmap.tangent(v)
    eps = 1e-6
    fd = (pmap.advance(x0 + eps * v, T) - pmap.advance(x0 - eps * v, T)) / (2 * eps)
    assert np.max(np.abs(fd - exact)) < 1e-6 * np.max(np.abs(exact))
    pmap.advance(x0, T, linearise=True)
    exact_T = pmap.tangent(np.zeros_like(v), np.array([1.0]))
    fd_T = (pmap.advance(x0, T + eps) - pmap.advance(x0, T - eps)) / (2 * eps)
    assert np.max(np.abs(fd_T - exact_T)) < 1e-6 * np.max(np.abs(exact_T))


def test_spatial_tangent_at_a_planar_state_splits_into_the_two_families(scene, near_orbit):
    pmap, x0 = near_orbit
    T = 0.8
    pmap.advance(x0, T, linearise=True, keep_path=True)
    spatial = PeriodMap(scene, 24, 20, planar=False)
    spatial.linearise_along(pmap.path, T)
    out, inn = spatial.subspace(OUT_OF_PLANE), spatial.subspace([0, 2, 4, 6, 8, 10])
    rng = np.random.default_rng(2)
    X = np.zeros(spatial.size)
    X[out] = rng.standard_normal(out.size)
    image = spatial.tangent(X)
    assert np.max(np.abs(image[inn])) <= 1e-12 * np.max(np.abs(image[out]))
    X[:] = 0.0
    X[inn] = v = rng.standard_normal(inn.size)
    in_plane = spatial.tangent(X)[inn]
    assert np.max(np.abs(in_plane - pmap.tangent(v))) < 1e-10 * np.max(np.abs(in_plane))


def test_orbit_frequency_equals_the_time_run_at_the_same_numerics(scene, orbit):
    """A 3D time run at the orbit's numerics, disturbed in and out of the plane: its beating
    frequency (of the mid-span shear, and of the shape as the motion classifier reads it) is the
    orbit's, and the classifier finds settled planar beating, as the out-of-plane multipliers
    inside the unit circle say it must."""
    from rodstab.motion import classify_motion
    from rodstab.sim import RecordSpec
    dt = orbit.period / orbit.fine.steps
    L = scene.rod.length
    spatial = scene.with_values(**{"perturbation.plane": "both"})
    rec = RecordSpec(positions_at=(0.5 * L, 0.25 * L, 0.75 * L))
    traj = simulate(spatial, nodes=64, dt=dt, t_end=40.0, planar=False, record=rec)
    half = traj.t.size // 2
    f_run = dominant_frequency(traj.t[half:], traj.records["shear_midspan"][half:])
    assert abs(f_run - orbit.frequency_hz) < 1e-4 * orbit.frequency_hz
    motion = classify_motion(traj.t, traj.records["positions"], L)
    assert motion.label == "planar-beating" and motion.settled
    assert abs(motion.frequencies["shape"] - orbit.frequency_hz) < 1e-4 * orbit.frequency_hz
    assert max(abs(v) for v, f in orbit.multipliers if f == "out-of-plane"
               and abs(v - 1) > 1e-6) < 1


def test_symmetry_multipliers_are_one(orbit):
    """The rotation about the chord is a symmetry of the discrete equations: its multiplier is 1
    to rounding.  The phase is a symmetry of the flow only; the step map locks the phase, and
    its multiplier is 1 to the time discretisation's error (2.2e-5 here, 6e-13 at the default
    128 nodes and dt = 0.005 s)."""
    trivial = {orbit.multipliers[i][1]: orbit.multipliers[i][0] for i in orbit.trivial}
    assert sorted(trivial) == ["in-plane", "out-of-plane"]
    assert abs(trivial["out-of-plane"] - 1.0) < 1e-9
    assert abs(trivial["in-plane"] - 1.0) < 1e-4
    assert orbit.stable


def test_leading_multiplier_is_the_growth_of_a_perturbation(scene, orbit):
    """A small perturbation along the leading non-trivial in-plane Floquet vector, integrated by
    the nonlinear map, shrinks by |mu| per period and turns by arg mu."""
    fine = orbit.fine
    pmap = PeriodMap(scene, fine.nodes, fine.steps)
    x_star, T = fine.shooting.state, fine.period
    mults = fine.multipliers[0]
    k = next(j for j in range(mults.values.size) if j != mults.trivial)
    mu, w = mults.values[k], mults.vectors[:, k]
    eps = 1e-6 * np.max(np.abs(x_star)) / np.max(np.abs(w))
    periods = 3
    x, ref = x_star + eps * np.real(w), x_star
    for _ in range(periods):
        x, ref = pmap.advance(x, T), pmap.advance(ref, T)
    predicted = eps * np.real(mu ** periods * w)
    measured = x - ref
    assert np.linalg.norm(measured - predicted) < 0.01 * np.linalg.norm(predicted)


def test_out_of_plane_multiplier_is_the_growth_of_a_3d_perturbation(scene, orbit):
    """The leading out-of-plane multiplier against the nonlinear 3D map from the planar orbit
    pushed off its plane along the multiplier's vector."""
    fine = orbit.fine
    planar = PeriodMap(scene, fine.nodes, fine.steps)
    spatial = PeriodMap(scene, fine.nodes, fine.steps, planar=False)
    x_star = spatial.pack(*planar.unpack(fine.shooting.state))
    mults = fine.multipliers[1]
    assert mults.family == "out-of-plane"
    k = next(j for j in range(mults.values.size) if j != mults.trivial)
    mu, w = mults.values[k], mults.vectors[:, k]
    sub = spatial.subspace(OUT_OF_PLANE)
    eps = 1e-6 * np.max(np.abs(x_star)) / np.max(np.abs(w))
    x = x_star.copy()
    x[sub] += eps * np.real(w)
    periods = 2
    for _ in range(periods):
        x = spatial.advance(x, fine.period)
    predicted = eps * np.real(mu ** periods * w)
    assert np.linalg.norm(x[sub] - predicted) < 0.01 * np.linalg.norm(predicted)


def test_orbit_refuses_a_turning_left_end_before_any_work():
    import subprocess
    import sys
    proc = subprocess.run([sys.executable, "-m", "rodstab", "orbit",
                           "rodstab/scenes/pinned_free.toml", "--json"],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    assert "ends.left" in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


def test_tangent_in_the_load_matches_finite_differences(near_orbit):
    pmap, x0 = near_orbit
    T, p0 = 0.8, 15.0
    pmap.set_param("follower_density", p0)
    pmap.advance(x0, T, linearise=True)
    exact = pmap.tangent(np.zeros_like(x0), None, np.array([1.0]))
    eps = 1e-4
    pmap.set_param("follower_density", p0 + eps)
    up = pmap.advance(x0, T)
    pmap.set_param("follower_density", p0 - eps)
    down = pmap.advance(x0, T)
    pmap.set_param("follower_density", p0)
    assert np.max(np.abs((up - down) / (2 * eps) - exact)) < 1e-6 * np.max(np.abs(exact))


@pytest.fixture(scope="module")
def branch(scene):
    from rodstab.orbit.continuation import continue_cycle
    start = scene.with_values(**{"loads.follower_density": 13.7})
    return continue_cycle(start, "follower_density", 13.3, nodes=64, dt=0.01, first_step=0.1,
                          max_points=6, check=False)


def test_continued_cycle_equals_a_fresh_shooting_at_its_load(scene, branch):
    """A branch point against shooting at fixed load from the branch's first cycle."""
    from rodstab.orbit.shooting import shoot
    last = branch.points[-1]
    first = branch.points[0]
    pmap = PeriodMap(scene, branch.nodes, branch.steps)
    pmap.set_param("follower_density", last.value)
    n = pmap.size
    fresh = shoot(pmap, first.state[:n], first.period)
    # both stop at a state residual of 1e-9; the period is known to about 100 times that
    assert abs(fresh.period - last.period) < 1e-6 * last.period


def test_out_of_plane_pitchfork_of_the_cycle(scene, branch):
    """Where a real out-of-plane multiplier crosses +1 the planar cycle loses its stability to
    an off-plane one; the branch's neighbours straddle the located load, and at it the
    multiplier is 1 (the defining function)."""
    found = [b for b in branch.bifurcations if b.kind == "out-of-plane"]
    assert found and found[0].located
    b = found[0]
    assert abs(abs(b.multiplier) - 1.0) < 1e-8
    values = [p.value for p in branch.points]
    mods = [abs(p.leading("out-of-plane")) for p in branch.points]
    below = [m for v, m in zip(values, mods) if v < b.value]
    above = [m for v, m in zip(values, mods) if v > b.value]
    assert max(above) < 1.0 < min(below)


@pytest.mark.slow
def test_default_orbit_error_estimate_bounds_the_error_of_a_refined_reference(scene):
    """The default orbit (rodstab's own ladder of resolutions) against the Richardson limit of
    two much finer orbits (384 and 512 nodes at dt 1/600 and 1/800 s, started from it)."""
    orbit = periodic_orbit(scene, families=("in-plane",))
    pmap = PeriodMap(scene, orbit.fine.nodes, orbit.fine.steps)
    guess = (pmap, orbit.fine.shooting.state, orbit.period)
    f = [periodic_orbit(scene, nodes=n, dt=dt, check=False, families=(), guess=guess).frequency_hz
         for n, dt in ((384, 0.005 / 3), (512, 0.00125))]
    limit = f[1] + (f[1] - f[0]) / ((512 / 384) ** 2 - 1)
    error = abs(orbit.frequency_hz - limit)
    assert orbit.errors["frequency_hz"] >= error
    assert orbit.errors["frequency_hz"] <= 10 * error     # and not uselessly loose


def test_overdamped_filament_cycle_frequency_and_3d_instability():
    """The overdamped clamped-free filament past its Hopf point (unit rod, beta = 100, about
    1.31 beta_cr): the orbit's frequency against a time run at its numerics, and its planar
    beating unstable off the plane (a real out-of-plane multiplier above 1, as at 32 and 48
    nodes: 2.84, 2.91)."""
    from rodstab.studies.filaments import overdamped_rod
    scene = overdamped_rod(100.0, 24).with_values(**{"numerics.t_end": 6.0})
    orbit = periodic_orbit(scene, nodes=24, dt=0.0005, check=False)
    dt = orbit.period / orbit.fine.steps
    traj = simulate(scene, nodes=24, dt=dt, t_end=80 * orbit.period, planar=True)
    half = traj.t.size // 2
    f_run = dominant_frequency(traj.t[half:], traj.records["shear_midspan"][half:])
    assert abs(f_run - orbit.frequency_hz) < 1e-4 * orbit.frequency_hz
    lead = max((v for i, (v, f) in enumerate(orbit.multipliers)
                if f == "out-of-plane" and i not in orbit.trivial), key=abs)
    assert abs(lead.imag) < 1e-8 and lead.real > 1.5
