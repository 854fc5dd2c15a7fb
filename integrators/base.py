"""The integrator interface."""

from __future__ import annotations

import abc
from typing import ClassVar

import equinox as eqx


def check_count(name: str, value, minimum: int = 1) -> None:
    """Raise ``ValueError`` unless ``value`` is an integer >= ``minimum`` (settings checks)."""
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise ValueError(f"{name} = {value!r} must be an integer >= {minimum}")


def check_inputs(specimen, material, protocol, specimen_type: type, protocol_type: type) -> None:
    """Raise ``TypeError`` naming the argument unless each is of the type the integrator reads."""
    from materials import AbstractMaterial
    from materials.base import check_type

    check_type("specimen", specimen, specimen_type)
    check_type("material", material, AbstractMaterial)
    check_type("protocol", protocol, protocol_type)


def interruption_reason(exc: KeyboardInterrupt) -> str:
    """What an interrupted run records: the signal (``SIGINT`` unless the handler that raised
    the interrupt named another, as the command line's SIGTERM handler does)."""
    return str(exc) or "SIGINT"


def zero_tangents(tree, n_p: int):
    """Derivatives, all zero, of a pytree's inexact leaves with respect to ``n_p`` parameters:
    the same pytree with a leading axis ``n_p`` (None on the other leaves)."""
    import jax
    import jax.numpy as jnp

    def zero(x):
        x = jnp.asarray(x)
        return jnp.zeros((n_p, *x.shape), x.dtype) if jnp.issubdtype(x.dtype, jnp.inexact) else None

    return jax.tree_util.tree_map(zero, tree)


def tangent_count(tangents) -> int:
    """How many parameters a law tangent (leading axis p on its leaves) is taken along."""
    import jax

    return int(jax.tree_util.tree_leaves(tangents)[0].shape[0])


class AbstractIntegrator(eqx.Module):
    """Advances a specimen with a material along a loading protocol.

    Contract: ``integrate(specimen, material, protocol)`` returns ``rows.Rows``: one row
    per recorded time (``time_s`` first), the observed strut or specimen quantities, and
    raises an ``IntegrationError`` subclass, carrying the rows computed so far (``Rows``),
    when a step does not converge or the state turns non-finite.  A stepping integrator
    (``loop.AbstractStepper``) writes no loop of its own: it starts and steps a state.  Integrators know
    the ``AbstractMaterial`` interface only, never which law they drive, and read the
    specimen and protocol through their documented attributes.
    """

    specimen_type: ClassVar[type]
    """The specimen interface it steps (``interfaces.AbstractSpecimen`` for a single strut,
    ``interfaces.AbstractLatticeSpecimen`` for a lattice)."""
    protocol_type: ClassVar[type]
    """The protocol interface it reads."""
    revision: ClassVar[int] = 1
    """Bumped when a change of the integrator's code changes its results: the cache keys of
    runs on it (a study's sweep, a calibration's evaluations) include a revision above 1, so
    entries of an earlier revision are computed again (``spec.base.AbstractTest.revisions``)."""

    @classmethod
    def from_options(cls, **options) -> AbstractIntegrator:
        """The integrator set from a job's options: those named like one of its fields
        (``steps``, ``rtol``, ``periods``, ``record_every``, ``failure_dir``,
        ``snapshot_times``...) are passed as given; the others are not its own and are
        ignored (a command line offers every integrator's options at once)."""
        import dataclasses

        own = {f.name for f in dataclasses.fields(cls)}
        return cls(**{k: v for k, v in options.items() if k in own})

    @abc.abstractmethod
    def integrate(self, specimen, material, protocol, *, progress: bool | None = None):
        """Run the protocol; ``progress`` True/False forces the progress bar on/off
        (None: shown for long runs on a terminal)."""

    @abc.abstractmethod
    def describe(self) -> dict:
        """JSON-ready settings for result metadata."""
