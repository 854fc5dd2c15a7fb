"""Progress of a run: a bar on a terminal, a line every tenth of the run (and at least every
``LOG_EVERY_S``) in a log, nothing when asked for nothing.

Off a terminal (a job in the background, a CI log) a user still sees that a long run moves:
``cslbench: explicit: 1200/12000 steps (10 %), 14 s``.
"""

from __future__ import annotations

import sys
import threading
import time

from tqdm.auto import tqdm

from . import interrupts

LOG_EVERY_S = 10.0
"""Longest wait between two progress lines off a terminal, s: a run that moves says so."""


class Progress:
    """``update(k)`` after each k steps; ``close()`` at the end.

    Arguments:
        total: steps of the whole run.
        label: what runs (the integrator's name), for the log lines.
        show: True/False forces the bar/log on/off; None: on for runs longer than ``long`` steps.
        long: the length from which a run counts as long.
    """

    def __init__(self, total: int, label: str, show: bool | None, long: int):
        self.total, self.label, self.done = max(int(total), 1), label, 0
        wanted = total > long if show is None else bool(show)
        self.tty = sys.stderr.isatty()
        self.bar = tqdm(total=total, unit="step", disable=not (wanted and self.tty), leave=False)
        self.log = wanted and not self.tty
        self.start = self.last = time.monotonic()
        self.next_fraction = 0.1
        _running().append(self)

    def update(self, steps: int) -> None:
        interrupts.check()  # after each chunk of steps: an interrupt that Python dropped stops here
        self.bar.update(steps)
        self.done += steps
        if not self.log:
            return
        now = time.monotonic()
        fraction = self.done / self.total
        if fraction >= self.next_fraction or now - self.last >= LOG_EVERY_S:
            print(
                f"cslbench: {self.label}: {self.done}/{self.total} steps ({100 * fraction:.0f} %), "
                f"{now - self.start:.0f} s",
                file=sys.stderr,
                flush=True,
            )
            self.last = now
            while self.next_fraction <= fraction:
                self.next_fraction += 0.1

    def beat(self) -> None:
        """Inside a step that takes long (its iterations, its cut-backs): a line off a terminal
        at least every ``LOG_EVERY_S``, so that a run stuck in one step still says it moves."""
        now = time.monotonic()
        if self.log and now - self.last >= LOG_EVERY_S:
            print(
                f"cslbench: {self.label}: {self.done}/{self.total} steps ({100 * self.done / self.total:.0f} %), "
                f"{now - self.start:.0f} s (step {self.done + 1} still iterating)",
                file=sys.stderr,
                flush=True,
            )
            self.last = now

    def close(self) -> None:
        self.bar.close()
        if self in _running():
            _running().remove(self)


_LOCAL = threading.local()


def _running() -> list:
    """This thread's running ``Progress`` objects, innermost last (a study's threads each
    run their own)."""
    if not hasattr(_LOCAL, "running"):
        _LOCAL.running = []
    return _LOCAL.running


def beat() -> None:
    """The innermost running ``Progress``'s ``beat``; nothing when no run shows progress.
    Called by a solver's iterations, which do not hold the run's progress bar; an interrupt
    that Python dropped (``interrupts``) is raised here."""
    interrupts.check()
    if _running():
        _running()[-1].beat()


def status(message: str) -> None:
    """One line on stderr saying what a job does now (building, compiling, running)."""
    print(f"cslbench: {message}", file=sys.stderr, flush=True)
