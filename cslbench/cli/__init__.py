"""The ``cslbench`` command line: thin, every choice read from the registries.

    cslbench demo  [--out DIR]                       the main job: single-strut law comparison
    cslbench strut --law NAME --direction D --rate R [R ...] --out DIR
    cslbench laws                                    every registered law and its parameters

Law, integrator and specimen names come from the entry-point groups of ``cslbench.registry``,
so a law installed from another package is a choice here like the built-in ones.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path
from types import SimpleNamespace

from .. import cli_checks
from ..constants import EXIT_BAD_INPUT, EXIT_INTERRUPTED, EXIT_PHYSICS
from . import spawned  # noqa: F401  (before the heavy imports: a spawned worker ignores SIGINT)
from .calibrate import _calibrate, _calibrate_command
from .lattice import _lattice, _lattice_commands
from .options import _Parser, law_help, law_names
from .strut import (
    _compare,
    _compare_and_creep_commands,
    _creep,
    _demo,
    _laws,
    _run_spec,
    _spec_command,
    _strut,
    _strut_commands,
)
from .study import _resumable_job, _study, _study_commands


def _parser() -> argparse.ArgumentParser:
    # nothing heavy here (no JAX): a bad option is refused at once
    from .. import registry

    names = SimpleNamespace(
        laws=law_names(),
        law_help=law_help(),
        lattice_integrators=registry.offered_lattice_integrators(),
        former_integrators=[old for old, _ in registry.integrators.aliases],
        specimens=registry.specimens.names(),
    )

    p = _Parser(
        prog="cslbench",
        description="A bench for meso-scale concrete strut laws (CSL with rate effects). Units: N, mm, s, MPa.",
    )
    p.add_argument("--version", action="version", version=f"cslbench {_version()}")
    sub = p.add_subparsers(dest="command", required=True)

    for commands in (
        _spec_command,
        _strut_commands,
        _compare_and_creep_commands,
        _lattice_commands,
        _calibrate_command,
        _study_commands,
    ):
        commands(sub, names)
    return p


def _version() -> str:
    """The installed distribution's version (no heavy import)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("cslbench")
    except PackageNotFoundError:  # run from a source tree that was not installed
        return "unknown (not installed)"


def _on_signal(signum, frame):
    """SIGINT and SIGTERM stop a run alike: at the next step, with the rows so far written.
    The interrupt is recorded first: raised inside a garbage-collection callback Python would
    drop it (``integrators.interrupts``)."""
    import signal

    reason = signal.Signals(signum).name
    interrupts = sys.modules.get("integrators.interrupts")  # loaded with the jobs, before a run
    if interrupts is not None:
        interrupts.request(reason)
    raise KeyboardInterrupt(reason)


def main(argv=None) -> int:
    """Run one command; returns the exit code: 0 success, 2 bad input, 3 the physics refused or
    the run could not go on, 130 interrupted (SIGINT or SIGTERM; the rows so far are written)."""
    import contextlib
    import signal

    from ..io.output import OutputFolder

    args = _parser().parse_args(argv)
    name = f"cslbench {args.command}"
    previous = {signal.SIGTERM: signal.signal(signal.SIGTERM, _on_signal)}
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:  # not where a shell ignores it
        previous[signal.SIGINT] = signal.signal(signal.SIGINT, _on_signal)
    try:
        cli_checks.check(args)
        out = getattr(args, "out", None)
        # a study's (a calibration's) folder holds its cache, so running again into it resumes
        folder = (
            OutputFolder(out, overwrite=getattr(args, "overwrite", False), job=_resumable_job(args))
            if out is not None
            else contextlib.nullcontext()
        )
        with folder:
            return {
                "run": _run_spec,
                "demo": _demo,
                "strut": _strut,
                "compare": _compare,
                "creep": _creep,
                "lattice": _lattice,
                "study": _study,
                "calibrate": _calibrate,
                "laws": _laws,
            }[args.command](args)
    except ValueError as err:
        print(f"{name}: error: {_as_option(_one_line(err), args)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt as err:
        why = str(err) or "SIGINT"
        if getattr(args, "command", None) == "calibrate":
            said = f"before its first evaluation was complete: no fit was written; {_runs_kept(args.out)}"
        else:
            said = "before any row was complete: nothing was written"
        print(f"{name}: interrupted ({why}) {said}", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # the reader went away (cslbench laws | head): nothing more to say
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except OSError as err:  # the disk, not the input: full, gone, or read-only while writing
        where = f" {err.filename}" if err.filename else ""
        print(f"{name}: cannot write{where}: {err.strerror or err}", file=sys.stderr)
        return EXIT_PHYSICS
    except Exception as err:
        from integrators.errors import IntegrationError

        from ..errors import PhysicsRefused, WorkerFailure

        if not isinstance(err, (IntegrationError, PhysicsRefused, WorkerFailure)):
            raise
        # the physics refused, or the run started but could not go on: say where (step, time, strut)
        print(f"{name}: run stopped: {_as_option(_one_line(err), args)}", file=sys.stderr)
        if isinstance(err, IntegrationError) and err.result is not None and getattr(args, "out", None):
            if not (Path(args.out) / "results.csv").exists():  # the job did not write them itself
                err.result.save(args.out)
            print(f"{name}: the rows up to the last converged step are in {args.out}", file=sys.stderr)
        return EXIT_PHYSICS
    finally:
        for signum, handler in previous.items():
            signal.signal(signum, handler)
        if "integrators.interrupts" in sys.modules:  # the next command in this process starts afresh
            sys.modules["integrators.interrupts"].clear()


def _one_line(err) -> str:
    return " ".join(str(err).split())


OPTION_OF = cli_checks.OPTION_NAMES


def _as_option(message: str, args) -> str:
    """A message of the Python API names its arguments in its first clause (``particles_scale =
    0.02 ...``); on the command line it names the options that set them (``--particles-scale 0.02 ...``)."""

    def option(match):
        name = match.group(1)
        if name in OPTION_OF:
            return f"{OPTION_OF[name]} "
        if not name.endswith("command") and hasattr(args, name):
            return f"--{name.replace('_', '-')} "
        return match.group(0)

    # only the first clause names the call's arguments; after a colon come a file's own fields
    # (``targets.toml: target 1: particles_scale = -1``), which keep their names
    head, sep, tail = message.partition(": ")
    return re.sub(r"(?<![-\w.])([a-z][A-Za-z0-9_]*) = ", option, head) + sep + tail


def _runs_kept(out) -> str:
    """What a rerun of a calibration interrupted before its first evaluation starts from: the
    runs that finished on Dask workers are cached one by one (``cache/runs``); in this process
    only a whole evaluation is."""
    from ..calibration.ensemble import SWEEP_CACHE
    from ..jobs.sweep import entry_is_complete

    runs = Path(out) / "cache" / SWEEP_CACHE
    n = sum(entry_is_complete(d) for d in runs.iterdir()) if runs.is_dir() else 0
    return (
        f"the same command resumes from its {n} finished run{'s' if n != 1 else ''}" if n else "a rerun starts afresh"
    )
