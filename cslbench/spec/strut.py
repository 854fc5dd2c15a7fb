"""``StrutTest``: one law on a single strut, monotonic at one or more rates along a direction or
through a history file; checked when built, written beside its results as ``spec.toml``."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import materials

from .. import cli_checks, registry
from .base import AbstractTest
from .options import COMPARE, CREEP_SOLVERS, STRUT

SOLVERS = CREEP_SOLVERS


@dataclass(frozen=True)
class StrutTest(AbstractTest):
    """A single strut of centre distance ``strut_length`` (mm) between particles of
    ``diameters`` (mm), loaded by ``law`` with ``parameters`` (None: the paper's set).

    Either along ``direction`` (a name of ``constants.DIRECTIONS`` or degrees from the normal)
    at each effective strain rate of ``rate`` (1/s, one run each) to ``max_strain`` in steps of
    ``strain_step``, the components ``control`` (``"strain"`` or ``"stress"`` for N, M, L; a
    stress-controlled one held at zero); or through ``history``, a CSV file of time_s and per
    component strain_X or stress_X_MPa, ``steps_per_segment`` steps between its rows.
    ``solver`` the ``ms`` law's creep ODE solver, ``refine`` K substeps per step.  The fields
    are the ``strut`` command's options, checked as it checks them (``ValueError`` naming the
    field)."""

    law: str = STRUT["law"].field()
    parameters: materials.ParameterSet | None = None
    strut_length: float = STRUT["strut_length"].field()
    diameters: tuple = STRUT["diameters"].field()
    direction: str | None = STRUT["direction"].field()
    rate: tuple = STRUT["rate"].field()
    control: str = STRUT["control"].field()
    max_strain: float = STRUT["max_strain"].field()
    strain_step: float = STRUT["strain_step"].field()
    history: str | None = STRUT["history"].field()
    steps_per_segment: int = STRUT["steps_per_segment"].field()
    solver: str = STRUT["solver"].field()
    refine: int = 1

    @classmethod
    def create(cls, *, params=None, **options) -> StrutTest:
        """The test of the ``strut`` command's options: ``params`` (None, a file or shipped
        name, a dict of overrides, a ``ParameterSet``) becomes the set, ``history`` an
        absolute path, ``rate`` and ``diameters`` tuples of floats."""
        cls._unknown_options(options, {"params"})
        ps = materials.parameter_set(params, sections=registry.law_sections())
        return cls(parameters=ps, **options)

    def __post_init__(self):
        def put(name, value):
            object.__setattr__(self, name, value)

        registry.laws.check(self.law, "law")
        if self.parameters is None:
            put("parameters", materials.parameter_set(None, sections=registry.law_sections()))
        if not isinstance(self.parameters, materials.ParameterSet):
            raise ValueError(f"parameters = {self.parameters!r} must be a ParameterSet (StrutTest.create makes one)")
        rates = () if self.rate is None else (self.rate,) if isinstance(self.rate, (int, float, str)) else self.rate
        if not isinstance(rates, (tuple, list)) or any(isinstance(r, (bool, str)) for r in rates):
            raise ValueError(f"rate = {self.rate!r} must be a number or a list of numbers (1/s)")
        put("rate", tuple(float(r) if isinstance(r, int) else r for r in rates))
        d = self.diameters
        if not isinstance(d, (tuple, list)) or any(isinstance(x, (bool, str)) for x in d):
            raise ValueError(f"diameters = {d!r} must be two particle diameters D1, D2 (mm)")
        put("diameters", tuple(d))
        if len(self.diameters) != 2:
            raise ValueError(f"diameters = {list(self.diameters)!r} must be two particle diameters D1, D2 (mm)")
        if self.history is not None:
            if not isinstance(self.history, str):
                raise ValueError(f"history = {self.history!r} must be the path of a CSV file")
            put("history", str(Path(self.history).expanduser().resolve()))
        if self.solver not in SOLVERS:
            raise ValueError(f"solver = {self.solver!r} must be one of {list(SOLVERS)}")
        cli_checks.count("refine", self.refine)
        cli_checks.strut_test(self, opt=str)

    def build(self):
        """The runs of this test, one ``spec.build.Built`` per rate (or the history's one):
        ``cslbench.run(*built)`` runs each."""
        from .build import build_strut_test

        return build_strut_test(self)

    @property
    def components(self) -> tuple[str, str, str]:
        """``control`` as its three components N, M, L."""
        return tuple(c.strip() for c in self.control.split(","))


@dataclass(frozen=True)
class CompareTest(AbstractTest):
    """One strut of centre distance ``strut_length`` (mm) between particles of ``diameters``
    (mm) loaded along ``direction`` at the effective strain rate ``rate`` (1/s) to
    ``max_strain`` in steps of ``strain_step``, once with each law of ``laws`` (names, each
    once) and ``parameters``; ``solver`` the ``ms`` law's creep ODE solver, ``refine`` K
    substeps per step.  The fields are the ``compare`` command's options, checked as it checks
    them (``ValueError`` naming the field)."""

    laws: tuple = COMPARE["laws"].field()
    parameters: materials.ParameterSet | None = None
    direction: str = COMPARE["direction"].field()
    rate: float = COMPARE["rate"].field()
    max_strain: float = COMPARE["max_strain"].field()
    strain_step: float = COMPARE["strain_step"].field()
    solver: str = COMPARE["solver"].field()
    strut_length: float = COMPARE["strut_length"].field()
    diameters: tuple = COMPARE["diameters"].field()
    refine: int = 1

    @classmethod
    def create(cls, *, params=None, **options) -> CompareTest:
        """The test of the ``compare`` command's options: ``params`` becomes the set, ``laws``
        (comma-separated or a sequence) a tuple of names."""
        cls._unknown_options(options, {"params"})
        return cls(parameters=materials.parameter_set(params, sections=registry.law_sections()), **options)

    def __post_init__(self):
        object.__setattr__(self, "laws", cli_checks.law_list(self.laws, opt=str))
        unknown = [n for n in self.laws if n not in registry.laws.names()]
        if unknown:
            raise ValueError(
                f"laws = {list(self.laws)!r} names {unknown[0]!r}, which is not a registered law; choose from "
                f"{registry.laws.names()}"
            )
        if self.parameters is None:
            object.__setattr__(self, "parameters", materials.parameter_set(None, sections=registry.law_sections()))
        if not isinstance(self.parameters, materials.ParameterSet):
            raise ValueError(f"parameters = {self.parameters!r} must be a ParameterSet (CompareTest.create makes one)")
        d = self.diameters
        if not isinstance(d, (tuple, list)) or len(d) != 2 or any(isinstance(x, (bool, str)) for x in d):
            raise ValueError(f"diameters = {d!r} must be two particle diameters D1, D2 (mm)")
        object.__setattr__(self, "diameters", tuple(d))
        if self.solver not in SOLVERS:
            raise ValueError(f"solver = {self.solver!r} must be one of {list(SOLVERS)}")
        cli_checks.count("refine", self.refine)
        cli_checks.compare_test(self, opt=str)
