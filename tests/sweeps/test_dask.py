"""The Dask executor, against a LocalCluster of two worker processes on 127.0.0.1, gives
the same rows as the local processes."""

from __future__ import annotations

import pytest

from evdiff.sweeps import DaskExecutor, Sweep
from evdiff.sweeps.runner import METRIC_COLUMNS

pytest.importorskip("distributed")


@pytest.fixture(scope="module")
def cluster():
    from evdiff.sweeps.executors import local_cluster

    with local_cluster(2) as c:
        yield c


def test_dask_equals_processes(tiny_spec, tmp_path, cluster):
    spec = tiny_spec(grid={"scenario.amplitude_rad": [0.05, 0.1, 0.7], "controller.side_slip.ki_per_s": [2.0, 4.0]},
                     chunk_size=3)
    sw = Sweep(spec)
    ref = sw.run(tmp_path / "processes", executor="processes", workers=2)
    with DaskExecutor(address=cluster.scheduler_address) as ex:
        assert ex.workers == 2 and "127.0.0.1" in cluster.scheduler_address
        got = sw.run(tmp_path / "dask", executor=ex)
    assert sw.summary.computed == 12 and sw.summary.chunks == 4 and sw.summary.lost == 0
    assert sw.summary.executor.startswith("dask")
    cols = ["run_id", "controller", *sw.resolved.columns.values(), *METRIC_COLUMNS, "error"]
    assert got[cols].equals(ref[cols])
    assert got["error"].notna().sum() == 4  # the 0.7 rad runs, recorded on the cluster too


def test_dask_local_cluster_started_by_the_executor(tiny_spec, tmp_path):
    """executor='dask' without an address starts (and stops) its own LocalCluster on
    loopback."""
    spec = tiny_spec(controllers=["equal-torque"], grid={"scenario.amplitude_rad": [0.05, 0.1]})
    sw = Sweep(spec)
    df = sw.run(tmp_path / "out", executor="dask", workers=1)
    assert len(df) == 2 and df["error"].isna().all() and sw.summary.computed == 2


def _malloc_trim_threshold():
    import os

    return os.environ.get("MALLOC_TRIM_THRESHOLD_")


def test_local_cluster_workers_keep_glibc_memory_defaults(cluster):
    """Dask's MALLOC_TRIM_THRESHOLD_ would make every run's log a fresh mmap (page faults
    each run); evdiff's LocalCluster starts its workers without it."""
    from distributed import Client

    with Client(cluster, set_as_default=False) as client:
        seen = client.run(_malloc_trim_threshold)
    assert len(seen) == 2 and all(v is None for v in seen.values())


def test_a_run_that_kills_its_dask_worker_is_stored_as_failed(tiny_spec, tmp_path, cluster):
    """In one chunk, a healthy run and one that SIGKILLs its Dask worker: the healthy one
    is stored with its metrics, the other as failed (WorkerLost, from Dask's
    KilledWorker), and the cluster's nanny brings the worker back."""
    spec = tiny_spec(controllers=["sweep_test_controllers:KillsItsWorker"], chunk_size=2,
                     grid={"controller.kill": [False, True]})
    sw = Sweep(spec, allow_import=True)
    with DaskExecutor(address=cluster.scheduler_address) as ex:
        df = sw.run(tmp_path / "dask", executor=ex).set_index("controller.kill")
    assert sw.summary.worker_lost == 1 and sw.summary.computed == 2 and sw.summary.lost == 0
    assert df.loc[True, "error"].startswith("WorkerLost") and "KilledWorker" in df.loc[True, "error"]
    assert df["error"].isna().loc[False]
    assert df.loc[False, "e_beta"] > 0
