"""Faults in a sweep: a Dask worker killed in the middle of a two-worker sweep does not lose a
result, and the cache holds only complete entries."""

import os
import signal
import threading
import time

import pytest
from helpers import tiny_lattice_run

from cslbench.jobs.sweep import entry_is_complete, sweep_options
from cslbench.spec import LatticeTest


@pytest.mark.slow  # two worker processes, each importing JAX: about a minute
def test_a_killed_worker_loses_no_result(tmp_path):
    from dask.distributed import Client, LocalCluster

    runs = [tiny_lattice_run(rate=r, steps=4) for r in (1e-3, 2e-3, 3e-3, 4e-3)]
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
    killed = []

    def kill_one_worker():
        with Client(cluster) as client:
            deadline = time.monotonic() + 120
            while time.monotonic() < deadline:  # wait until a worker is busy, then kill it
                busy = [w for w, tasks in client.processing().items() if tasks]
                if busy:
                    pid = client.run(os.getpid, workers=[busy[0]])[busy[0]]
                    time.sleep(2.0)
                    os.kill(pid, signal.SIGKILL)
                    killed.append(pid)
                    return
                time.sleep(0.2)

    try:
        killer = threading.Thread(target=kill_one_worker)
        killer.start()
        records = sweep_options(LatticeTest, runs, tmp_path / "cache", scheduler=cluster.scheduler_address)
        killer.join()
    finally:
        cluster.close()
    assert killed, "no worker was killed: the test did not test"
    assert [r["status"] for r in records] == ["done"] * len(runs), records
    for rec in records:
        assert entry_is_complete(rec["directory"])
    assert not list((tmp_path / "cache").glob("*.partial"))  # nothing half-written left behind
