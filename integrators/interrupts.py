"""An interrupt that Python may drop, recorded so that the run still stops.

A signal handler raises its ``KeyboardInterrupt`` in whatever Python code runs when the signal
arrives.  Inside a garbage-collection callback (JAX registers one) or a ``__del__``, Python
prints it as "Exception ignored" and drops it, and the job goes on as if nothing had been
asked (a ``study dif`` given Ctrl-C went on to its end).  The command line's handlers
``request`` the interrupt before they raise it; the run loops (``progress``) and the sweep's
waits ``check`` at their safe points and raise it again.
Without such a handler (the Python API) nothing is ever requested and nothing changes.
"""

from __future__ import annotations

_requested: list[str] = []


def request(reason: str) -> None:
    """Record an interrupt (``reason``: the signal's name) until ``clear``."""
    if not _requested:
        _requested.append(reason)


def check() -> None:
    """Raise the recorded interrupt (``KeyboardInterrupt(reason)``), if any."""
    if _requested:
        raise KeyboardInterrupt(_requested[0])


def clear() -> None:
    """Forget the recorded interrupt (the command that it stopped has ended)."""
    _requested.clear()
