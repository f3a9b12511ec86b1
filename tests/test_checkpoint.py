"""Checkpoints: a resumed run is the uninterrupted run bit for bit; same inputs, same bits."""
import numpy as np
import pytest

from rodstab.errors import RodstabError
from rodstab.scene import load_scene
from rodstab.sim import RecordSpec, simulate
from rodstab.sim.checkpoint import load_checkpoint
from rodstab.scene import SCENES_DIR

RECORD = RecordSpec(positions_at=(4.0,), shapes_at=(0.3, 0.95), energy=True, out_of_plane=True)
KW = dict(t_end=1.0, nodes=16, dt=0.01, record=RECORD)


@pytest.fixture(scope="module")
def beating():
    """The paper's rod past the fold (large-amplitude motion from t = 0: Newton works hard)."""
    return load_scene(SCENES_DIR / "prestressed_stokes.toml")


def _same(a, b):
    assert np.array_equal(a.t, b.t)
    assert a.records.keys() == b.records.keys()
    for k in a.records:
        assert np.array_equal(a.records[k], b.records[k]), k
    assert np.array_equal(a.state, b.state)
    assert a.stats == b.stats


class _Killed(Exception):
    pass


def _kill_at(fraction):
    def progress(frac):
        if frac >= fraction:
            raise _Killed
    return progress


def test_resume_after_interruption_is_bit_identical(beating, tmp_path):
    ck = tmp_path / "run.npz"
    whole = simulate(beating, checkpoint_every=0.25, checkpoint_path=tmp_path / "w.npz", **KW)
    # the same run, stopped at 60 % (after the checkpoint at t = 0.5 s, before the next one)
    with pytest.raises(_Killed):
        simulate(beating, checkpoint_every=0.25, checkpoint_path=ck, progress=_kill_at(0.6), **KW)
    assert load_checkpoint(ck).step == 50
    resumed = simulate(beating, checkpoint_every=0.25, checkpoint_path=ck, resume_from=ck, **KW)
    assert resumed.settings["resumed_from_step"] == 50
    _same(whole, resumed)
    # resumed again from the last checkpoint (t = 0.75 s): still the same bits
    assert load_checkpoint(ck).step == 75
    _same(whole, simulate(beating, checkpoint_every=0.25, checkpoint_path=tmp_path / "x.npz",
                          resume_from=ck, **KW))


def test_same_inputs_same_bits_and_checkpoints_cost_only_tolerance(beating, tmp_path):
    a = simulate(beating, **KW)
    b = simulate(beating, **KW)
    _same(a, b)
    # a run with checkpoints refactors after each: the converged states agree to the Newton
    # tolerance (1e-10 on the scaled residual), not beyond
    c = simulate(beating, checkpoint_every=0.1, checkpoint_path=tmp_path / "c.npz", **KW)
    assert c.stats["factorizations"] >= a.stats["factorizations"]
    x_a, x_c = a.records["positions"], c.records["positions"]
    assert np.max(np.abs(x_a - x_c)) < 1e-9 * beating.rod.length
    assert np.max(np.abs(a.records["shear_midspan"] - c.records["shear_midspan"])) < 1e-8


def test_extend_a_finished_run(beating, tmp_path):
    """t_end is not in the fingerprint: a run resumed with a later t_end goes on."""
    ck = tmp_path / "e.npz"
    whole = simulate(beating, checkpoint_every=0.2, checkpoint_path=tmp_path / "w.npz", **KW)
    short = {**KW, "t_end": 0.5}
    simulate(beating, checkpoint_every=0.2, checkpoint_path=ck, **short)
    assert load_checkpoint(ck).step == 40     # the last checkpoint before the end (t = 0.4 s)
    _same(whole, simulate(beating, checkpoint_every=0.2, checkpoint_path=ck, resume_from=ck, **KW))


def test_3d_run_with_a_turning_left_end(tmp_path):
    """More stepper state: a pinned-free rod in 3D, whose left-end frame and position move."""
    from rodstab.scene import scene_from_dict
    sc = scene_from_dict({"rod": {"length": 1.0, "bending_stiffness": 1.0, "mass_per_length": 1.0,
                                  "diameter": 1e-3},
                          "ends": {"left": "pinned", "right": "free"},
                          "perturbation": {"plane": "both", "amplitude": 1e-2}})
    kw = dict(t_end=0.2, nodes=12, dt=0.005, record=RECORD)
    whole = simulate(sc, checkpoint_every=0.05, checkpoint_path=tmp_path / "w.npz", **kw)
    assert not whole.settings["planar"]
    with pytest.raises(_Killed):
        simulate(sc, checkpoint_every=0.05, checkpoint_path=tmp_path / "k.npz",
                 progress=_kill_at(0.7), **kw)
    ck = load_checkpoint(tmp_path / "k.npz")
    assert ck.step == 20 and not np.array_equal(ck.frame0, np.eye(3))   # the pinned end turned
    _same(whole, simulate(sc, checkpoint_every=0.05, checkpoint_path=tmp_path / "k.npz",
                          resume_from=tmp_path / "k.npz", **kw))


def test_resume_refuses_other_inputs(beating, tmp_path):
    ck = tmp_path / "r.npz"
    simulate(beating, checkpoint_every=0.1, checkpoint_path=ck, **{**KW, "t_end": 0.3})
    other = beating.with_values(**{"loads.follower_density": 14.0})
    with pytest.raises(RodstabError, match="other inputs"):
        simulate(other, resume_from=ck, **KW)
    with pytest.raises(RodstabError, match="other inputs"):
        simulate(beating, resume_from=ck, **{**KW, "dt": 0.005})
    with pytest.raises(RodstabError, match="cannot read"):
        simulate(beating, resume_from=tmp_path / "missing.npz", **KW)
