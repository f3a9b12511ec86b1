"""Rest states kept under a follower load (a rod not free to turn about its chord): their first
loss of stability along the load (`rodstab.sim.critical3d.loaded_critical_load`, Chebyshev),
against the spectral out-of-plane module on a planar state, against the simulator's grids at
a fold, and against 3D time runs on either side of the fold of a twisted anisotropic rod."""
import numpy as np
import pytest

from rodstab.motion import classify_motion
from rodstab.sim import RecordSpec, simulate
from rodstab.sim.critical3d import loaded_critical_load, spatial_critical_load
from rodstab.stability.outofplane import critical_load_3d
from rodstab.studies.common import paper_scene


def section(scene, i2_over_i1):
    return scene.with_values(**{"rod.I2": i2_over_i1 * scene.rod.I1})


def test_loaded_branch_on_a_planar_state_meets_the_spectral_critical_load():
    """I2 = 0.8 I1 at L_ee/L = 0.35: the softer axis bends in the plane, so the rod rests
    planar, and loses stability out of its plane in a Hopf pair.  Followed along the load by
    the Chebyshev 3D statics with the Chebyshev 3D pencil (degrees raised to rtol 1e-8), the
    load and frequency meet the Chebyshev out-of-plane module, a planar base state with its
    deflated out-of-plane operators (an independent formulation and code), to 1e-9 (measured
    2.4e-12 in the load), within the reported estimate."""
    sc = section(paper_scene(0.35, 0.0), 0.8)
    spectral = critical_load_3d(sc)
    found = loaded_critical_load(sc)
    assert spectral.kind == found.kind == "hopf"
    assert found.value == pytest.approx(spectral.value, rel=1e-9)
    assert found.frequency == pytest.approx(spectral.frequency, rel=1e-9)
    assert abs(found.value - spectral.value) <= found.error_estimate + 1e-12 * found.value
    assert found.error_estimate < 1e-8 * found.value and not found.note


def test_fold_of_a_turned_anisotropic_state_from_both_discretisations():
    """I2 = 1.2 I1 at L_ee/L = 0.35: the rod rests out of its plane, turned toward the softer
    axis, and its loaded branch folds.  The simulator's box scheme on 33 and 65 points (its own
    pseudo-arclength continuation and statics) approaches the Chebyshev fold at O(h^2): the
    error ratio between the grids is 4 within 0.5 (measured 4.2; the grids are 6.8 % and 1.6 %
    off), and their Richardson value lies within 2e-3 of it (measured 1.1e-3)."""
    from rodstab.sim.loaded3d import loaded_branch_critical
    sc = section(paper_scene(0.35, 0.0), 1.2)
    cheb = loaded_critical_load(sc)
    assert cheb.kind == "fold" and cheb.error_estimate < 1e-8 * cheb.value
    coarse = loaded_branch_critical(sc, 33, quiet_below=1e9)
    fine = loaded_branch_critical(sc, 65, quiet_below=1e9, coarser=coarse["rest"])
    assert coarse["kind"] == fine["kind"] == "fold"
    ratio = (coarse["value"] - cheb.value) / (fine["value"] - cheb.value)
    assert 3.5 < ratio < 4.5
    assert (4 * fine["value"] - coarse["value"]) / 3 == pytest.approx(cheb.value, rel=2e-3)


def test_twisted_anisotropic_rod_rests_below_its_fold_and_turns_past_it():
    """Half a turn at L_ee/L = 0.9 with I2 = 0.7 I1: the section resists the turn that a
    follower load drives, so the rod keeps a rest state under load, up to a fold of the loaded
    branch (1.35755508 N/m, `critical` on the twisted rod).  3D time runs on 33 points: at 0.96 of
    the fold the rod comes to rest; at 1.07 of it the rod turns about its chord (a swirl, net
    turn over 1 rad in 40 s).  `static` past the fold says there is no rest state."""
    from rodstab.accuracy import rest_state
    from rodstab.sim.static3d import NoRestState
    sc = section(paper_scene(0.9, 0.0).with_values(**{"prestress.twist": 0.5}), 0.7)
    cp = spatial_critical_load(sc.with_values(**{"loads.follower_density": 1.0}),
                               "follower_density")
    assert cp.kind == "fold" and cp.error_estimate < 1e-8 * cp.value and cp.converged
    L = sc.rod.length
    motions = {}
    for factor in (0.96, 1.07):
        loaded = sc.with_values(**{"loads.follower_density": factor * cp.value})
        run = simulate(loaded, t_end=40.0, dt=0.02, nodes=33, planar=False,
                       record=RecordSpec(every=5, shear_midspan=False, closure=False,
                                         positions_at=(0.5 * L, 0.25 * L, 0.75 * L)))
        mid = run.records["positions"][:, 0]
        turn = np.unwrap(np.arctan2(mid[:, 1], mid[:, 0]))
        motions[factor] = (classify_motion(run.t, run.records["positions"], L).label,
                           abs(turn[-1] - turn[0]))
    assert motions[0.96][0] == "rest" and motions[0.96][1] < 0.05
    assert motions[1.07][0] in ("whirling", "swirling") and motions[1.07][1] > 1.0
    with pytest.raises(NoRestState, match="fold"):
        rest_state(sc.with_values(**{"loads.follower_density": 1.07 * cp.value}))
