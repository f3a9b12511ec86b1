"""Every result type has one `to_dict()`: plain data that survives JSON with its numbers
(the reference is the object itself)."""
import json

import numpy as np

from conftest import unit_rod
from rodstab.scene import load_scene
from rodstab.sim import RecordSpec, simulate, static_state
from rodstab.stability import critical_load, spectrum


def roundtrip(obj) -> dict:
    return json.loads(json.dumps(obj.to_dict()))


def test_static_state_and_trajectory():
    scene = unit_rod(prestress={"end_to_end": 0.9})
    st = static_state(scene, 9)
    d = roundtrip(st)
    assert d["compression"] == st.compression and np.allclose(d["theta"], st.theta)
    traj = simulate(scene, t_end=0.05, dt=0.01, nodes=9, record=RecordSpec(positions_at=(0.5,)))
    d = roundtrip(traj)
    assert np.allclose(d["t"], traj.t) and d["settings"]["nodes"] == 9
    assert np.allclose(d["records"]["positions"], traj.records["positions"])


def test_spectrum_keeps_complex_eigenvalues_as_pairs():
    sp = spectrum(load_scene("beck"), N=16)
    d = roundtrip(sp)
    lam = np.asarray(d["eigenvalues"])
    assert lam.shape[-1] == 2
    assert np.allclose(lam[..., 0] + 1j * lam[..., 1], sp.eigenvalues)


def test_critical_point():
    cp = critical_load(load_scene("beck"), N=24)
    d = roundtrip(cp)
    assert d["value"] == cp.value and d["kind"] == cp.kind
