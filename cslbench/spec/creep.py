"""``CreepTest``: one strut under a held normal stress from an age at loading, its compliance
against the strut-level B3 curve; checked when built, written beside its results as
``spec.toml``."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import materials
from integrators.base import check_count

from .. import registry
from ..constants import CREEP_FIRST_HELD_DAYS, MAX_PER_DECADE
from .base import AbstractTest
from .strut import SOLVERS


def creep_parameters(params, age_days: float) -> materials.ParameterSet:
    """``materials.parameter_set(params)`` with the age at loading set to ``age_days``
    (a given ``ParameterSet`` is used as is: its own age)."""
    if isinstance(params, materials.ParameterSet):
        return params
    return materials.parameter_set(
        params, sections=registry.law_sections(), **{"ms.age_at_loading_days": float(age_days)}
    )


@dataclass(frozen=True)
class CreepTest(AbstractTest):
    """``stress_MPa`` (normal, MPa; negative = compression) held on a strut of aggregate length
    ``l_a`` and mortar length ``l_c`` (mm; l = l_a + l_c, equal particles d = l_a) from the age
    ``age_days`` for ``duration_days``, with ``law`` (default ``ms``) and ``parameters`` (their
    ``ms.age_at_loading_days`` is ``age_days``), ``per_decade`` log-spaced steps a decade,
    ``solver`` the ``ms`` law's creep ODE solver, ``refine`` K substeps per step.  The fields
    are the ``creep`` command's options, checked as it checks them (``ValueError`` naming the
    field)."""

    law: str = "ms"
    parameters: materials.ParameterSet | None = None
    stress_MPa: float = 2.0
    age_days: float = 28.0
    duration_days: float = 1e4
    l_a: float = 6.0
    l_c: float = 4.0
    solver: str = "exponential"
    per_decade: int = 20
    refine: int = 1

    @classmethod
    def create(cls, *, params=None, age_days=28.0, **options) -> CreepTest:
        """The test of ``creep_test``'s options: ``params`` (None, a file or shipped name, a dict
        of overrides; a ``ParameterSet`` is used as is, with its own age) becomes the set, its
        age at loading ``age_days``."""
        cls._unknown_options(options, {"params", "age_days"})
        _positive("age_days", age_days)
        return cls(parameters=creep_parameters(params, age_days), age_days=age_days, **options)

    def __post_init__(self):
        if not isinstance(self.law, str):
            raise ValueError(f"law = {self.law!r} must be a name (a string)")
        registry.laws.check(self.law, "law")
        if self.parameters is None:
            object.__setattr__(self, "parameters", creep_parameters(None, self.age_days))
        if not isinstance(self.parameters, materials.ParameterSet):
            raise ValueError(f"parameters = {self.parameters!r} must be a ParameterSet (CreepTest.create makes one)")
        for name in ("stress_MPa", "age_days", "duration_days"):
            v = getattr(self, name)
            if isinstance(v, bool) or not (isinstance(v, (int, float)) and np.isfinite(v) and v != 0):
                raise ValueError(f"{name} = {v!r} must be a finite non-zero number")
        for name in ("age_days", "l_a", "l_c"):
            _positive(name, getattr(self, name))
        if not self.duration_days > CREEP_FIRST_HELD_DAYS:
            raise ValueError(
                f"duration_days = {self.duration_days:g} must be > {CREEP_FIRST_HELD_DAYS:g} days, the run's first "
                "held time"
            )
        check_count("per_decade", self.per_decade)
        if self.per_decade > MAX_PER_DECADE:
            raise ValueError(
                f"per_decade = {self.per_decade} must be at most {MAX_PER_DECADE:,} (a bound on the run's size)"
            )
        if self.solver not in SOLVERS:
            raise ValueError(f"solver = {self.solver!r} must be one of {list(SOLVERS)}")
        check_count("refine", self.refine)


def _positive(name, v):
    if isinstance(v, bool) or not (isinstance(v, (int, float)) and np.isfinite(v) and v > 0):
        raise ValueError(f"{name} = {v!r} must be a finite number > 0")
