"""Non-planar cycles: the swing of the paper's rod about its chord (L_ee/L = 0.5, 13 N/m).

References are independent of the shooting: the exact symmetries of the discrete equations (a
turn about the chord maps cycles to cycles; a swing comes back unturned), a time run of
`simulate` at the cycle's own numerics, and the growth of a small perturbation integrated by the
nonlinear 3D map.
"""
import numpy as np
import pytest

from rodstab.errors import SceneError
from rodstab.orbit.period_map import ChordTurn, PeriodMap
from rodstab.orbit.spatial import spatial_orbit
from rodstab.sim import RecordSpec
from rodstab.sim.integrator import simulate
from rodstab.studies.common import paper_scene

NODES = 24


@pytest.fixture(scope="module")
def scene():
    return paper_scene(0.5, 13.0).with_values(**{"perturbation.plane": "both"})


@pytest.fixture(scope="module")
def swing(scene):
    """The 24-node swing without the refinement ladder, from a 60 s settling run."""
    return spatial_orbit(scene, nodes=NODES, dt=0.4 / 30, settle_time=60.0, check=False)


def _peak_period(t: np.ndarray, signal: np.ndarray) -> float:
    """Mean interval of the signal's maxima, each placed by a parabola through three samples."""
    i = np.flatnonzero((signal[1:-1] > signal[:-2]) & (signal[1:-1] >= signal[2:])) + 1
    a, b, c = signal[i - 1], signal[i], signal[i + 1]
    peaks = t[i] + 0.5 * (a - c) / (a - 2 * b + c) * (t[1] - t[0])
    return float(np.mean(np.diff(peaks)))


def _second_half(run):
    """Times and the first recorded position over the run's second half."""
    half = run.t.size // 2
    return run.t[half:], run.records["positions"][half:, 0]


def _azimuth(p):
    """Angle about the chord (e3) of positions p, continuous."""
    return np.unwrap(np.arctan2(p[:, 1], p[:, 0]))


def test_swing_comes_back_unturned_with_unit_symmetry_multipliers(swing):
    """A swing about the chord has no net turn per period, and the phase and the turn each give
    a multiplier 1 (the turn exactly; the phase to the step map's locking)."""
    assert swing.kind == "swing"
    assert abs(swing.drift) < 1e-10
    assert swing.fine.shooting.residual < 1e-9
    assert len(swing.trivial) == 2
    assert max(abs(swing.multipliers[i][0] - 1.0) for i in swing.trivial) < 1e-8
    assert swing.stable and swing.leading()[0] < 0.5
    assert swing.fine.swing > 2.0                      # rad: the rod swings through 115 degrees


def test_a_turned_swing_is_a_swing(scene, swing):
    """The turn about the chord is a symmetry of the discrete 3D map: the cycle turned by any
    angle closes after one period to the shooting's tolerance."""
    fine = swing.fine
    pmap = PeriodMap(scene, fine.nodes, fine.steps, planar=False)
    turn = ChordTurn(pmap)
    x = turn.apply(fine.shooting.state, 0.7)
    gap = pmap.advance(x, fine.period) - x
    assert np.max(np.abs(gap)) < 1e-8 * np.max(np.abs(x))


def test_swing_frequency_equals_the_time_run_at_the_same_numerics(scene, swing):
    """`simulate` at the cycle's nodes and step: the period of the mid-span's azimuth about the
    chord is the cycle's to 1e-4, and the motion classifier calls it a settled non-planar
    periodic motion at the cycle's frequency."""
    from rodstab.motion import classify_motion
    fine = swing.fine
    L = scene.rod.length
    rec = RecordSpec(positions_at=(0.5 * L, 0.25 * L, 0.75 * L))
    traj = simulate(scene, nodes=NODES, dt=fine.period / fine.steps, t_end=60.0, planar=False,
                    record=rec)
    t, mid = _second_half(traj)
    assert abs(_peak_period(t, _azimuth(mid)) - fine.period) < 1e-4 * fine.period
    motion = classify_motion(traj.t, traj.records["positions"], L)
    assert motion.label == "non-planar-periodic" and motion.settled
    assert abs(motion.frequencies["shape"] - swing.frequency_hz) < 1e-3 * swing.frequency_hz


def _growth_misfit(scene, cycle, periods: int = 2):
    """(leading non-trivial multiplier mu, relative misfit): a small perturbation along its
    Floquet vector of R(-a) M, integrated by the nonlinear 3D map and turned back by the drift
    a each period, against eps mu^periods w."""
    pmap = PeriodMap(scene, cycle.nodes, cycle.steps, planar=False)
    turn = ChordTurn(pmap)
    x_star, T, a = cycle.shooting.state, cycle.period, cycle.drift
    mults = cycle.multipliers
    k = next(j for j in range(mults.values.size) if j not in mults.trivial)
    mu, w = mults.values[k], mults.vectors[:, k]
    eps = 1e-6 * np.max(np.abs(x_star)) / np.max(np.abs(w))
    x, ref = x_star + eps * np.real(w), x_star
    for _ in range(periods):
        x = turn.apply(pmap.advance(x, T), -a)
        ref = turn.apply(pmap.advance(ref, T), -a)
    predicted = eps * np.real(mu ** periods * w)
    return mu, np.linalg.norm((x - ref) - predicted) / np.linalg.norm(predicted)


def test_leading_multiplier_is_the_growth_of_a_perturbation(scene, swing):
    """A small perturbation along the leading non-trivial Floquet vector, integrated by the
    nonlinear 3D map, shrinks by |mu| per period and turns by arg mu."""
    assert _growth_misfit(scene, swing.fine)[1] < 0.01


def test_spatial_orbit_refuses_rods_without_the_turn_before_any_work():
    with pytest.raises(SceneError, match="ends.right"):
        spatial_orbit(paper_scene(0.5, 13.0).with_values(**{"ends.right": "free",
                                                           "prestress.end_to_end": 1.0}))
    anisotropic = paper_scene(0.5, 13.0).with_values(**{"rod.I2": 8.48e-10})
    with pytest.raises(SceneError, match="rod.I2"):
        spatial_orbit(anisotropic)
    with pytest.raises(SceneError, match="rod.I2"):
        ChordTurn(PeriodMap(anisotropic, 8, 4, planar=False))


@pytest.mark.slow
def test_followed_swing_equals_a_fresh_shooting_at_its_load(scene, swing):
    """Followed up the load in two steps, the branch's last cycle is the one shooting finds at
    that load from the starting swing on the same grid and step (period to 1e-8, the leading
    multiplier to 1e-6), and it still swings without drift."""
    from rodstab.orbit.spatial import converge_spatial_cycle, follow_spatial_cycle
    fine = swing.fine
    branch = follow_spatial_cycle(scene, fine, "follower_density", [13.3, 13.6])
    assert branch.values == [13.3, 13.6] and branch.stopped == "reached"
    last = branch.cycles[-1]
    at = scene.with_values(**{"loads.follower_density": 13.6})
    fresh = converge_spatial_cycle(at, fine.nodes, last.steps, fine.shooting.state,
                                   fine.period, relax=0)
    assert abs(last.period - fresh.period) < 1e-8 * fresh.period
    assert abs(last.drift) < 1e-9 and abs(fresh.drift) < 1e-9
    m = fresh.multipliers
    lead = max((v for i, v in enumerate(m.values) if i not in m.trivial), key=abs)
    assert abs(abs(branch.leading(1)) - abs(lead)) < 1e-6


@pytest.mark.slow
def test_swing_held_at_a_period_is_the_swing_at_the_load_it_finds(scene, swing):
    """Held at a period 0.01 s longer, shooting finds a load; the plain shooting at that load
    (period free, same steps per period) returns that period to 1e-8.  The period tangent's
    dp/dT equals the central difference of two more held-period cycles (+- 2 ms) to 1e-4."""
    from rodstab.orbit.period_branch import at_period
    from rodstab.orbit.spatial import converge_spatial_cycle
    fine = swing.fine
    T1 = fine.period + 0.01
    held = at_period(scene, fine, "follower_density", T1, multipliers=False)
    p1 = held.shooting.load
    assert held.period == T1 and abs(p1 - 13.0) > 1e-3
    at = scene.with_values(**{"loads.follower_density": p1})
    free = converge_spatial_cycle(at, fine.nodes, fine.steps, held.shooting.state, T1 + 3e-3,
                                  relax=0, multipliers=False)
    assert abs(free.period - T1) < 1e-8 * T1
    h = 2e-3
    up, down = (at_period(scene, held, "follower_density", T1 + d, multipliers=False)
                for d in (h, -h))
    difference = (up.shooting.load - down.shooting.load) / (2 * h)
    assert abs(held.load_slope - difference) < 1e-4 * abs(difference)


def test_reflection_in_a_plane_through_the_chord_is_a_symmetry_of_the_3d_map(scene, swing):
    """For a state that is not symmetric (the swing turned by 0.3 rad, its rates scaled by 1.1),
    the map of the reflected state is the reflection of the map's end state, to 1e-9 of the
    state: an exact symmetry of the discrete equations, as the turn is."""
    from rodstab.orbit.period_map import ChordMirror
    fine = swing.fine
    pmap = PeriodMap(scene, fine.nodes, fine.steps, planar=False)
    x = ChordTurn(pmap).apply(fine.shooting.state, 0.3)
    x[pmap.nodes * pmap.nc:] *= 1.1
    mirror = ChordMirror(pmap, 0.4)
    a = pmap.advance(mirror.apply(x), fine.period)
    b = mirror.apply(pmap.advance(x, fine.period))
    assert np.max(np.abs(a - b)) < 1e-9 * np.max(np.abs(b))
    assert np.max(np.abs(mirror.apply(x) - x)) > 1e-2 * np.max(np.abs(x))


@pytest.fixture(scope="module")
def even_swing(scene, swing):
    """The fixture's swing on an even number of steps (its reflection is then on the grid)."""
    from rodstab.orbit.spatial import converge_spatial_cycle
    fine = swing.fine
    return converge_spatial_cycle(scene, fine.nodes, fine.steps + fine.steps % 2,
                                  fine.shooting.state, fine.period, relax=0)


def test_reflection_parity_squares_to_the_multiplier_and_is_exact_on_the_symmetries(
        scene, even_swing):
    """The swing's monodromy is (S dP(T/2))^2, so each Floquet vector's nu (the Rayleigh
    quotient of S dP(T/2)) squares to its multiplier; the phase's trivial vector keeps the
    half-period symmetry (nu = +1) and the turn's reverses it (nu = -1: a turn reflected is
    the opposite turn).  The references are the symmetries themselves, not the shooting."""
    from rodstab.orbit.period_map import ChordMirror
    from rodstab.orbit.spatial import reflection_parity
    c = even_swing
    m = c.multipliers
    lead = max((j for j in range(m.values.size) if j not in m.trivial),
               key=lambda j: abs(m.values[j]))
    assert abs(reflection_parity(scene, c, m.vectors[:, lead]) ** 2 - m.values[lead]) < 1e-6
    # the turn's direction exactly (the map commutes with the turn); the phase's only within
    # the trivial pair's plane, where Arnoldi's two vectors mix the double multiplier 1: the
    # half-period operator restricted to that plane has +1 and -1
    half = PeriodMap(scene, c.nodes, c.steps // 2, planar=False)
    generator = ChordTurn(half).generator(c.shooting.state)
    assert reflection_parity(scene, c, generator) == pytest.approx(-1.0, abs=1e-6)
    half.advance(c.shooting.state, 0.5 * c.period, linearise=True)
    V = np.real(m.vectors[:, list(m.trivial)])
    image = np.column_stack([ChordMirror(half, c.mirror_plane).apply(half.tangent(v))
                             for v in V.T])
    restricted = np.linalg.lstsq(V, image, rcond=None)[0]
    assert np.sort(np.linalg.eigvals(restricted).real) == pytest.approx([-1.0, 1.0], abs=1e-5)


def test_symmetric_swing_shot_on_half_its_period_is_the_swing(scene, even_swing):
    """The swing is its own reflection half a period later (a mirror plane, found to 1e-6).
    Shot on half the period in that form from a guess 1 % off, it is the cycle of the whole
    period: period to 1e-9, the leading multiplier (of the whole period, every component) to
    1e-6; held at a longer period, both forms find the same load to 1e-9."""
    from rodstab.orbit.period_branch import at_period
    from rodstab.orbit.spatial import converge_spatial_cycle
    c = even_swing
    plane = c.mirror_plane
    assert plane is not None
    sym = converge_spatial_cycle(scene, c.nodes, c.steps, c.shooting.state, 1.01 * c.period,
                                 relax=0, mirror=plane)
    assert abs(sym.period - c.period) < 1e-9 * c.period
    lead = lambda cy: max((v for i, v in enumerate(cy.multipliers.values)
                           if i not in cy.multipliers.trivial), key=abs)
    assert abs(lead(sym) - lead(c)) < 1e-6
    T1 = c.period + 0.01
    full = at_period(scene, c, "follower_density", T1, multipliers=False)
    half = at_period(scene, c, "follower_density", T1, mirror=plane, multipliers=False)
    assert abs(full.shooting.load - half.shooting.load) < 1e-9 * full.shooting.load
    assert abs(full.load_slope - half.load_slope) < 1e-5 * abs(full.load_slope)


@pytest.mark.slow
def test_swing_followed_with_its_reflection_equals_the_full_shooting(scene, even_swing):
    """From a symmetric swing, `follow_spatial_cycle` shoots on half the period; its cycle at
    13.3 N/m is the one the whole-period shooting finds there on the same steps (period to
    1e-8, the leading multiplier to 1e-6)."""
    from rodstab.orbit.spatial import converge_spatial_cycle, follow_spatial_cycle
    c = even_swing
    branch = follow_spatial_cycle(scene, c, "follower_density", [13.3])
    last = branch.cycles[-1]
    assert branch.stopped == "reached" and last.steps % 2 == 0 and last.mirror_plane is not None
    at = scene.with_values(**{"loads.follower_density": 13.3})
    fresh = converge_spatial_cycle(at, c.nodes, last.steps, last.shooting.state,
                                   1.01 * last.period, relax=0)
    assert abs(last.period - fresh.period) < 1e-8 * fresh.period
    lead = lambda cy: max((v for i, v in enumerate(cy.multipliers.values)
                           if i not in cy.multipliers.trivial), key=abs)
    assert abs(lead(last) - lead(fresh)) < 1e-6


@pytest.mark.slow
def test_continued_swing_is_the_swing_whole_period_shooting_finds_at_its_load(scene, even_swing):
    """`continue_spatial_cycle` follows the swing in its period up the load past 13.3 N/m (on
    half its period with its reflection, the load solved for at each period).  Its last cycle
    is the one whole-period shooting at the load it reached finds on the same steps, from a
    period 1 % off: period to 1e-8, the leading multiplier to 1e-6; the branch is stable
    throughout and reports no bifurcation."""
    from rodstab.orbit.spatial import converge_spatial_cycle
    from rodstab.orbit.spatial_continuation import continue_spatial_cycle
    res = continue_spatial_cycle(scene, even_swing, "follower_density", 13.3, check=False)
    last, p = res.branch.cycles[-1], res.branch.values[-1]
    assert res.stopped == "reached" and p >= 13.3 and res.bifurcations == []
    at = scene.with_values(**{"loads.follower_density": p})
    fresh = converge_spatial_cycle(at, last.nodes, last.steps, last.shooting.state,
                                   1.01 * last.period, relax=0)
    assert abs(last.period - fresh.period) < 1e-8 * fresh.period
    lead = lambda cy: max(cy.multipliers.nontrivial(), key=abs)
    assert abs(lead(last) - lead(fresh)) < 1e-6
    assert all(abs(res.branch.leading(k)) < 1.0 for k in range(len(res.branch.cycles)))


SWING_TOML = """
[prestress]
end_to_end = 0.5

[loads]
follower_density = 13.0

[drag]
law = "stokes"

[perturbation]
plane = "both"
"""


def test_orbit_spatial_refuses_a_free_end_in_one_line():
    import subprocess
    import sys
    proc = subprocess.run([sys.executable, "-m", "rodstab", "orbit", "cantilever_follower",
                           "--spatial", "--json"], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    assert "ends.right" in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


@pytest.mark.slow
def test_orbit_spatial_command_converges_the_swing(tmp_path, swing):
    """`rodstab orbit --spatial` on a scene file: the swing of the fixture (same numerics), with
    its outputs."""
    import json
    import subprocess
    import sys
    scene = tmp_path / "swing.toml"
    scene.write_text(SWING_TOML)
    proc = subprocess.run([sys.executable, "-m", "rodstab", "orbit", str(scene), "--spatial",
                           "--nodes", str(NODES), "--dt", str(0.4 / 30), "--t-end", "60",
                           "--no-check", "--json", "--out", str(tmp_path)],
                          capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert out["kind"] == "swing" and abs(out["drift"]) < 1e-10
    assert abs(out["period"] - swing.period) < 1e-9 * swing.period
    assert max(out["trivial_deviation"]) < 1e-8
    assert all(p.endswith((".npz", ".png")) for p in out["outputs"])


@pytest.mark.slow
def test_orbits_spatial_command_follows_the_swing_from_its_own_cycle(tmp_path, even_swing):
    """`rodstab orbits --spatial` on a scene file: its first point is the fixture's swing on
    even steps (same numerics: the command shoots an odd-step swing on one step more), in the
    half-period form; its branch goes up the load past --to, with the CSV and figure."""
    import json
    import subprocess
    import sys
    scene = tmp_path / "swing.toml"
    scene.write_text(SWING_TOML)
    proc = subprocess.run([sys.executable, "-m", "rodstab", "orbits", str(scene), "--spatial",
                           "--to", "13.2", "--nodes", str(NODES), "--dt", str(0.4 / 30),
                           "--t-end", "60", "--no-check", "--json", "--out", str(tmp_path)],
                          capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert {"param", "points", "bifurcations", "runtime_s"} <= set(out)
    first, last = out["points"][0], out["points"][-1]
    assert out["numerics"]["form"] == "half period, reflection"
    assert abs(first["period"] - even_swing.period) < 1e-8 * even_swing.period
    assert abs(first["value"] - 13.0) < 1e-8 and last["value"] >= 13.2
    assert out["stopped"] == "reached" and out["bifurcations"] == []
    assert sorted(p[-4:] for p in out["outputs"]) == [".csv", ".png"]


def test_orbit_spatial_says_when_the_run_stays_in_its_plane():
    """The shipped scene is disturbed in its plane only: its 3D run stays planar, and the
    command says so in one line instead of shooting a cycle that is not there."""
    import subprocess
    import sys
    proc = subprocess.run([sys.executable, "-m", "rodstab", "orbit", "prestressed_stokes",
                           "--spatial", "--nodes", "8", "--t-end", "2", "--json"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 3
    assert "stays in its plane" in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


@pytest.fixture(scope="module")
def modulated():
    """Past the swirl's loss of stability on 32 nodes (dt = 0.01 s): the swirl at 9 N/m (60 s
    from a 3D disturbance), the load raised to 11.5 N/m, 200 s more, and the cycle the run
    settles on shot with the turn from its last state; returns the run, the scene, the cycle."""
    from rodstab.orbit.spatial import converge_spatial_cycle
    quiet = dict(shear_midspan=False, closure=False)
    swirl = simulate(paper_scene(0.5, 9.0).with_values(**{"perturbation.plane": "both"}),
                     nodes=32, dt=0.01, t_end=60.0, planar=False,
                     record=RecordSpec(every=10 ** 6, **quiet))
    sc = paper_scene(0.5, 11.5).with_values(**{"perturbation.plane": "both"})
    L = sc.rod.length
    run = simulate(sc, nodes=32, dt=0.01, t_end=200.0, planar=False, initial=swirl.state,
                   record=RecordSpec(positions_at=(0.5 * L,), **quiet))
    t, mid = _second_half(run)
    period = _peak_period(t, np.hypot(mid[:, 0], mid[:, 1]))
    rate = np.polyfit(t, _azimuth(mid), 1)[0]
    steps = int(round(period / 0.01))
    pmap = PeriodMap(sc, 32, steps, planar=False)
    cycle = converge_spatial_cycle(sc, 32, steps, pmap.start(run.state, period), period,
                                   rate * period)
    return run, sc, cycle


@pytest.mark.slow
def test_the_modulated_swirl_is_a_relative_periodic_orbit_of_the_time_run(modulated):
    """The run swirls at a rate and a distance from the chord that oscillate. Shot with the
    drift as an unknown, that motion is a relative periodic orbit: it comes back turned by
    3.8797 rad after 1.59841 s. Its period against the interval of the run's maxima of the
    mid-span's distance from the chord (2.7e-5 measured), and its mean rate drift / T against
    the run's mean turning rate (2.0e-5), each to 1e-4 over the run's second half; the phase
    and the turn give two multipliers 1 to 1e-8 (3.5e-12)."""
    run, sc, cycle = modulated
    t, mid = _second_half(run)
    assert cycle.shooting.residual < 1e-9
    assert 1.0 < cycle.drift < 2 * np.pi - 1.0         # a net turn: not a swing
    radius = np.hypot(mid[:, 0], mid[:, 1])
    assert abs(_peak_period(t, radius) - cycle.period) < 1e-4 * cycle.period
    run_rate = np.polyfit(t, _azimuth(mid), 1)[0]
    assert abs(cycle.drift / cycle.period - run_rate) < 1e-4 * abs(run_rate)
    m = cycle.multipliers
    assert len(m.trivial) == 2
    assert max(abs(m.values[i] - 1.0) for i in m.trivial) < 1e-8


@pytest.mark.slow
def test_orbit_spatial_settled_from_a_lower_load_reaches_the_modulated_swirl(tmp_path, modulated):
    """Where the swing and the modulated swirl coexist (11.5 N/m on 32 nodes), `orbit --spatial
    --settle-from 9` settles at 9 N/m (the swirl) before the scene's load and so reaches the
    modulated swirl: its period against the interval of the fixture run's maxima of the
    mid-span's distance from the chord, and its mean rate against the run's, each to 1e-4 (the
    fixture's run, 60 s at 9 N/m then 200 s at 11.5 N/m, is independent of the command's)."""
    import json
    import subprocess
    import sys
    run, _, _ = modulated
    t, mid = _second_half(run)
    scene = tmp_path / "modulated.toml"
    scene.write_text(SWING_TOML.replace("13.0", "11.5"))
    proc = subprocess.run([sys.executable, "-m", "rodstab", "orbit", str(scene), "--spatial",
                           "--settle-from", "9", "--nodes", "32", "--dt", "0.01",
                           "--t-end", "100", "--no-check", "--json"],
                          capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert out["kind"] == "modulated swirl"
    assert out["settled_from"] == {"loads.follower_density": 9.0}
    assert abs(_peak_period(t, np.hypot(mid[:, 0], mid[:, 1])) - out["period"]) < \
        1e-4 * out["period"]
    run_rate = np.polyfit(t, _azimuth(mid), 1)[0]
    assert abs(out["drift"] / out["period"] - run_rate) < 1e-4 * abs(run_rate)


@pytest.mark.slow
def test_relaxed_refinement_is_the_finer_grids_modulated_swirl(modulated):
    """Where the resampled cycle is no start for shooting on a finer grid, `_relaxed` runs
    60 periods of that grid's map and shoots with the period and drift they show.  From the
    fixture's 32-node modulated swirl to 43 nodes (dt 0.0075 s): the period and mean rate of
    a 43-node time run of its own (the swirl at 9 N/m for 60 s, then 200 s at 11.5 N/m), each
    to 1e-4 over the run's second half."""
    from rodstab.orbit.spatial import _relaxed
    _, sc, cycle = modulated
    finer = _relaxed(sc, cycle, 4.0 / 3.0, False, None)
    assert finer.nodes == 43 and abs(finer.period / finer.steps - 0.0075) < 2e-4
    quiet = dict(shear_midspan=False, closure=False)
    swirl = simulate(paper_scene(0.5, 9.0).with_values(**{"perturbation.plane": "both"}),
                     nodes=43, dt=0.0075, t_end=60.0, planar=False,
                     record=RecordSpec(every=10 ** 6, **quiet))
    run = simulate(sc, nodes=43, dt=0.0075, t_end=200.0, planar=False, initial=swirl.state,
                   record=RecordSpec(positions_at=(0.5 * sc.rod.length,), **quiet))
    t, mid = _second_half(run)
    assert abs(_peak_period(t, np.hypot(mid[:, 0], mid[:, 1])) - finer.period) < \
        1e-4 * finer.period
    rate = np.polyfit(t, _azimuth(mid), 1)[0]
    assert abs(finer.drift / finer.period - rate) < 1e-4 * abs(rate)


def test_settle_from_without_spatial_is_refused_in_one_line():
    import subprocess
    import sys
    proc = subprocess.run([sys.executable, "-m", "rodstab", "orbit", "prestressed_stokes",
                           "--settle-from", "9", "--json"], capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 2
    assert "--settle-from" in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


def test_settle_from_with_an_unknown_key_names_it():
    scene = paper_scene(0.5, 11.5).with_values(**{"perturbation.plane": "both"})
    with pytest.raises(SceneError, match="loads.follower"):
        spatial_orbit(scene, nodes=8, settle_time=0.1, settle_from={"loads.follower": 9.0},
                      check=False)


@pytest.mark.slow
def test_modulated_swirl_multiplier_is_the_growth_of_a_perturbation(modulated):
    """A small perturbation along the leading non-trivial Floquet vector of R(-a) M, integrated
    by the nonlinear 3D map and turned back by the drift each period, shrinks by mu per
    period (a real multiplier near 0.94: the modulated swirl is stable, as the run says)."""
    _, sc, cycle = modulated
    mu, misfit = _growth_misfit(sc, cycle)
    assert abs(mu) < 1.0 and misfit < 0.01


def _periods_swinging(scene, cycle, load: float, period: float, steps: int, periods: int):
    """Iterate the 3D map from a cycle's state at another load for up to ``periods`` periods;
    the number of periods before the mid-span turns by more than pi about the chord in one
    period (it has left the swing for a swirl), or ``periods``."""
    from rodstab.orbit.spatial import _centrelines
    pmap = PeriodMap(scene.with_values(**{"loads.follower_density": load}), cycle.nodes, steps,
                     planar=False)
    x = cycle.shooting.state
    for k in range(periods):
        x = pmap.advance(x, period, keep_path=True)
        az = _azimuth(_centrelines(pmap, pmap.path)[:, cycle.nodes // 2])
        if abs(az[-1] - az[0]) > np.pi:
            return k
    return periods


def _turning_after(scene, cycle, x: np.ndarray, periods: int, last: int) -> float:
    """Iterate the 3D map at a cycle's load and numerics from x for ``periods`` of its periods;
    over the ``last`` of them, the range of the mid-span's azimuth about the chord (rad,
    continuous)."""
    from rodstab.orbit.spatial import _centrelines
    at = scene.with_values(**{"loads.follower_density": cycle.shooting.load})
    pmap = PeriodMap(at, cycle.nodes, cycle.steps, planar=False)
    mids = []
    for k in range(periods):
        x = pmap.advance(x, cycle.period, keep_path=True)
        if k >= periods - last:
            mids.append(_centrelines(pmap, pmap.path)[:, cycle.nodes // 2])
    return float(np.ptp(_azimuth(np.concatenate(mids))))


def _from_turned_rest(shape: np.ndarray, rest) -> float:
    """Largest node distance of a centreline from the planar rest state (`static_state`, in
    the (e1, e3) plane) turned about the chord (e3) to the azimuth that fits it best."""
    from rodstab.orbit.heteroclinic import turned_rest_distance
    return float(turned_rest_distance(shape[None], rest)[0][0]) * rest.max_deflection


@pytest.mark.slow
def test_swing_branch_past_its_fold_snakes_towards_a_pause_at_the_planar_rest_state(
        scene, even_swing):
    """Through its folds, the swing's branch (24 nodes, twice the fixture's steps, 60 cycles)
    turns at a minimum of the load, then at a maximum, then at a minimum again, each located
    to 1e-8, while its period grows and its cycles linger ever longer: the pause (slowest over
    fastest node speed) falls from fold to fold and to the branch's end, by more than 3 times
    in all (3.7 when written).  The reference is independent of the shooting: at its slowest
    instant the last cycle is the planar rest state of the statics solver at its load, turned
    about the chord, to 2 % of that state's deflection (0.93 %), less than half as far as the
    first fold's cycle at its slowest (3.8 %), against more than 10 % at its fastest (16 %).
    Between the first two folds the unstable swing is the edge between the swing and the swirl:
    a time run of the 3D map from either side of it ends on a different one."""
    from rodstab.orbit.spatial import converge_spatial_cycle
    from rodstab.orbit.spatial_continuation import continue_spatial_cycle
    from rodstab.sim.static import static_state
    c = even_swing
    start = converge_spatial_cycle(scene, c.nodes, 2 * c.steps, c.shooting.state, c.period,
                                   relax=0, mirror=c.mirror_plane, multipliers=False)
    res = continue_spatial_cycle(scene, start, "follower_density", 8.0, first_step=0.05,
                                 check=False)
    found = [b for b in res.bifurcations if b.kind == "fold"]
    assert [b.load_turn for b in found][:3] == ["minimum", "maximum", "minimum"], res.stopped
    assert all(b.located and b.residual < 1e-8 for b in found[:3])
    last = res.branch.cycles[-1]
    pauses = [b.cycle.pause for b in found[:3]] + [last.pause]
    assert all(a > b for a, b in zip(pauses, pauses[1:])) and pauses[-1] < pauses[0] / 3

    def from_rest(cycle, which):
        rest = static_state(paper_scene(0.5, cycle.shooting.load), nodes=cycle.nodes)
        j = which(cycle.node_speed())
        return _from_turned_rest(cycle.shapes[j], rest) / rest.max_deflection

    assert from_rest(last, np.argmin) < min(0.02, 0.5 * from_rest(found[0].cycle, np.argmin))
    assert from_rest(last, np.argmax) > 0.1
    # between the first two folds the unstable swing has one multiplier outside the circle;
    # pushed 1e-4 either way along its Floquet vector, the 3D map leaves it for the two
    # attractors it separates: the stable swing (the azimuth stays within a turn) and the
    # swirl (the azimuth runs on: 126 rad over the last 10 periods when written)
    between = [cy for cy in res.branch.cycles if found[0].period < cy.period < found[1].period]
    saddle = max(between, key=lambda cy: abs(max(cy.multipliers.nontrivial(), key=abs)))
    m = saddle.multipliers
    j = int(np.argmax([abs(v) if i not in m.trivial else 0 for i, v in enumerate(m.values)]))
    assert sorted(abs(v) for v in m.nontrivial())[-2] < 0.5 < 1.0 < abs(m.values[j])
    push = np.real(m.vectors[:, j]) / np.max(np.abs(m.vectors[:, j]))
    fates = [_turning_after(scene, saddle, saddle.shooting.state + sign * 1e-4 * push, 30, 10)
             for sign in (1.0, -1.0)]
    swing, swirl = sorted(fates)
    assert swing < 2 * np.pi and swirl > 10 * np.pi


@pytest.mark.slow
def test_swing_low_end_is_a_located_fold_inside_its_time_domain_bracket(scene, even_swing):
    """`continue_spatial_cycle` follows the swing in its period from 13 N/m down (24 nodes,
    twice the fixture's steps, held) to the fold of cycles where its load turns, located by
    secant iterations on dp/dT to 1e-8.  There a multiplier of the whole period is 1 (Arnoldi,
    independent of the slope) to 1e-2: with the steps held, dt = T / N moves with T, and the
    branch's fold is the map's own up to O(dt^2) (|mu - 1| falls 4.2 times when dt is halved,
    docs/orbits.md).  The time-domain bracket: from the branch's last cycle with |mu| < 0.9,
    the 3D map at the fold's step leaves the swing within 40 periods 0.005 N/m below the fold
    and keeps swinging for 40 periods 0.005 N/m above it.  The fold's error estimate (the
    branch again on 18 nodes, and on 3/4 of the steps) is within a factor 3 of its actual
    error, measured against the Richardson extrapolation of the 24-node fold and the 32-node
    one (4/3 of the steps too; second order in both)."""
    from rodstab.accuracy import REFINE
    from rodstab.orbit.cycle import resample
    from rodstab.orbit.spatial import converge_spatial_cycle
    from rodstab.orbit.spatial_continuation import continue_spatial_cycle
    c = even_swing
    start = converge_spatial_cycle(scene, c.nodes, 2 * c.steps, c.shooting.state, c.period,
                                   relax=0, mirror=c.mirror_plane, multipliers=False)
    res = continue_spatial_cycle(scene, start, "follower_density", 8.0, first_step=0.05,
                                 until_fold=1)
    assert res.stopped == "fold" and [b.kind for b in res.bifurcations] == ["fold"]
    fold = res.bifurcations[0]
    assert fold.located and fold.residual < 1e-8
    assert abs(fold.multiplier - 1.0) < 1e-2
    branch = res.branch
    stable = [k for k in range(len(branch.cycles)) if abs(branch.leading(k)) < 0.9]
    begin = branch.cycles[stable[-1]]
    steps, T = fold.cycle.steps, fold.period
    assert _periods_swinging(scene, begin, fold.value - 5e-3, T, steps, 40) < 40
    assert _periods_swinging(scene, begin, fold.value + 5e-3, T, steps, 40) == 40
    # the 32-node branch starts from the 24-node cycle near 11.5 N/m, resampled: nearer the
    # fold a resampled cycle is no start on the finer grid (docs/orbits.md)
    near = min(range(len(branch.cycles)), key=lambda j: abs(branch.values[j] - 11.5))
    c24 = branch.cycles[near]
    at = scene.with_values(**{"loads.follower_density": branch.values[near]})
    n, k = int(round(REFINE * c24.nodes)), int(round(REFINE * c24.steps))
    k += k % 2
    x = resample(PeriodMap(at, c24.nodes, c24.steps, planar=False), c24.shooting.state,
                 PeriodMap(at, n, k, planar=False))
    c32 = converge_spatial_cycle(at, n, k, x, c24.period, mirror=c24.mirror_plane,
                                 multipliers=False)
    finer = continue_spatial_cycle(at, c32, "follower_density", 8.0, first_step=0.05,
                                   until_fold=1, check=False)
    assert [b.kind for b in finer.bifurcations] == ["fold"], finer.stopped
    f32 = finer.bifurcations[0].value
    converged = f32 + (f32 - fold.value) / (REFINE ** 2 - 1.0)
    actual = abs(fold.value - converged)
    assert actual / 3 <= fold.error_estimate <= 3 * actual


@pytest.mark.slow
def test_modulated_swirl_high_end_fold_error_estimate_bounds_its_refined_error(modulated):
    """`continue_spatial_cycle` follows the modulated swirl (a relative periodic orbit: it
    comes back turned by its drift) in its period on 43 nodes, from the fixture's 32-node
    cycle carried to 11.4 N/m and resampled, up to the fold where it ends.  The fold is
    located on dp/dT, its Arnoldi multiplier is 1 to 1e-2, and its error estimate (the branch
    again on 32 nodes and on 3/4 of the steps) is within a factor 3 of its actual error,
    measured against the Richardson extrapolation of the 43-node fold and the 57-node one (node
    spacing 3/4 of 43's, 4/3 of the steps: second order in both)."""
    from rodstab.accuracy import REFINE
    from rodstab.orbit.spatial import _refined, follow_spatial_cycle
    from rodstab.orbit.spatial_continuation import continue_spatial_cycle
    _, sc, c32 = modulated
    down = follow_spatial_cycle(sc, c32, "follower_density", [11.45, 11.4])
    assert down.stopped == "reached"
    at = sc.with_values(**{"loads.follower_density": 11.4})
    c43 = _refined(at, down.cycles[-1], 43 / 32, False, None)
    res = continue_spatial_cycle(at, c43, "follower_density", 12.5, until_fold=1)
    assert res.stopped == "fold" and [b.kind for b in res.bifurcations] == ["fold"]
    fold = res.bifurcations[0]
    assert fold.located and abs(fold.multiplier - 1.0) < 1e-2
    assert abs(fold.cycle.drift) > 1.0                  # it turns: not a swing
    c57 = _refined(at, c43, 57 / 43, False, None, step_factor=REFINE)
    finer = continue_spatial_cycle(at, c57, "follower_density", 12.5, until_fold=1,
                                   check=False)
    assert [b.kind for b in finer.bifurcations] == ["fold"], finer.stopped
    f57 = finer.bifurcations[0].value
    converged = f57 + (f57 - fold.value) / (REFINE ** 2 - 1.0)
    actual = abs(fold.value - converged)
    assert actual / 3 <= fold.error_estimate <= 3 * actual
