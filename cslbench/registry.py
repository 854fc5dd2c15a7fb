"""Laws, integrators and lattice specimens by name, from Python entry points.

Every name the command line, the comparisons, the studies and the targets files accept comes from one of
four entry-point groups (``importlib.metadata``), read when first asked for:

- ``cslbench.laws``: ``NAME = "module:Class"``, a subclass of ``materials.AbstractMaterial``;
  built with ``Class.build(parameter_set, span, **options)``;
- ``cslbench.integrators``: a subclass of ``integrators.AbstractIntegrator``;
- ``cslbench.shapes``: a subclass of ``cslbench.specimens.AbstractLatticeShape``
  (a lattice specimen: its geometry, gauge and loaded face); the group's former name,
  ``cslbench.specimens``, is still read, with a deprecation warning;
- ``cslbench.quantities``: a subclass of ``cslbench.calibration.quantities.AbstractQuantity``
  (what a calibration target measures).

The built-in ones are registered the same way, in this distribution's ``pyproject.toml``,
so a law from another package is used exactly like ``csl``.  Reading the names does not
import the classes (nor JAX): the command line can check a name before any work.

A broken or clashing plugin is isolated: a plugin that registers a built-in's name is ignored,
and one whose class cannot be imported fails only when it is asked for by name; either is said
once on stderr, naming the plugin, and the built-ins keep working.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from functools import cache
from importlib import metadata

OWN_PACKAGES = ("cslbench", "materials", "integrators")
"""The packages of this distribution: an entry point into one of them is a built-in."""
_said: set[str] = set()


def warn_once(message: str) -> None:
    """``message`` on stderr, once per process (a plugin's problem, not the command's)."""
    if message not in _said:
        _said.add(message)
        print(f"cslbench: warning: {message}", file=sys.stderr, flush=True)


@dataclass(frozen=True)
class _Group:
    group: str
    kind: str
    base: str
    """Dotted path of the class every entry must subclass."""
    legacy: str | None = None
    """The group's former name, still read (with a deprecation warning per entry point)."""
    aliases: tuple = ()
    """((former name, name), ...): a former second name of an entry, still accepted with a
    deprecation warning (one name per entry; ``names()`` lists the names only)."""

    def canonical(self, name: str) -> str:
        """``name``, or the name a former name now stands for (said once on stderr)."""
        for old, new in self.aliases:
            if name == old:
                warn_once(f"{self.kind} {old!r} is a former name of {new!r}, the same {self.kind}: use {new!r}")
                return new
        return name

    def _entry_points(self) -> dict:
        if self.legacy is None:
            return _entries(self.group)
        eps = dict(_entries(self.group))
        for name, ep in _entries(self.legacy).items():
            if name in eps:
                warn_once(
                    f"entry point {name!r} ({ep.value}) of the old group {self.legacy} is ignored: {self.group} "
                    f"registers {name!r} ({eps[name].value})"
                )
                continue
            warn_once(
                f"entry point {name!r} ({ep.value}) is registered in the group {self.legacy}, which is now "
                f"{self.group}: it is read, but register it in {self.group}"
            )
            eps[name] = ep
        return eps

    def names(self) -> list[str]:
        """Every registered name, sorted (no import)."""
        return sorted(self._entry_points())

    def check(self, name: str, option: str | None = None) -> str:
        """``name`` (its ``canonical`` form) if registered, else ``ValueError`` naming the option
        and the choices."""
        name = self.canonical(name)
        if name not in self._entry_points():
            label = option or self.kind
            raise ValueError(f"{label} = {name!r} is not a registered {self.kind}; choose one of {self.names()}")
        return name

    def get(self, name: str, option: str | None = None) -> type:
        """The class registered as ``name`` (imported now), checked against the base class."""
        name = self.check(name, option)
        ep = self._entry_points()[name]
        try:
            cls = ep.load()
        except Exception as err:  # a broken plugin: say which entry point
            raise ValueError(f"{self.kind} {name!r} ({ep.value}, group {self.group}) cannot be loaded: {err}") from err
        base = _resolve(self.base)
        if not (isinstance(cls, type) and issubclass(cls, base)):
            raise ValueError(f"{self.kind} {name!r} ({ep.value}) must be a subclass of {self.base}")
        return cls

    def sources(self) -> dict[str, str]:
        """name -> ``module:Class`` of each entry point (no import)."""
        return {name: ep.value for name, ep in sorted(self._entry_points().items())}


def _is_own(ep) -> bool:
    return ep.value.split(":")[0].split(".")[0] in OWN_PACKAGES


@cache
def _entries(group: str) -> dict:
    eps = {}
    for ep in metadata.entry_points(group=group):
        if ep.name in eps and eps[ep.name].value != ep.value:
            # a plugin may not take a built-in's name (nor another plugin's): the first is kept
            # unless the second is the built-in
            kept, dropped = (ep, eps[ep.name]) if _is_own(ep) and not _is_own(eps[ep.name]) else (eps[ep.name], ep)
            warn_once(
                f"entry point {ep.name!r} of group {group} is registered twice: {kept.value} is used, "
                f"{dropped.value} ignored (rename the plugin's entry point)"
            )
            ep = kept
        eps[ep.name] = ep
    return eps


def _resolve(dotted: str) -> type:
    import importlib

    module, _, name = dotted.rpartition(".")
    return getattr(importlib.import_module(module), name)


def refresh() -> None:
    """Forget the entry points read so far (after installing a plugin in this process)."""
    _entries.cache_clear()


laws = _Group("cslbench.laws", "law", "materials.AbstractMaterial")
integrators = _Group(
    "cslbench.integrators", "integrator", "integrators.AbstractIntegrator", aliases=(("equilibrium", "quasistatic"),)
)
shapes = _Group("cslbench.shapes", "specimen", "cslbench.specimens.AbstractLatticeShape", legacy="cslbench.specimens")
specimens = shapes
"""The lattice shapes' group under its Python name of before (the group itself is ``cslbench.shapes``)."""
quantities = _Group("cslbench.quantities", "quantity", "cslbench.calibration.quantities.AbstractQuantity")
"""What a calibration target measures (``cslbench.calibration.quantities``)."""


def shape(name: str, option: str | None = None):
    """The default instance of the lattice shape registered as ``name`` (the paper's size)."""
    return shapes.get(name, option)()


def lattice_integrator_names() -> list[str]:
    """The registered integrators that step a lattice (imports their classes)."""
    from integrators.interfaces import AbstractLatticeSpecimen

    return [n for n in integrators.names() if issubclass(integrators.get(n).specimen_type, AbstractLatticeSpecimen)]


STRUT_INTEGRATORS = ("strut-control",)
"""The built-in integrators of a single strut, left out of the names offered for a lattice."""


def offered_lattice_integrators() -> list[str]:
    """The integrators a lattice is offered, by name (no import): every registered one but
    ``STRUT_INTEGRATORS``.  A plugin's strut integrator is listed, and refused once its class
    is loaded (``lattice_integrator_names``)."""
    return [n for n in integrators.names() if n not in STRUT_INTEGRATORS]


def load_stepped(name: str) -> bool:
    """Whether the registered integrator ``name`` steps loads to equilibrium (a ``LoadStepping``:
    opening control, derivatives that hold past cracking where its steps converged)."""
    from integrators import LoadStepping

    return issubclass(integrators.get(name), LoadStepping)


def loadable_laws() -> dict[str, type]:
    """name -> class of every registered law that can be imported; a plugin that cannot is
    left out with a warning (asked for by name, ``laws.get`` says why)."""
    out = {}
    for n in laws.names():
        try:
            out[n] = laws.get(n)
        except ValueError as err:
            warn_once(f"{err}; the other laws are unaffected")
    return out


def law_sections() -> dict[str, tuple[str, ...]]:
    """The parameter tables the loadable registered laws read, each with the fields its laws
    declare (``parameter_names``: ``"section.field"``); imports the law classes.  A file's or
    an override's field that no law declares is refused (``materials.load_parameters``)."""
    fields: dict[str, set[str]] = {}
    for cls in loadable_laws().values():
        fields.setdefault(cls.parameter_section, set())
        for name in cls.parameter_names():
            section, _, field = name.partition(".")
            fields.setdefault(section, set()).add(field)
    return {s: tuple(sorted(f)) for s, f in sorted(fields.items())}


def declared_parameters() -> dict:
    """{``section.field``: ``materials.Parameter``} over every loadable registered law
    (``AbstractMaterial.parameter_declarations``); imports the law classes."""
    out = {}
    for cls in loadable_laws().values():
        for name, declared in cls.parameter_declarations().items():
            out.setdefault(name, declared)
    # [csl] and [ms] first, each in its declaration order (a stable sort keeps it)
    return dict(sorted(out.items(), key=lambda kv: {"csl": 0, "ms": 1}.get(kv[0].partition(".")[0], 2)))


def build_law(name: str, parameter_set, span=None, *, option: str = "law", **options):
    """The registered law ``name`` built from ``parameter_set`` for a loading of ``span``
    (``materials.LoadingSpan``, or a protocol, whose ``span()`` is taken)."""
    from materials import LoadingSpan, ParameterSet

    from .protocols import AbstractProtocol

    cls = laws.get(name, option)
    if not isinstance(parameter_set, ParameterSet):
        raise TypeError(f"parameter_set = {parameter_set!r} must be a materials.ParameterSet")
    if isinstance(span, AbstractProtocol):
        span = span.span()
    elif span is not None and not isinstance(span, LoadingSpan):
        raise TypeError(f"span = {span!r} must be a materials.LoadingSpan, a protocol or None")
    return cls.build(parameter_set, span, **options)
