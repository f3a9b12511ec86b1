"""Connections from the planar rest state to its turned copies (the paper's rod at L_ee/L = 0.5,
Stokes drag, 3D).

The splitting function is a projection on the rest state's left unstable eigenvector; the
references here are not: the rod's positions in longer time runs (which way it turns after
the approach, and how close to the turned rest state it comes, measured node by node) and the
start's amplitude, on which a connection of the discrete equations cannot depend.
"""
import numpy as np
import pytest

from rodstab.errors import NothingFound
from rodstab.orbit.heteroclinic import locate_connection, motion_from_rest, splitting
from rodstab.studies.common import paper_scene


def _scene(load: float):
    return paper_scene(0.5, load).with_values(**{"perturbation.plane": "both"})


def _azimuth_after(scene, nodes: int, dt: float, t_end: float, eps: float = 1e-5):
    """A run from the rest state along its unstable mode: the centrelines' best-fit azimuth
    of the turned rest state (continuous) and their distance from it."""
    m = motion_from_rest(scene, nodes, dt, eps=eps, t_end=t_end)
    return m["t"], m["azimuth"], m["distance"]


@pytest.mark.parametrize("load", [11.3, 11.9])
def test_the_splitting_sign_says_which_way_the_rod_leaves_the_turned_rest_state(load):
    """On 18 nodes (dt = 0.0133 s) the connection lies between 11.3 and 11.9 N/m.  Where the
    splitting is positive the rod turns on past the copy it approached (the azimuth passes it
    by more than a quarter turn, in the sense of the swing just made); where negative it
    turns back (the azimuth falls below the copy's by more than a quarter turn)."""
    nodes, dt = 18, 0.4 / 30
    sc = _scene(load)
    sp = splitting(sc, nodes, dt)
    t, phi, _ = _azimuth_after(sc, nodes, dt, sp.time + 4.0)
    later = phi[t > sp.time]
    sense = np.sign(sp.turn)
    if sp.value > 0:
        assert np.max(sense * (later - sp.turn)) > np.pi / 2
    else:
        assert np.min(sense * (later - sp.turn)) < -np.pi / 2
    assert (load < 11.5) == (sp.value > 0)


def test_a_connection_needs_a_saddle():
    """Below the drift load (7.1991 N/m) the planar rest state has no growing out-of-plane
    mode, and the search says so in one line."""
    with pytest.raises(NothingFound, match="growing real out-of-plane modes"):
        splitting(_scene(6.0), 18, 0.4 / 30)


@pytest.mark.slow
def test_located_connection_lands_on_the_turned_rest_state_for_any_start_amplitude():
    """On 24 nodes with dt = 0.01 s the splitting vanishes at 11.16712 N/m (when written).
    There the run from the rest state comes within 1e-4 of its deflection of the rest state
    turned by about 3.85 rad, node by node, while 1e-3 N/m to either side it stays more than
    10 times as far; and a start ten times larger along the mode finds the same load to
    1e-6 N/m (a connection of the discrete equations does not depend on the start)."""
    nodes, dt = 24, 0.01
    found = locate_connection(_scene(11.1), "follower_density", (11.10, 11.17), nodes=nodes,
                              dt=dt)
    assert 3.5 < found.turn < 4.2
    gaps = []
    for shift in (0.0, -1e-3, 1e-3):
        _, _, dist = _azimuth_after(_scene(found.load + shift), nodes, dt, found.time + 0.5)
        gaps.append(float(np.min(dist[dist.size // 2:])))
    assert gaps[0] < 1e-4 and min(gaps[1:]) > 10 * gaps[0]
    bigger = locate_connection(_scene(11.1), "follower_density", (11.10, 11.17), nodes=nodes,
                               dt=dt, eps=1e-4)
    assert abs(bigger.load - found.load) < 1e-6


def test_connection_command_refuses_a_rod_without_the_turn_in_one_line():
    import subprocess
    import sys
    proc = subprocess.run([sys.executable, "-m", "rodstab", "connection", "cantilever_follower",
                           "--between", "1", "2", "--no-check", "--json"],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    assert "ends.right" in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


@pytest.mark.slow
def test_connection_command_locates_it_with_its_figure(tmp_path):
    """`rodstab connection --no-check` on a scene file (18 nodes, dt = 0.0133 s): the load
    lies inside the bracket; the run there comes back within 1e-4 of the deflection of the
    rest state turned by more than 3 rad (node by node, from positions: 5e-5 when written);
    the CSV has every splitting run and the figure is written."""
    import json
    import subprocess
    import sys
    scene = tmp_path / "snake.toml"
    scene.write_text('[prestress]\nend_to_end = 0.5\n[loads]\nfollower_density = 11.5\n'
                     '[drag]\nlaw = "stokes"\n[perturbation]\nplane = "both"\n')
    dt = 0.4 / 30
    proc = subprocess.run([sys.executable, "-m", "rodstab", "connection", str(scene),
                           "--between", "11.55", "11.6", "--nodes", "18", "--dt", str(dt),
                           "--no-check", "--json", "--out", str(tmp_path)],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert 11.55 < out["load"] < 11.6 and out["turn"] > 3.0
    m = motion_from_rest(_scene(out["load"]), 18, dt)
    after = m["t"] > out["time"] - 1.0
    assert np.min(m["distance"][after]) < 1e-4
    csv, png = sorted(out["outputs"])
    assert np.loadtxt(csv, delimiter=",", skiprows=1).shape == (len(out["evaluations"]), 5)
    assert png.endswith(".png")
