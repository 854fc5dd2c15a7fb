"""Seed ensembles: a target measured on the lattices of several placement seeds is their mean,
with its standard error; the seeds' runs go in parallel on the studies' Dask sweep, whose
cache keeps every run (``jobs.sweep.run_sweep``)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

SWEEP_CACHE = "runs"
"""The folder, under the calibration's cache, of the sweep entries of the runs that went on Dask
workers (an ensemble's, or any with ``workers`` > 1)."""


def mean_and_error(values) -> tuple[float, float]:
    """(mean, standard error of the mean) of one target's per-seed values: s/√n with the sample
    standard deviation s (n − 1 in its denominator); 0 for a single seed."""
    v = np.asarray(values, float)
    if v.size < 2:
        return float(v.mean()), 0.0
    return float(v.mean()), float(v.std(ddof=1) / np.sqrt(v.size))


def workers_for(count: int) -> int:
    """Dask workers for ``count`` runs: one a run, at most one a core."""
    return max(1, min(count, os.cpu_count() or 1))


def sweep_results(tests: list, cache: Path, cluster, keep_stopped: bool = False) -> tuple[list, int]:
    """Run the specs ``tests`` on ``cluster`` (a ``jobs.sweep.Cluster``, kept open across a
    fit's evaluations) by ``run_sweep`` (``keep_stopped`` as its), its entries under ``cache``;
    returns (per test, in order, its ``Result``, or for a failed run a ``ValueError`` naming it
    (its evaluation's error); the number computed rather than read from the cache).  A run that
    failed with an error of the code or the worker, not its own, raises ``WorkerFailure``."""
    from ..errors import WorkerFailure
    from ..io.results import Result
    from ..jobs.sweep import run_sweep

    records = run_sweep(tests, cache, cluster=cluster, keep_stopped=keep_stopped)
    out = []
    for r in records:
        if r.get("status") == "failed":
            where = f"seed {r['test'].seed}" if hasattr(r["test"], "seed") else "a run"
            if not r.get("run_error"):  # cached as the evaluation's failure, a rerun would read it back
                raise WorkerFailure(
                    f"the run of {where} failed on its worker with {r['error']}: an error of the code or the "
                    "worker, not of the run, so the evaluation is not cached; the same command computes it again"
                )
            out.append(ValueError(f"the run of {where} failed: {r['error']}"))
        else:
            out.append(Result.load(r["directory"]))
    computed = sum(r.get("status") != "cached" for r in records)
    return out, computed
