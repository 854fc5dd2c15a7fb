"""Sweeps of independent tests on Dask, cached on disk by their specs' canonical form.

A study is a list of tests, each a spec (``cslbench.spec``: a ``LatticeTest``, a
``LatticeCreepTest``, …).  ``run_sweep`` computes the ones whose cache entry is missing, on a
Dask cluster (an in-process ``LocalCluster`` by default, or the scheduler at ``scheduler``),
and returns one record per test: the test, ``status`` ("cached", "done" or "failed"), its
cache directory (``results.csv``, ``meta.json``, ``spec.toml``, …), and for failures the error
and traceback.  A failed run never stops the others; an interrupted or extended sweep only
computes what is missing.  The key is the hash of the spec's TOML (``spec.spec_text``): the
test itself, every parameter value as run, not the words that asked for it.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import traceback
from pathlib import Path

from ..scheduler import SCHEDULER_TIMEOUT_S, check_scheduler

CACHE_VERSION = 3
"""Bumped when a change of the code makes old cache entries wrong (3: keyed by the spec)."""
RETRIES = 2
"""Times a run is tried again after its worker died (a run that raises is reported, not retried)."""


def cache_key(test, keep_stopped: bool = False) -> str:
    """sha256 (16 hex digits) of the test's spec text (``test.toml()``) and ``CACHE_VERSION``,
    of its integrator's revision where above 1 (``test.revisions()``) and of ``keep_stopped``
    where it is set (``run_sweep``)."""
    return _key_of(test.toml(), keep_stopped, test.revisions())


def _key_of(spec: str, keep_stopped: bool = False, revisions=None) -> str:
    # each only where set: the keys of every other sweep stay as they were
    body = {
        "spec": spec,
        "version": CACHE_VERSION,
        **({"keep_stopped": True} if keep_stopped else {}),
        **({"revisions": revisions} if revisions else {}),
    }
    return hashlib.sha256(json.dumps(body, sort_keys=True).encode()).hexdigest()[:16]


def _call(text: str, directory: str, keep_stopped: bool = False) -> dict:
    """Run the test of the spec ``text`` into ``directory`` (written atomically: a temporary
    dir renamed at the end, so a killed run leaves no half entry).  Runs on a worker: the spec
    travels as its text, which is what the key hashes.  ``keep_stopped``: a lattice run that
    finds no equilibrium within its cut-backs is kept with its rows so far (``meta.json``'s
    "stopped" says why), not reported as failed."""
    from ..jobs.tests import run_test
    from ..spec import spec_from_text

    final = Path(directory)
    tmp = final.with_name(final.name + ".partial")
    shutil.rmtree(tmp, ignore_errors=True)
    try:
        run_test(spec_from_text(text, f"the cached spec {final.name}"), out=tmp, keep_stopped=keep_stopped)
    except Exception as err:  # reported per run, the sweep goes on
        from integrators.errors import IntegrationError

        shutil.rmtree(tmp, ignore_errors=True)
        return {
            "status": "failed",
            "error": f"{type(err).__name__}: {err}",
            "traceback": traceback.format_exc(),
            # the run's own failure (its inputs, its physics), which the same run would repeat;
            # anything else is the code's or the worker's (a version skew, a missing module)
            "run_error": isinstance(err, (ValueError, IntegrationError)),
        }
    (tmp / CHECKSUMS).write_text(json.dumps(_checksums(tmp), indent=1, sort_keys=True) + "\n")
    shutil.rmtree(final, ignore_errors=True)
    tmp.rename(final)
    return {"status": "done"}


CHECKSUMS = "checksums.json"
"""sha256 of every file of a cache entry, written last: an entry whose files do not match it
(truncated, corrupted, half copied) is computed again."""


def _checksums(directory: Path) -> dict:
    return {
        p.relative_to(directory).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(directory.rglob("*"))
        if p.is_file() and p.name != CHECKSUMS
    }


def entry_is_complete(directory) -> bool:
    """True if the cache entry has its checksums and every file matches them."""
    d = Path(directory)
    try:
        expected = json.loads((d / CHECKSUMS).read_text())
    except (OSError, ValueError):
        return False
    return expected == _checksums(d)


def check_params(params) -> None:
    """Build the runs' parameter set once, before any run: a bad file, an unknown field or a
    value out of range is the caller's ``ValueError`` at once, not a failure of every run."""
    import materials

    from .. import registry

    materials.parameter_set(params, sections=registry.law_sections())


class Cluster:
    """A Dask client kept for several sweeps (a calibration's evaluations): its workers, their
    compiled steps and their placed lattices are paid for once, not per sweep.  Started at the
    first sweep that has work (``client()``), closed by ``close()`` or on leaving a ``with``
    block, after which it cannot be used again.  ``scheduler``: address of a running Dask
    scheduler (``tcp://host:8786``); None starts a local cluster of ``workers`` single-threaded
    workers (``processes=False``: threads in this process, cheaper to start, for small sweeps
    and tests)."""

    def __init__(self, *, scheduler: str | None = None, workers: int = 1, processes: bool = True):
        from .. import cli_checks
        from ..constants import MAX_WORKERS, WORKERS_WHY

        cli_checks.count("workers", workers, maximum=MAX_WORKERS, why=WORKERS_WHY)
        self.scheduler, self.workers, self.processes = scheduler, workers, processes
        self._cluster = self._client = None
        self._closed = False

    def client(self):
        """The client, the cluster started on the first call."""
        if self._closed:
            raise RuntimeError("this Cluster was closed: start another (Cluster(...)) for more sweeps")
        if self._client is None:
            from dask.distributed import Client, LocalCluster

            # the workers' semaphores are the resource tracker's to clean, not the user's to read of
            os.environ.setdefault("PYTHONWARNINGS", "ignore::UserWarning:multiprocessing.resource_tracker")
            check_scheduler(self.scheduler, "scheduler")
            if self.scheduler is None:
                # worker processes ignore SIGINT from their start (jobs.worker_setup)
                preload = {"preload": ["cslbench.jobs.worker_setup"]} if self.processes else {}
                try:
                    self._cluster = LocalCluster(
                        n_workers=self.workers,
                        threads_per_worker=1,
                        processes=self.processes,
                        # the scheduler's HTTP server on a free port (with None it still takes
                        # 8787, and a second cluster, a study beside a calibration, warns)
                        dashboard_address=":0",
                        **preload,
                    )
                except BaseException:  # an interrupt while the workers start
                    _close_half_started()
                    raise
            self._client = Client(self.scheduler or self._cluster, timeout=SCHEDULER_TIMEOUT_S)
            if self._cluster is not None:  # our own workers: a task cancelled by an interrupt is no news
                self._client.run(_quiet_cancellations)
        return self._client

    @property
    def started(self) -> bool:
        return self._client is not None

    def close(self) -> None:
        self._closed = True
        client, cluster, self._client, self._cluster = self._client, self._cluster, None, None
        if client is not None:
            client.close()
        if cluster is not None:
            import logging

            # workers that hold their compiled steps may outlast the nanny's grace period: they
            # are ours, closed on purpose, and killing them is no news
            nanny = logging.getLogger("distributed.nanny")
            level = nanny.level
            nanny.setLevel(logging.ERROR)
            try:
                cluster.close()
            finally:
                nanny.setLevel(level)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def run_sweep(
    tests: list,
    cache: str | Path,
    *,
    scheduler: str | None = None,
    workers: int = 1,
    processes: bool = True,
    cluster: Cluster | None = None,
    keep_stopped: bool = False,
) -> list[dict]:
    """Compute the ``tests`` (specs, ``cslbench.spec``) that ``cache`` lacks, on Dask; return a
    record per test, in order.

    ``cluster``: a ``Cluster`` to run on, left open for the next sweep; without it one is
    started for this sweep (``scheduler``, ``workers``, ``processes`` as ``Cluster``'s) and
    closed at its end.  ``keep_stopped``: lattice runs that stop where they find no equilibrium
    keep their rows so far (``_call``; part of the cache key)."""
    from ..spec import LatticeTest
    from ..spec.base import AbstractTest

    if cluster is not None:
        if not isinstance(cluster, Cluster):
            raise TypeError(f"cluster = {cluster!r} must be a cslbench.jobs.sweep.Cluster")
        if scheduler is not None or workers != 1 or processes is not True:
            raise ValueError(
                "scheduler, workers and processes are the cluster's: give them to Cluster(...), not with it"
            )
    own = cluster is None
    cluster = Cluster(scheduler=scheduler, workers=workers, processes=processes) if own else cluster
    for i, test in enumerate(tests):
        if not isinstance(test, AbstractTest):
            raise TypeError(f"tests[{i}] = {test!r} must be a test spec (cslbench.spec), e.g. LatticeTest.create(...)")
        if keep_stopped and not isinstance(test, LatticeTest):
            raise ValueError(f"keep_stopped applies to lattice tests only; tests[{i}] is a {type(test).__name__}")
    cache = Path(cache)
    cache.mkdir(parents=True, exist_ok=True)
    records, todo, same = [], [], {}
    for test in tests:
        text = test.toml()  # the key's and the worker's: written once
        key = _key_of(text, keep_stopped, test.revisions())
        rec = {"test": test, "key": key, "directory": str(cache / key)}
        if key in same:  # the same test twice: run once (two workers would write one entry)
            same[key].append(rec)
        elif entry_is_complete(cache / key):
            rec["status"] = "cached"
        else:  # missing, or damaged: computed (again)
            shutil.rmtree(cache / key, ignore_errors=True)
            todo.append((rec, text))
            same[key] = []
        records.append(rec)
    if not todo:
        return records
    try:
        client = cluster.client()
        futures = []
        try:
            # a run on a worker that dies is given to another (the cache entry is written atomically)
            futures = [
                client.submit(_call, text, rec["directory"], keep_stopped, pure=False, retries=RETRIES)
                for rec, text in todo
            ]
            for (rec, _), fut in zip(todo, futures):
                try:
                    rec.update(_result(fut))
                except Exception as err:  # a lost worker, a serialisation failure
                    rec.update({"status": "failed", "error": f"{type(err).__name__}: {err}"})
                for twin in same[rec["key"]]:
                    twin.update({k: v for k, v in rec.items() if k != "test"})
        except KeyboardInterrupt:
            _quiet_shutdown(client, futures)
            raise
    finally:
        if own:
            cluster.close()
    return records


INTERRUPT_CHECK_S = 1.0
"""Longest wait for a run's result between two checks for an interrupt that Python dropped, s."""


def _result(fut):
    """The future's result, waited for in waits of ``INTERRUPT_CHECK_S``: between them an
    interrupt that Python dropped (``integrators.interrupts``) is raised again."""
    from integrators import interrupts

    while True:
        interrupts.check()
        try:
            return fut.result(timeout=INTERRUPT_CHECK_S)
        except TimeoutError:
            if fut.done():  # the run's own TimeoutError, not the wait's
                raise


def _close_half_started() -> None:
    """Close, quietly, the local clusters of this process whose start was interrupted: Dask
    would close them at exit with a traceback each (workers that never reached their start)."""
    import logging

    from distributed.deploy.spec import SpecCluster

    for name in ("distributed", "tornado", "asyncio"):
        logging.getLogger(name).setLevel(logging.CRITICAL)
    for cluster in list(SpecCluster._instances):
        try:
            cluster.close(timeout=5)
        except BaseException:  # half started: whatever it cannot close dies with this process
            pass
        SpecCluster._instances.discard(cluster)


def _quiet_cancellations() -> None:
    import logging

    logging.getLogger("distributed.worker.state_machine").setLevel(logging.ERROR)


def _quiet_shutdown(client, futures) -> None:
    """An interrupted sweep stops its runs without Dask's shutdown chatter (the cancelled
    tasks, the workers killed after their grace period): the interrupt is the user's, and the
    command says what was kept."""
    import logging

    def quiet():
        # every logger of these, as Dask's logging configuration sets some levels of its own
        names = [n for n in logging.root.manager.loggerDict if n.split(".")[0] in ("distributed", "tornado", "asyncio")]
        for name in names + ["distributed", "tornado", "asyncio"]:
            logging.getLogger(name).setLevel(logging.CRITICAL)

    quiet()
    try:
        client.run(quiet)  # the workers' own loggers
        client.cancel(futures)
    except Exception:  # a scheduler already gone: nothing left to quieten
        pass


def cache_size(cache: str | Path) -> int:
    """Bytes under the cache directory."""
    return sum(f.stat().st_size for f in Path(cache).rglob("*") if f.is_file())


def refined(inputs: dict, refine: int) -> dict:
    """A run's inputs with ``refine`` (``lattice_run(refine=...)``) where it is not 1: an
    unrefined run keeps the inputs, and so the cache key, it had before refine existed."""
    from integrators.base import check_count

    check_count("refine", refine)
    return inputs if refine == 1 else {**inputs, "refine": refine}


def sweep_options(spec_class, runs: list[dict], cache, **options) -> list[dict]:
    """``run_sweep`` of ``spec_class.create(**run)`` for each of a study's ``runs`` (the
    options of its job, e.g. ``lattice_run``'s for ``LatticeTest``): every spec is built, and
    so checked, before any run starts; each record also keeps its run's options as
    ``"inputs"``, the study's own words for it."""
    records = run_sweep([spec_class.create(**run) for run in runs], cache, **options)
    for rec, run in zip(records, runs, strict=True):
        rec["inputs"] = run
    return records
