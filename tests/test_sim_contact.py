"""Self-contact: segment distances, and runs that stop when the rod reaches itself."""
import numpy as np
import pytest

from conftest import unit_rod
from rodstab.errors import SelfContactError
from rodstab.sim import RecordSpec, simulate, static_state
from rodstab.sim.contact import closest_approach, segment_distances


def test_segment_distances_closed_forms():
    p = np.array([[0.0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 0, 0]])
    q = np.array([[1.0, 0, 0], [1, 0, 0], [1, 0, 0], [1, 0, 0]])
    r = np.array([[0.0, 1, 0], [0.5, -1, 1], [2, 0, 0], [0.5, 0, 0]])
    s = np.array([[1.0, 1, 0], [0.5, 1, 1], [3, 0, 0], [0.5, 1, 0]])
    # parallel at 1; skew, crossing above at height 1; collinear, 1 apart end to end; touching
    assert segment_distances(p, q, r, s) == pytest.approx([1.0, 1.0, 1.0, 0.0], abs=1e-15)


def test_rest_state_passing_through_itself_is_refused():
    # at L_ee/L = 0.1 the clamped-clamped elastica crosses itself (its ends' lobes overlap)
    with pytest.raises(SelfContactError, match="rest state"):
        static_state(unit_rod(prestress={"end_to_end": 0.1}), nodes=65)
    clear = static_state(unit_rod(prestress={"end_to_end": 0.3}), nodes=65)
    pos = np.stack([clear.x, 0 * clear.x, clear.z], axis=1)
    assert closest_approach(pos, 1e-3, 1 / 64)[0] > 0.03     # its lobes stay 0.031 L apart


def test_run_stops_at_self_contact_and_keeps_what_it_computed():
    scene = unit_rod(prestress={"end_to_end": 0.3}, loads={"follower_density": 400.0},
                     drag={"law": "stokes", "Cn": 2.0}).with_values(**{"rod.diameter": 0.02})
    with pytest.raises(SelfContactError) as err:
        simulate(scene, nodes=65, dt=0.005, t_end=10.0, record=RecordSpec(every=10))
    exc = err.value
    part = exc.partial
    assert 0 < exc.time < 10.0 and exc.distance < 0.02
    assert part.t[-1] == pytest.approx(exc.time)               # the contact state is the last
    last = part.records["shapes"][-1]
    assert closest_approach(last, 0.02, 1 / 64)[0] == pytest.approx(exc.distance, rel=1e-12)
    # the same run told to ignore contact goes on through it
    through = simulate(scene, nodes=65, dt=0.005, t_end=exc.time + 0.05, contact="ignore",
                       record=RecordSpec(every=10))
    assert through.t[-1] > exc.time


def test_pruned_search_finds_the_pairs_the_full_one_does():
    # a helix of 3 turns: asked only for pairs closer than r, the k-d tree search returns the
    # full search's answer when some pair is that close, and a distance >= r when none is
    s = np.linspace(0.0, 1.0, 301)
    pos = np.stack([0.1 * np.cos(6 * np.pi * s), 0.1 * np.sin(6 * np.pi * s), 0.15 * s], axis=1)
    h = float(np.linalg.norm(pos[1] - pos[0]))
    for d in (1e-3, 2e-2):
        full = closest_approach(pos, d, h)
        assert closest_approach(pos, d, h, within=1.01 * full[0]) == full
        assert closest_approach(pos, d, h, within=0.99 * full[0])[0] >= 0.99 * full[0]
