"""The 3D state a filament selects above onset (`rodstab.studies.filaments3d`), against the
spectral Hopf frequency and the double-Hopf picture of Clarke, Hwang & Keaveny (PRF 2024)."""
import pytest

from rodstab.errors import SceneError
from rodstab.sim import simulate
from rodstab.studies.filaments import overdamped_rod
from rodstab.studies.filaments3d import onset, planar_cycle_stability, run_state


def test_overdamped_clamped_filament_whirls_at_the_hopf_frequency_just_above_onset():
    """Tip follower force, 1.1 x the spectral onset (37.695 EI/L^2), from a 3D disturbance:
    the filament settles into a whirl (a rigid rotation of a bent shape about its axis), not
    planar beating, turning at the Hopf frequency of the spectral module to 5 % (measured
    1.044 times it at 1.1 x onset, 32 nodes, 150 periods; the rate rises with the load).
    Planar beating is there, but unstable: its cycle's out-of-plane Floquet multiplier."""
    crit = onset("clamped-free, overdamped, tip follower")
    assert crit["kind"] == "hopf"
    run = run_state("clamped-free, overdamped, tip follower", 1.1, crit)
    assert run["motion"] == "whirling" and run["settled"]
    assert run["rotation_over_hopf"] == pytest.approx(1.0, abs=0.05)
    # the other solver: the planar beating cycle, converged by shooting, is unstable out of
    # its plane (leading out-of-plane Floquet multiplier 1.499), stable in it (0.250); its
    # trivial multipliers (the phase, the turn of the beating plane) are 1 to 1.4e-10
    cycle = planar_cycle_stability("clamped-free, overdamped, tip follower", 1.1, crit)
    assert cycle["out_of_plane_leading"] > 1.2 and cycle["in_plane_leading"] < 1.0
    assert cycle["trivial_deviation"] < 1e-8


def test_overdamped_3d_run_with_no_end_holding_the_spin_is_refused_in_one_line():
    """A ball joint and a free end, no mass: nothing resists a spin about the axis."""
    sc = overdamped_rod(50.0).with_values(**{"ends.left": "pinned"})
    with pytest.raises(SceneError, match="rod.mass_per_length.*spin"):
        simulate(sc, t_end=0.01, dt=0.001, nodes=16, planar=False)
