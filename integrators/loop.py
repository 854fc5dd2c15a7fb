"""The one loop every stepping integrator runs: an integrator says how to start and how to
take one step; the loop owns the recording, the snapshots, the protocol's events (stop,
jump), interrupts, progress and the derivative rows, and returns ``Rows``."""

from __future__ import annotations

import abc
import dataclasses
from typing import ClassVar, NamedTuple

import equinox as eqx

from .base import AbstractIntegrator, check_inputs, interruption_reason
from .errors import IntegrationError
from .progress import Progress
from .rows import Recorder, Rows, Snapshot


class Start(NamedTuple):
    """What ``AbstractStepper.init`` returns: the run's first state and its first row."""

    state: eqx.Module
    row: dict
    """The first recorded row (the virgin specimen at t = 0), or block of rows."""
    tangents: dict | None
    """The first row's derivatives {observation: (p,)}, where derivatives are propagated."""
    total: int
    """The progress units (steps) of the whole run."""
    long: int = 0
    """From how many units the run shows progress when not told (``Progress``)."""


class Step(NamedTuple):
    """What ``AbstractStepper.step`` returns besides the new state."""

    row: dict
    """The new row {column: value} (a block of rows {column: (m, ...)} for a stepper with
    ``block_rows``)."""
    tangents: dict | None = None
    """The row's derivatives {observation: (p,)}."""
    progress: int = 1
    """The progress units the step advanced."""
    error: IntegrationError | None = None
    """A failure the loop raises once ``row`` (the rows computed before it) is kept."""


class AbstractStepper(AbstractIntegrator):
    """An integrator as the loop drives it: ``init`` the first state, ``step`` one recorded
    row further, ``done`` at the protocol's end.  ``integrate`` is the loop (``run_loop``);
    a stepper does not write its own."""

    block_rows: ClassVar[bool] = False
    """Each step returns a block of rows (a leading axis on every column)."""

    @abc.abstractmethod
    def init(self, specimen, material, protocol) -> Start:
        """The run's first state and row, every setting checked."""

    @abc.abstractmethod
    def step(self, state) -> tuple[eqx.Module, Step]:
        """Advance to the next recorded row: (the new state, the ``Step``).  A failure is
        raised, or returned in ``Step.error`` after rows that were computed before it."""

    @abc.abstractmethod
    def done(self, state) -> bool:
        """Whether the protocol's end is reached."""

    def progress_label(self) -> str:
        """What the progress lines call the run."""
        return type(self).__name__

    def jump(self, state, factor: float):
        """The state after the protocol's rate jump by ``factor`` (fired once)."""
        raise ValueError(f"{type(self).__name__} does not run rate jumps")

    def snapshot(self, state) -> Snapshot | None:
        """The struts at the state's time (None: the stepper records none)."""
        return None

    def finish(self, state, rows: Rows) -> Rows:
        """``rows`` with what the stepper adds at the end (``final``, ``info``)."""
        return rows

    def integrate(self, specimen, material, protocol, *, progress=None) -> Rows:
        return run_loop(self, specimen, material, protocol, progress=progress)


def _snapshots_due(stepper, state, taken: list, t: float) -> None:
    """Take the snapshots whose times ``t`` has reached."""
    times = tuple(getattr(stepper, "snapshot_times", ()))
    while len(taken) < len(times) and t >= times[len(taken)]:
        taken.append(stepper.snapshot(state))


def run_loop(stepper: AbstractStepper, specimen, material, protocol, *, progress=None) -> Rows:
    """Run ``stepper`` through ``protocol``.  After every step: the snapshots whose times have
    come, the protocol's ``jump(rows)`` (a factor, once) and ``stop(rows)`` events.  An
    interrupt (``KeyboardInterrupt``) ends the run with every complete row kept
    (``stop_reason`` "interrupted"); an ``IntegrationError`` propagates with the rows so far
    in ``err.partial`` (``Rows``, ``stop_reason`` "failed")."""
    check_inputs(specimen, material, protocol, stepper.specimen_type, stepper.protocol_type)
    start = stepper.init(specimen, material, protocol)
    state, recorder = start.state, Recorder(start.row, start.tangents)
    bar = Progress(start.total, stepper.progress_label(), progress, long=start.long)
    jump, stop = getattr(protocol, "jump", None), getattr(protocol, "stop", None)
    snapshots, reason, interrupted = [], "end", None
    try:
        while not stepper.done(state):
            state, step = stepper.step(state)
            recorder.append(step.row, step.tangents)
            if step.error is not None:
                raise step.error
            bar.update(step.progress)
            if not stepper.block_rows:
                _snapshots_due(stepper, state, snapshots, recorder["time_s"][-1])
            if jump is not None and (factor := jump(recorder)) is not None:
                state, jump = stepper.jump(state, float(factor)), None
            if stop is not None and stop(recorder):
                reason = "stop"
                break
    except KeyboardInterrupt as exc:  # stop here and keep every complete row
        reason, interrupted = "interrupted", interruption_reason(exc)
    except IntegrationError as err:
        err.partial = stepper.finish(state, recorder.rows(stepper.block_rows, stop_reason="failed"))
        raise
    finally:
        bar.close()
    rows = recorder.rows(stepper.block_rows, stop_reason=reason, interrupted=interrupted)
    last = stepper.snapshot(state)
    if last is not None:
        snapshots.append(last)
    return stepper.finish(state, dataclasses.replace(rows, snapshots=tuple(snapshots)))
