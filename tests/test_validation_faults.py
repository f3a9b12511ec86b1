"""A run that really diverges stops saying when and why, and writes what it computed."""
import json
import re
import os
import subprocess
import sys

import numpy as np

from rodstab.analysis import summary
from rodstab.scene import load_scene
from rodstab.sim import RecordSpec, simulate

# the paper's rod at 27 times its fold load, on a coarse grid with long steps and no numerical
# dissipation: Newton diverges within the first second, even on halved steps
DIVERGING = """
[prestress]
end_to_end = 0.9
[loads]
follower_density = 300.0
[drag]
law = "stokes"
[numerics]
nodes = 16
dt = 0.05
rho_inf = 1.0
t_end = 4.0
"""


def test_diverging_run_writes_its_partial_result(tmp_path):
    scene_path = tmp_path / "blowup.toml"
    scene_path.write_text(DIVERGING)
    out = tmp_path / "out"
    p = subprocess.run([sys.executable, "-m", "rodstab", "simulate", str(scene_path), "--json",
                        "--out", str(out)], capture_output=True, timeout=120,
                       env={**os.environ, "OPENBLAS_NUM_THREADS": "1"})
    err = p.stderr.decode()
    assert p.returncode == 3 and p.stdout == b""
    # one line: when (simulated time) and why (Newton diverged, at which iteration, residual)
    assert err.count("\n") == 1 and "Traceback" not in err
    assert "Newton diverged" in err
    t_fail = float(re.search(r"t = ([0-9.]+) s", err).group(1))
    saved = np.load(out / "blowup_partial.npz")
    meta = json.loads((out / "blowup_partial.json").read_text())
    assert (out / "blowup_partial.png").stat().st_size > 0
    t = saved["t"]
    # t = 0, 0.05, ... up to the last whole step before the one that failed (its halves too)
    done = int(np.floor(t_fail / 0.05 + 1e-9))
    assert done >= 2 and t.size == done + 1 and np.isclose(t[-1], 0.05 * done)
    assert np.all(np.isfinite(saved["state"])) and np.all(np.isfinite(saved["shear_midspan"]))
    assert np.isclose(meta["summary"]["t_end"], t[-1])
    # the independent reference: the same run stopped on purpose there gives these bits
    scene = load_scene(scene_path)
    ref = simulate(scene, t_end=float(t[-1]),
                   record=RecordSpec(every=1, positions_at=(4.0, 2.0, 6.0)))
    assert np.array_equal(ref.t, t)
    assert np.array_equal(ref.records["shear_midspan"], saved["shear_midspan"])
    assert np.array_equal(ref.records["positions"], saved["positions"])
    assert np.array_equal(ref.state, saved["state"])
    assert summary(ref)["amplitude"] == meta["summary"]["amplitude"]
