"""``LatticeTest``: one uniaxial test of a lattice specimen, complete, checked when built, and
written beside its results as ``spec.toml``."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import materials
from integrators import LoadStepping
from integrators.interfaces import AbstractLatticeSpecimen

from .. import cli_checks, registry
from ..constants import MAX_REFINE, MAX_SNAPSHOTS, REFINE_WHY
from .base import AbstractTest
from .free import check_free
from .options import CHOICES, DEFAULT_MAX_STRAIN, LATTICE, MODES

SETTINGS = ("steps", "rtol", "periods", "record_every")
"""The integrator settings a test may give (None: the integrator's own default)."""


def _number(name, value):
    if value is not None and (isinstance(value, bool) or not isinstance(value, (int, float))):
        raise ValueError(f"{name} = {value!r} must be a number")


@dataclass(frozen=True)
class LatticeTest(AbstractTest):
    """A uniaxial test of a lattice specimen: every choice that changes its rows, resolved
    (the rate signed, the end strain, the parameter set with every value as run).

    ``specimen`` a registered shape (``prism``, ``notched``) scaled by ``particles_scale`` X
    (dimensions × X^(1/3)), its lattice from ``seed``; or ``geometry``, the prefix of a Chrono
    Workbench geometry.  ``rate`` the nominal strain rate (1/s, negative = compression) up to
    ``max_strain``, reached over ``ramp_fraction`` of the run; ``end``, ``platen`` and
    ``control`` the boundary; ``stop_fraction`` and ``jump`` the events past the peak.
    ``law`` and ``parameters`` the material (None: the paper's set); ``integrator`` with ``steps``, ``rtol``,
    ``periods``, ``record_every`` (None: its default) and ``refine``; ``snapshots`` the VTK
    states; ``differentiate`` the parameters whose forward-mode derivatives travel with the
    rows.  ``jobs.lattice.lattice_run`` documents each option in full.

    Build one with ``LatticeTest.create(**options)`` (``lattice_run``'s options), which
    checks it: a bad value is a ``ValueError`` naming the option, before any work."""

    specimen: str = LATTICE["specimen"].field()
    geometry: str | None = LATTICE["geometry"].field()
    law: str = LATTICE["law"].field()
    parameters: materials.ParameterSet | None = None
    rate: float = LATTICE["rate"].field()
    max_strain: float = LATTICE["max_strain"].field()
    integrator: str = LATTICE["integrator"].field()
    seed: int = LATTICE["seed"].field()
    end: str = LATTICE["end"].field()
    platen: str = LATTICE["platen"].field()
    record_every: int | None = LATTICE["record_every"].field()
    steps: int | None = LATTICE["steps"].field()
    rtol: float | None = LATTICE["rtol"].field()
    periods: float | None = LATTICE["periods"].field()
    ramp_fraction: float = LATTICE["ramp_fraction"].field()
    stop_fraction: float | None = LATTICE["stop_fraction"].field()
    particles_scale: float = LATTICE["particles_scale"].field()
    snapshots: int = LATTICE["snapshots"].field()
    jump: tuple | None = None
    differentiate: tuple = ()
    control: str = LATTICE["control"].field()
    refine: int = 1

    @classmethod
    def create(
        cls, *, mode=None, params=None, rate=LATTICE["rate"].default, max_strain=None, geometry=None, **options
    ) -> LatticeTest:
        """The test of ``lattice_run``'s options: ``mode`` ("compression"/"tension") signs the
        ``rate`` magnitude, ``max_strain`` None takes the mode's ``DEFAULT_MAX_STRAIN``,
        ``params`` (None, a file or shipped name, a dict of overrides, a ``ParameterSet``)
        becomes the set, ``geometry`` an absolute prefix."""
        cls._unknown_options(options, {"mode", "params"})
        _number("rate", rate)
        _number("max_strain", max_strain)
        if mode is not None:
            if mode not in MODES:
                raise ValueError(f"mode = {mode!r} must be one of {sorted(MODES)}")
            rate = MODES[mode] * abs(rate)
        if max_strain is None:
            max_strain = DEFAULT_MAX_STRAIN["compression" if rate < 0 else "tension"]
        if geometry is not None:
            geometry = str(Path(geometry).expanduser().resolve())
        ps = materials.parameter_set(params, sections=registry.law_sections())
        return cls(rate=float(rate), max_strain=float(max_strain), geometry=geometry, parameters=ps, **options)

    def __post_init__(self):
        for name in ("jump", "differentiate"):  # a list (a TOML array, a caller's) is held as a tuple
            if isinstance(getattr(self, name), list):
                object.__setattr__(self, name, tuple(getattr(self, name)))
        for name in ("specimen", "law", "integrator"):
            if not isinstance(getattr(self, name), str):
                raise ValueError(f"{name} = {getattr(self, name)!r} must be a name (a string)")
        registry.specimens.get(self.specimen, "specimen")
        integrator_cls = registry.integrators.get(self.integrator, "integrator")
        object.__setattr__(self, "integrator", registry.integrators.canonical(self.integrator))
        registry.laws.check(self.law, "law")
        for name in ("rate", "max_strain", "particles_scale"):
            _number(name, getattr(self, name))
        if not (np.isfinite(self.rate) and self.rate != 0):
            raise ValueError(f"rate = {self.rate!r} 1/s must be finite and non-zero")
        if not (np.isfinite(self.max_strain) and self.max_strain > 0):
            raise ValueError(f"max_strain = {self.max_strain!r} must be > 0")
        if not (np.isfinite(self.particles_scale) and 1e-3 <= self.particles_scale <= 1e3):
            raise ValueError(f"particles_scale = {self.particles_scale!r} must lie in [1e-3, 1e3]")
        _number("ramp_fraction", self.ramp_fraction)
        _number("stop_fraction", self.stop_fraction)
        if not 0 <= self.ramp_fraction <= 1:
            raise ValueError(f"ramp_fraction = {self.ramp_fraction!r} must lie in [0, 1]")
        cli_checks.count("snapshots", self.snapshots, 0, MAX_SNAPSHOTS)
        if self.stop_fraction is not None and not 0 < self.stop_fraction < 1:
            raise ValueError(f"stop_fraction = {self.stop_fraction!r} must lie in (0, 1)")
        cli_checks.count("refine", self.refine, maximum=MAX_REFINE, why=REFINE_WHY)
        cli_checks.seed("seed", self.seed)
        for name, choices in CHOICES.items():
            if getattr(self, name) not in choices:
                raise ValueError(f"{name} = {getattr(self, name)!r} must be one of {list(choices)}")
        if self.jump is not None:
            ok = isinstance(self.jump, tuple) and len(self.jump) == 2
            ok = ok and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in self.jump)
            if not ok or not (0 < self.jump[0] < 1 and self.jump[1] > 0 and np.isfinite(self.jump[1])):
                raise ValueError(
                    f"jump = {self.jump!r} must be (fraction, factor): the rate times factor > 0 once the "
                    "load has fallen to fraction in (0, 1) of its peak"
                )
        if self.geometry is not None and (self.specimen != "prism" or self.particles_scale != 1.0 or self.seed != 0):
            raise ValueError(
                f"geometry = {self.geometry!r} is the lattice: specimen, seed and particles_scale do not apply "
                f"(given {self.specimen!r}, {self.seed!r}, {self.particles_scale!r})"
            )
        if self.geometry is not None:  # its files there now, not after the run has said it reads them
            from ..io.workbench import geometry_files

            try:
                geometry_files(self.geometry)
            except ValueError as err:
                raise ValueError(f"geometry = {self.geometry!r}: {err}") from None
        if self.control == "opening":
            if self.specimen != "notched":
                raise ValueError(f"control = 'opening' needs the notched specimen, not {self.specimen!r}")
            if not issubclass(integrator_cls, LoadStepping):
                raise ValueError(
                    "control = 'opening' needs a load-stepping integrator (quasistatic, "
                    f"stepped-relaxation, newton), not {self.integrator!r}: a dynamic run drives its platen at a "
                    "set velocity"
                )
        if not issubclass(integrator_cls.specimen_type, AbstractLatticeSpecimen):
            raise ValueError(
                f"integrator = {self.integrator!r} steps a single strut, not a lattice; "
                f"choose one of {registry.lattice_integrator_names()}"
            )
        if self.parameters is None:  # the paper's set, as lattice_run's params=None
            object.__setattr__(self, "parameters", materials.parameter_set(None, sections=registry.law_sections()))
        if not isinstance(self.parameters, materials.ParameterSet):
            raise ValueError(f"parameters = {self.parameters!r} must be a ParameterSet (LatticeTest.create makes one)")
        self._settings(integrator_cls)
        cli_checks.lattice_test(self, opt=str)  # the command line's ranges, a spec file's too
        self.integrator_object()  # its settings refused now, not after the lattice is built
        if self.differentiate:
            if "material_tangents" not in {f.name for f in dataclasses.fields(integrator_cls)}:
                raise ValueError(
                    f"integrator = {self.integrator!r} cannot propagate derivatives; differentiate needs "
                    "'quasistatic' (or 'dynamic-relaxation', 'explicit')"
                )
            object.__setattr__(self, "differentiate", tuple(check_free(self.differentiate, name="differentiate")))

    @property
    def duration(self) -> float:
        """The loading's duration, s."""
        return self.max_strain / abs(self.rate)

    @property
    def title(self) -> str:
        where = Path(self.geometry).name if self.geometry is not None else self.specimen
        seed = f", seed {self.seed}" if self.geometry is None else ""
        return f"{where}, {self.law}, {self.rate:g}/s, {self.integrator}{seed}"

    def _settings(self, cls) -> dict:
        """The integrator settings given ({name: value}), each one ``cls`` has."""
        own = {f.name for f in dataclasses.fields(cls)}
        given = {k: getattr(self, k) for k in SETTINGS if getattr(self, k) is not None}
        for name, value in given.items():
            if name not in own:
                raise ValueError(
                    f"{name} = {value} is not a setting of integrator = {self.integrator!r}, whose settings "
                    f"of these are {', '.join(sorted(own & set(SETTINGS)))}"
                )
        return given

    def revisions(self) -> dict:
        revision = registry.integrators.get(self.integrator, "integrator").revision
        return {self.integrator: revision} if revision > 1 else {}

    def build(self, *, failure_dir=None):
        """The run of this test (``spec.build.Built``): ``cslbench.run(*test.build())`` runs
        it.  ``failure_dir``: where a non-finite strut state writes its reproducer."""
        from .build import build_lattice_test

        return build_lattice_test(self, failure_dir=failure_dir)

    def integrator_object(self, *, failure_dir=None, material_tangents=None):
        """The integrator with this test's settings; one it does not have is refused, not
        ignored (a user who gave it expects it to act)."""
        from ..constants import MIN_ROWS

        cls = registry.integrators.get(self.integrator, "integrator")
        given = self._settings(cls)
        n = self.snapshots
        times = tuple(float(t) for t in np.linspace(0.0, self.duration, n + 1)[1:-1]) if n > 1 else ()
        options = dict(failure_dir=failure_dir, snapshot_times=times, refine=self.refine, min_rows=MIN_ROWS, **given)
        options["record_every"] = self.record_every  # None, too, is a setting: about 400 rows (explicit)
        if material_tangents is not None:
            options["material_tangents"] = material_tangents
        return cls.from_options(**options)
