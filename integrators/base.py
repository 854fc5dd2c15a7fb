"""The integrator interface."""

from __future__ import annotations

import abc

import equinox as eqx


def check_count(name: str, value, minimum: int = 1) -> None:
    """Raise ``ValueError`` unless ``value`` is an integer >= ``minimum`` (settings checks)."""
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise ValueError(f"{name} = {value!r} must be an integer >= {minimum}")


class Integrator(eqx.Module):
    """Advances a specimen with a material along a loading protocol.

    Contract: ``integrate(specimen, material, protocol)`` returns a dict of NumPy
    arrays, one row per protocol time (``time_s`` (N+1,) first), at least
    ``strain`` and ``stress`` of the observed struts or specimen quantities, and
    raises an ``IntegrationError`` subclass, carrying the rows computed so far,
    when a step does not converge or the state turns non-finite.  Integrators know
    the ``Material`` interface only, never which law they drive, and read the
    specimen and protocol through their documented attributes.
    """

    @abc.abstractmethod
    def integrate(self, specimen, material, protocol, *, progress: bool | None = None) -> dict:
        """Run the protocol; ``progress`` True/False forces the progress bar on/off
        (None: shown for long runs on a terminal)."""

    @abc.abstractmethod
    def describe(self) -> dict:
        """JSON-ready settings for result metadata."""
