"""Sweeps of independent runs on Dask, cached on disk by a hash of their inputs.

A study is a list of runs, each a dict of keyword arguments for one function (e.g.
``cslbench.jobs.lattice.lattice_run``).  ``run_sweep`` computes the ones whose cache entry
is missing, on a Dask cluster (an in-process ``LocalCluster`` by default, or the scheduler
at ``scheduler``), and returns one record per run: its inputs, ``status`` ("cached",
"done" or "failed"), its cache directory, and for failures the error and traceback.  A
failed run never stops the others; an interrupted or extended sweep only computes what is
missing.
"""

from __future__ import annotations

import hashlib
import importlib
import json
import os
import shutil
import traceback
from pathlib import Path

CACHE_VERSION = 2
RETRIES = 2
"""Times a run is tried again after its worker died (a run that raises is reported, not retried)."""
"""Bumped when a change of the code makes old cache entries wrong."""


def cache_key(function: str, inputs: dict) -> str:
    """sha256 (16 hex digits) of the function's dotted name, the inputs (JSON, sorted keys)
    and ``CACHE_VERSION``."""
    text = json.dumps({"function": function, "inputs": inputs, "version": CACHE_VERSION}, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _call(function: str, inputs: dict, directory: str) -> dict:
    """Run one task into ``directory`` (written atomically: a temporary dir renamed at the
    end, so a killed run leaves no half entry).  Runs on a worker."""
    module, name = function.rsplit(".", 1)
    fn = getattr(importlib.import_module(module), name)
    final = Path(directory)
    tmp = final.with_name(final.name + ".partial")
    shutil.rmtree(tmp, ignore_errors=True)
    try:
        fn(**inputs, out=tmp)
    except Exception as err:  # reported per run, the sweep goes on
        shutil.rmtree(tmp, ignore_errors=True)
        return {"status": "failed", "error": f"{type(err).__name__}: {err}", "traceback": traceback.format_exc()}
    (tmp / "inputs.json").write_text(json.dumps({"function": function, "inputs": inputs}, indent=2, default=str))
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


SCHEDULER_TIMEOUT_S = 10.0


def check_scheduler(address: str | None) -> None:
    """``ValueError`` naming ``--scheduler`` unless a Dask scheduler answers at ``address``
    within ``SCHEDULER_TIMEOUT_S`` (None: a local cluster, nothing to check)."""
    if address is None:
        return
    import socket
    from urllib.parse import urlparse

    url = urlparse(address if "://" in address else f"tcp://{address}")
    try:
        host, port = url.hostname, url.port
    except ValueError:
        host = port = None
    if not host or not port:
        raise ValueError(f"--scheduler = {address!r} must be an address such as tcp://host:8786")
    try:
        with socket.create_connection((host, port), timeout=SCHEDULER_TIMEOUT_S):
            pass
    except OSError as err:
        raise ValueError(
            f"--scheduler = {address!r}: no Dask scheduler answers there ({err.strerror or err})"
        ) from None
    # something answers: a Dask scheduler only if it speaks Dask's protocol
    from dask.distributed import Client

    try:
        Client(address, timeout=SCHEDULER_TIMEOUT_S).close()
    except Exception as err:  # not Dask: its replies read as garbage (a timeout, a huge frame)
        raise ValueError(
            f"--scheduler = {address!r}: what answers there is not a Dask scheduler ({type(err).__name__})"
        ) from None


def check_params(params) -> None:
    """Build the runs' parameter set once, before any run: a bad file, an unknown field or a
    value out of range is the caller's ``ValueError`` at once, not a failure of every run."""
    import materials

    from .. import registry

    materials.parameter_set(params, sections=registry.law_sections())


def run_sweep(
    function: str,
    runs: list[dict],
    cache: str | Path,
    *,
    scheduler: str | None = None,
    workers: int = 1,
    processes: bool = True,
) -> list[dict]:
    """Compute the runs of ``function`` (dotted name, taking the run's inputs and ``out``)
    that ``cache`` lacks, on Dask; return a record per run, in order.

    ``scheduler``: address of a running Dask scheduler (``tcp://host:8786``); None starts a
    local cluster of ``workers`` single-threaded workers (``processes=False``: threads in
    this process, cheaper to start, for small sweeps and tests)."""
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers = {workers!r} must be an integer >= 1")
    cache = Path(cache)
    cache.mkdir(parents=True, exist_ok=True)
    records, todo = [], []
    for inputs in runs:
        key = cache_key(function, inputs)
        rec = {"inputs": inputs, "key": key, "directory": str(cache / key)}
        if entry_is_complete(cache / key):
            rec["status"] = "cached"
        else:  # missing, or damaged: computed (again)
            shutil.rmtree(cache / key, ignore_errors=True)
            todo.append(rec)
        records.append(rec)
    if todo:
        from dask.distributed import Client, LocalCluster

        # the workers' semaphores are the resource tracker's to clean, not the user's to read of
        os.environ.setdefault("PYTHONWARNINGS", "ignore::UserWarning:multiprocessing.resource_tracker")

        check_scheduler(scheduler)

        cluster = (
            None
            if scheduler
            else LocalCluster(n_workers=workers, threads_per_worker=1, processes=processes, dashboard_address=None)
        )
        client = Client(scheduler or cluster, timeout=SCHEDULER_TIMEOUT_S)
        futures = []
        if cluster is not None:  # our own workers: a task cancelled by an interrupt is no news
            client.run(_quiet_cancellations)
        try:
            # a run on a worker that dies is given to another (the cache entry is written atomically)
            futures = [
                client.submit(_call, function, rec["inputs"], rec["directory"], pure=False, retries=RETRIES)
                for rec in todo
            ]
            for rec, fut in zip(todo, futures):
                try:
                    rec.update(fut.result())
                except Exception as err:  # a lost worker, a serialisation failure
                    rec.update({"status": "failed", "error": f"{type(err).__name__}: {err}"})
        except KeyboardInterrupt:
            _quiet_shutdown(client, futures)
            raise
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    return records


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
