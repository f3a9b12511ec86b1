"""A sweep killed mid-way (SIGKILL) and started again computes exactly the missing points."""
import json
import os
import signal
import subprocess
import sys
import time


from rodstab.sweep import Store, spec_from_dict
from rodstab.sweep.quantities import summary_quantity

# twelve time runs past the fold (about 0.3-0.4 s each at 16 nodes): long enough to kill mid-way
SPEC = """
name = "killme"
quantity = "summary"
base = "prestressed_stokes"
[scene]
numerics = { nodes = 16, t_end = 2.0 }
[axes]
"loads.follower_density" = [13.0, 14.0, 15.0, 16.0, 17.0, 18.0]
"drag.law" = ["stokes", "morrison"]
"""


def _snapshot(store: Store) -> dict:
    return {p.stem: (p.stat().st_mtime_ns, p.read_bytes()) for p in store.points.glob("*/*.json")}


def _run(spec, out, **kw):
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1"}
    return subprocess.Popen([sys.executable, "-m", "rodstab", "sweep", str(spec), "--out", str(out),
                             "--workers", "2", "--json", "--quiet"], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, **kw)


def test_killed_sweep_resumes_without_loss_or_repeat(tmp_path):
    spec_path = tmp_path / "killme.toml"
    spec_path.write_text(SPEC)
    out = tmp_path / "out"
    store = Store(out / "store")
    # own session: the kill takes the sweep and its worker processes together, as a shell's
    # job control would
    first = _run(spec_path, out, start_new_session=True)
    deadline = time.monotonic() + 60
    while len(_snapshot(store)) < 3:
        assert first.poll() is None, first.stderr.read().decode()
        assert time.monotonic() < deadline, "no point finished in 60 s"
        time.sleep(0.01)
    os.killpg(first.pid, signal.SIGKILL)
    first.wait()
    first.stdout.close()
    first.stderr.close()
    before = _snapshot(store)
    assert 3 <= len(before) < 12, "the sweep finished before it was killed: nothing was tested"

    second = _run(spec_path, out)
    stdout, stderr = second.communicate(timeout=120)
    assert second.returncode == 0, stderr.decode()
    summary = json.loads(stdout)
    after = _snapshot(store)

    # nothing lost: every point is in the store; nothing finished was redone or rewritten
    assert len(after) == 12 and summary["points"] == 12
    assert summary["from_store"] == len(before) and summary["computed"] == 12 - len(before)
    assert all(after[k] == v for k, v in before.items())
    events = store.events()
    resumed = [e for e in events if e[1] == second.pid]
    assert {e[3] for e in resumed if e[2] == "submit"} == set(after) - set(before)
    done = [e[3] for e in events if e[2] == "done"]
    assert len(done) == len(set(done))            # no point finished twice
    # the log line follows the point's file: a kill between the two leaves at most one stored
    # point without its line (the file is the truth; its record names the writing process)
    assert set(done) <= set(after) and len(set(after) - set(done)) <= 1
    assert set(after) - set(done) <= set(before)
    writers = {json.loads(v[1])["pid"] for v in after.values()}
    assert writers == {first.pid, second.pid}
    # and the results are the quantity's: two of them against direct calls
    points = spec_from_dict(__import__("tomllib").loads(SPEC)).expand()
    records = {k: json.loads(v[1]) for k, v in after.items()}
    by_values = {(r["scene"]["loads"]["follower_density"], r["scene"]["drag"]["law"]): r
                 for r in records.values()}
    for p in (points[0], points[-1]):
        direct = summary_quantity(p.scene, {})
        stored = by_values[(p.scene.loads.follower_density, p.scene.drag.law)]["result"]
        assert {k: v for k, v in direct.items() if k != "runtime_s"} == \
               {k: v for k, v in stored.items() if k != "runtime_s"}
