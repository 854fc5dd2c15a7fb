"""The creep tests: ``CreepTest``, one strut under a held normal stress from an age at loading,
its compliance against the strut-level B3 curve; ``LatticeCreepTest``, the Dilger prism under a
held nominal stress.  Checked when built, written beside their results as ``spec.toml``."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import materials

from .. import cli_checks, registry
from ..constants import (
    CREEP_FIRST_HELD_DAYS,
    LATTICE_CREEP_FIRST_HELD_S,
    MAX_PER_DECADE,
    MAX_REFINE,
    REFINE_WHY,
    SECONDS_PER_DAY,
)
from .base import AbstractTest
from .options import CREEP
from .strut import SOLVERS

AGE = "ms.age_at_loading_days"


def creep_parameters(params, age_days: float) -> materials.ParameterSet:
    """``materials.parameter_set(params)`` with the age at loading set to ``age_days``
    (a given ``ParameterSet`` is used as is: its own age, which the test then checks against
    ``age_days``).  Overrides that set another age are refused: the test has one age."""
    if isinstance(params, materials.ParameterSet):
        return params
    if isinstance(params, dict) and AGE in params and float(params[AGE]) != float(age_days):
        raise ValueError(
            f"params sets {AGE} = {params[AGE]!r} and age_days = {age_days!r}: they are the one age at loading; "
            "give it as age_days (--age-days)"
        )
    return materials.parameter_set(params, sections=registry.law_sections(), **{AGE: float(age_days)})


class _AbstractHeldStress(AbstractTest):
    """What the creep tests share: a law and a parameter set whose age at loading is the
    test's ``age_days``, built by ``create`` and checked by ``_check_law_and_set``."""

    @classmethod
    def create(cls, *, params=None, age_days=28.0, **options):
        """The test of its job's options: ``params`` (None, a file or shipped name, a dict of
        overrides; a ``ParameterSet`` is used as is, with its own age) becomes the set, its
        age at loading ``age_days``."""
        cls._unknown_options(options, {"params", "age_days"})
        _positive("age_days", age_days)
        return cls(parameters=creep_parameters(params, age_days), age_days=age_days, **options)

    def _check_law_and_set(self) -> None:
        if not isinstance(self.law, str):
            raise ValueError(f"law = {self.law!r} must be a name (a string)")
        registry.laws.check(self.law, "law")
        if self.parameters is None:
            object.__setattr__(self, "parameters", creep_parameters(None, self.age_days))
        if not isinstance(self.parameters, materials.ParameterSet):
            raise ValueError(
                f"parameters = {self.parameters!r} must be a ParameterSet ({type(self).__name__}.create makes one)"
            )
        _positive("age_days", self.age_days)
        set_age = float(self.parameters.ms.age_at_loading_days)
        if set_age != float(self.age_days):  # the run reads the set's, meta.json the test's: one age
            raise ValueError(
                f"age_days = {self.age_days!r} is not the set's {AGE} = {set_age:g}: they are the one age at "
                f"loading; give the same value to both (in a spec file, [test] age_days and [parameters.ms] "
                "age_at_loading_days)"
            )


@dataclass(frozen=True)
class CreepTest(_AbstractHeldStress):
    """``stress_MPa`` (normal, MPa; negative = compression) held on a strut of aggregate length
    ``l_a`` and mortar length ``l_c`` (mm; l = l_a + l_c, equal particles d = l_a) from the age
    ``age_days`` for ``duration_days``, with ``law`` (default ``ms``) and ``parameters`` (their
    ``ms.age_at_loading_days`` is ``age_days``), ``per_decade`` log-spaced steps a decade,
    ``solver`` the ``ms`` law's creep ODE solver, ``refine`` K substeps per step.  The fields
    are the ``creep`` command's options, checked as it checks them (``ValueError`` naming the
    field)."""

    law: str = CREEP["law"].field()
    parameters: materials.ParameterSet | None = None
    stress_MPa: float = CREEP["stress_MPa"].field()
    age_days: float = CREEP["age_days"].field()
    duration_days: float = CREEP["duration_days"].field()
    l_a: float = CREEP["l_a"].field()
    l_c: float = CREEP["l_c"].field()
    solver: str = CREEP["solver"].field()
    per_decade: int = CREEP["per_decade"].field()
    refine: int = 1

    def __post_init__(self):
        self._check_law_and_set()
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
        _check_law_and_steps(self)
        cli_checks.count("refine", self.refine, maximum=MAX_REFINE, why=REFINE_WHY)


@dataclass(frozen=True)
class LatticeCreepTest(_AbstractHeldStress):
    """``stress_MPa`` (nominal, MPa; negative = compression) held on the Dilger prism
    (``particles_scale`` X: dimensions × X^(1/3), lattice from ``seed``) from the age
    ``age_days`` for ``duration_days``, with ``law`` (default ``ms``) and ``parameters`` (their
    ``ms.age_at_loading_days`` is ``age_days``): the load applied over
    ``constants.LATTICE_CREEP_RAMP_S`` through the rigid top platen, step times log-spaced from
    ``constants.LATTICE_CREEP_FIRST_HELD_S``, ``per_decade`` a decade; ``uniform``: every strut
    gets the lattice's mean l_a/l (``spec.build.uniform_ratio``); ``solver`` the ``ms`` law's
    creep ODE solver.  ``jobs.lattice.lattice_creep`` documents the rows."""

    law: str = "ms"
    parameters: materials.ParameterSet | None = None
    stress_MPa: float = -10.0
    age_days: float = 28.0
    duration_days: float = 1e4
    per_decade: int = 5
    seed: int = 0
    particles_scale: float = 1.0
    uniform: bool = False
    solver: str = "exponential"

    def __post_init__(self):
        self._check_law_and_set()
        v = self.stress_MPa
        if isinstance(v, bool) or not (isinstance(v, (int, float)) and np.isfinite(v) and v != 0):
            raise ValueError(f"stress_MPa = {v!r} must be a finite non-zero number")
        for name in ("age_days", "duration_days", "particles_scale"):
            _positive(name, getattr(self, name))
        if not self.duration_days * SECONDS_PER_DAY > LATTICE_CREEP_FIRST_HELD_S:
            raise ValueError(
                f"duration_days = {self.duration_days!r} must exceed {LATTICE_CREEP_FIRST_HELD_S / SECONDS_PER_DAY:.3g} days "
                f"(the first held time, {LATTICE_CREEP_FIRST_HELD_S:g} s)"
            )
        if not 1e-3 <= self.particles_scale <= 1e3:
            raise ValueError(f"particles_scale = {self.particles_scale!r} must lie in [1e-3, 1e3]")
        cli_checks.seed("seed", self.seed)
        if not isinstance(self.uniform, bool):
            raise ValueError(f"uniform = {self.uniform!r} must be true or false")
        _check_law_and_steps(self)

    def build(self):
        """The run of this test (``spec.build.Built``): ``cslbench.run(*test.build())`` runs it."""
        from .build import build_lattice_creep_test

        return build_lattice_creep_test(self)


def _check_law_and_steps(test) -> None:
    """A creep test's ``per_decade`` (a count, bounded) and ``solver`` (one of ``SOLVERS``)."""
    cli_checks.count("per_decade", test.per_decade, maximum=MAX_PER_DECADE)
    if test.solver not in SOLVERS:
        raise ValueError(f"solver = {test.solver!r} must be one of {list(SOLVERS)}")


def _positive(name, v):
    if isinstance(v, bool) or not (isinstance(v, (int, float)) and np.isfinite(v) and v > 0):
        raise ValueError(f"{name} = {v!r} must be a finite number > 0")
