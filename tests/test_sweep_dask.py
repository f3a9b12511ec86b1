"""The Dask path (optional extra, part of the test extra: never skipped): a LocalCluster on
loopback gives the local results exactly."""
import distributed  # noqa: F401  (fails, not skips, when the test extra is incomplete)
import pytest

from rodstab.sweep import DaskExecutor, LocalExecutor, run_sweep

SPEC = {"name": "dask", "quantity": "summary", "base": "prestressed_stokes",
        "scene": {"numerics": {"nodes": 16, "t_end": 1.0}},
        "axes": {"loads.follower_density": [4.0, 15.0], "prestress.end_to_end": [0.9, 0.7]}}


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  protocol="tcp", host="127.0.0.1", scheduler_port=0,
                                  dashboard_address=None) as c:
        yield c


def _numbers(result):
    return {k: v for k, v in result.items() if k != "runtime_s"}


def test_dask_equals_local(tmp_path, cluster):
    local = run_sweep(SPEC, tmp_path / "local", executor=LocalExecutor(2))
    # by address, as `rodstab sweep --scheduler ADDRESS` does
    dask = run_sweep(SPEC, tmp_path / "dask", scheduler=cluster.scheduler_address)
    assert dask.executor == "dask" and dask.computed == local.computed == 4
    for a, b in zip(local.points, dask.points):
        assert a.key == b.key and a.values == b.values
        assert _numbers(a.result) == _numbers(b.result)
    # below the fold (11.18 N/m at L_ee/L = 0.9) the rod stays near rest; past it, it moves
    amp = dask.column("amplitude")
    assert amp[2] > 100 * amp[0]


def test_dask_fills_a_local_store(tmp_path, cluster):
    """The store does not care where a point ran: a sweep half done locally ends on Dask."""
    half = {**SPEC, "axes": {"loads.follower_density": [4.0], "prestress.end_to_end": [0.9, 0.7]}}
    run_sweep(half, tmp_path, executor=LocalExecutor(2))
    with distributed.Client(cluster) as client:
        res = run_sweep(SPEC, tmp_path, executor=DaskExecutor(client=client))
    assert (res.from_store, res.computed) == (2, 2)


def test_cli_scheduler(tmp_path, cluster):
    import json
    from rodstab.cli import main
    spec = tmp_path / "d.json"
    spec.write_text(json.dumps(SPEC))
    assert main(["sweep", str(spec), "--scheduler", cluster.scheduler_address,
                 "--out", str(tmp_path / "o"), "--json", "--quiet"]) == 0
    local = run_sweep(SPEC, tmp_path / "o" / "store", executor=LocalExecutor(2))
    assert local.from_store == 4 and local.computed == 0
