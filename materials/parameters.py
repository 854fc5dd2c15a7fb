"""Validated, frozen parameter sets, and the loader of the shipped TOML files.

Every field carries its unit and valid range in ``_RANGES``; construction checks
each concrete value against it and raises a ``ValueError`` naming the field, its
value and the range.  Values that are JAX tracers (inside ``jit``/``vmap``) are not
checked: validation happens where a user builds the object.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from importlib import resources
from pathlib import Path

import equinox as eqx
import jax
import numpy as np

from .files import parse_toml, read_text, toml_table

INF = math.inf


@dataclass(frozen=True)
class Parameter:
    """The declaration of one parameter of a law, written once: its ``unit``, what it is
    (``description``, with its source where the paper does not give it), its valid range
    (``lo``, ``hi``, each open or closed), the ``default`` of an optional field, and whether it
    is ``static`` (it picks a code path, not a value: it cannot be traced, so not fitted).  The
    range check of a file, of an override and of ``--set``, the parameter tables of the docs,
    ``cslbench laws`` and the calibration's ``--free`` all read these declarations."""

    unit: str
    description: str
    lo: float = 0.0
    hi: float = INF
    lo_open: bool = True
    hi_open: bool = False
    default: float | None = None
    static: bool = False

    def describe(self) -> str:
        left = "(" if self.lo_open else "["
        right = ")" if self.hi_open or self.hi == INF else "]"
        return f"{left}{self.lo:g}, {self.hi:g}{right} {self.unit}".rstrip()

    def contains(self, v: np.ndarray) -> np.ndarray:
        """Elementwise membership; NaN and infinities are never inside."""
        with np.errstate(invalid="ignore"):
            above = v > self.lo if self.lo_open else v >= self.lo
            below = v < self.hi if (self.hi_open or self.hi == INF) else v <= self.hi
        return above & below & np.isfinite(v)


UNDECLARED = Parameter("", "named by its law, not declared", lo=-INF, static=True)
"""A plugin law's field without a declaration: any finite number, and not free-able (static),
for nothing says its range or that it can be traced."""


def check_range(name: str, value, rng: Parameter) -> None:
    """Raise ``ValueError`` unless every entry of the concrete ``value`` lies in ``rng``."""
    if isinstance(value, jax.core.Tracer):
        return
    arr = np.asarray(value, dtype=float)
    bad = ~rng.contains(arr)
    if np.any(bad):
        shown = arr if arr.ndim == 0 else arr[bad].ravel()[0]
        raise ValueError(f"{name} = {float(shown)!r} is outside the valid range {rng.describe()}")


def _concrete(*values) -> bool:
    return not any(isinstance(v, jax.core.Tracer) for v in values)


CSL_PARAMETERS = {
    "alpha": Parameter("(-)", "shear-normal coupling of the effective strain: shear over normal stiffness", hi=1.0),
    "E_a": Parameter("MPa", "elastic modulus of the aggregate (Eq 2)"),
    "E_c": Parameter("MPa", "elastic modulus of the mortar (Eq 2; or the Maxwell E*_c of the MS compliance, §5)"),
    "sigma_t": Parameter("MPa", "tensile strength of a strut (Eq 5)"),
    "G_t": Parameter("N/mm", "tensile fracture energy of a strut (its softening length l_t = 2 E0 G_t / sigma_t^2)"),
    "sigma_s": Parameter("MPa", "shear strength of a strut (Eq 5)"),
    "G_s": Parameter(
        "N/mm", "shear fracture energy of a strut (its softening length l_s = 2 alpha E0 G_s / sigma_s^2)"
    ),
    "sigma_c": Parameter("MPa", "compressive strength of a strut (the cut-off, Eq 6)"),
    "mu": Parameter("(-)", "friction coefficient (Eq 5)"),
    "beta": Parameter("(-)", "shape of the compression cut-off (Eq 6; not printed, 1 assumed: a circle)"),
    "kc_over_ec": Parameter(
        "(-)", "compressive hardening modulus K_c over E_c (the slope K(omega) in compression)", lo_open=False
    ),
    "c0": Parameter("mm/s", "rate constant of Eq 10, a crack-opening rate"),
    "c1": Parameter("(-)", "rate sensitivity of Eq 10", lo_open=False),
    "long_strut_margin": Parameter(
        "(-)",
        "what a strut at least as long as its l_t or l_s gets: 0 refuses it, 0 < m < 1 reduces its strengths "
        "(LDPM; not in the paper, docs/parameters.md)",
        hi=1.0,
        lo_open=False,
        hi_open=True,
        default=0.0,
        static=True,
    ),
}
"""The ``[csl]`` table, declared (paper §2-3, Eqs 1-10)."""
_CSL_DEFAULTS = {k: p.default for k, p in CSL_PARAMETERS.items() if p.default is not None}
"""Optional [csl] fields and their defaults (a file written before they existed still loads)."""


class CSLParameters(eqx.Module):
    """Meso-scale parameters of the CSL strut law (paper §2-3, Eqs 1-10).

    Every field is a float, declared with its unit, meaning and range in ``CSL_PARAMETERS``;
    all but ``long_strut_margin`` are pytree leaves, so a law can be ``vmap``-ped over them.

    - ``long_strut_margin`` m (-), [0, 1), static (default 0, not in the paper): what to do
      with a strut at least as long as its characteristic length l_t or l_s, whose softening
      would snap back.  m = 0 refuses it (``ValueError`` naming the strut).  0 < m < 1
      applies the LDPM strength reduction [docs/equations.md, Rate-independent CSL]: σ_t and σ_s of that strut are
      both multiplied by r = min(1, √(m l_t/l), √(m l_s/l)), so that its regularised l_t, l_s
      are at least l/m; the fracture energies G_t, G_s are kept (``strut_strengths``).

    Cross-field conditions (checked): ``sigma_s >= mu*sigma_t`` (else the hyperbola of
    Eq 5 does not pass through sigma_t in tension), and ``beta >= (sigma_s/sigma_c)**2``
    (else the cut-off undercuts the hyperbola at omega = 0 and sigma0 jumps there).
    """

    alpha: float
    E_a: float
    E_c: float
    sigma_t: float
    G_t: float
    sigma_s: float
    G_s: float
    sigma_c: float
    mu: float
    beta: float
    kc_over_ec: float
    c0: float
    c1: float
    # static: which code path the laws compile (a refusal at set-up or a per-strut reduction)
    long_strut_margin: float = eqx.field(default=0.0, static=True)

    def __check_init__(self):
        for name, rng in CSL_PARAMETERS.items():
            check_range(name, getattr(self, name), rng)
        if _concrete(self.sigma_c, self.sigma_t) and self.sigma_c <= self.sigma_t:
            raise ValueError(
                f"sigma_c = {float(self.sigma_c)!r} MPa must be > sigma_t = {float(self.sigma_t)!r} MPa "
                "(concrete is stronger in compression than in tension)"
            )
        if _concrete(self.sigma_s, self.mu, self.sigma_t) and self.sigma_s < self.mu * self.sigma_t:
            raise ValueError(
                f"sigma_s = {self.sigma_s!r} MPa must be >= mu*sigma_t = {self.mu * self.sigma_t!r} MPa "
                "(hyperbola of Eq 5)"
            )
        if _concrete(self.beta, self.sigma_s, self.sigma_c):
            beta_min = (self.sigma_s / self.sigma_c) ** 2
            if self.beta < beta_min:
                raise ValueError(
                    f"beta = {self.beta!r} must be >= (sigma_s/sigma_c)**2 = {beta_min!r} "
                    "so that the compression cut-off does not cut the hyperbola at omega = 0"
                )

    @property
    def K_c(self):
        """Compressive hardening modulus K_c = kc_over_ec * E_c (MPa)."""
        return self.kc_over_ec * self.E_c


MS_PARAMETERS = {
    "q1c": Parameter("1/MPa", "instantaneous compliance of the mortar, the paper's q1 (Eq 15)"),
    "q2": Parameter(
        "1/MPa", "aging viscoelastic compliance, the kernel q2 ln(1 + (tau/lambda0)^n) (Eqs 16-18)", lo_open=False
    ),
    "q3": Parameter(
        "1/MPa", "non-aging viscoelastic compliance, in 1/v = q3/q2 + (lambda0/t)^m (Eqs 16-18)", lo_open=False
    ),
    "q4": Parameter("1/MPa", "flow compliance, 1/eta = k0 q4 S (Eqs 19-20)", lo_open=False),
    "n": Parameter("(-)", "exponent of the viscoelastic kernel (Eqs 16-18)", hi=1.0, hi_open=True),
    "m": Parameter("(-)", "aging exponent of 1/v (Eqs 16-18)", hi=1.0, hi_open=True),
    "lambda0_days": Parameter("day", "time unit of Eqs 16-18"),
    "k0": Parameter("1/(MPa day)", "microprestress relaxation constant; inert at constant T and h (assumed 1e-4)"),
    "k1": Parameter(
        "MPa/K", "microprestress source constant (Eq 20); inert at constant T and h (assumed 1e-3)", lo_open=False
    ),
    "age_at_loading_days": Parameter("day", "age t0 of the concrete when loading starts"),
}
"""The ``[ms]`` table, declared (paper §4, B3 basic creep of the mortar)."""


class MSParameters(eqx.Module):
    """Microprestress-Solidification (B3 basic creep) parameters of the mortar (paper §4):
    every field a float, declared with its unit, meaning and range in ``MS_PARAMETERS``."""

    q1c: float
    q2: float
    q3: float
    q4: float
    n: float
    m: float
    lambda0_days: float
    k0: float
    k1: float
    age_at_loading_days: float

    def __check_init__(self):
        for name, rng in MS_PARAMETERS.items():
            check_range(name, getattr(self, name), rng)


@dataclass(frozen=True)
class ParameterSet:
    """A loaded parameter file: CSL and MS parameters plus provenance.

    ``E_c_source`` says where ``csl.E_c`` came from: ``"file"`` or the Maxwell
    equivalent of the MS compliance at a loading duration (paper §5).
    """

    csl: CSLParameters
    ms: MSParameters
    source: str
    E_c_source: str
    extra: dict = field(default_factory=dict)
    """Tables of the file other than [csl] and [ms], as read: the sections of laws from
    other packages, which validate their own (``AbstractMaterial.parameter_section``)."""

    def section(self, name: str):
        """The table ``name``: the validated ``CSLParameters``/``MSParameters`` for
        ``"csl"``/``"ms"``, else the raw dict of an extra table."""
        if name == "csl":
            return self.csl
        if name == "ms":
            return self.ms
        if name in self.extra:
            return self.extra[name]
        raise ValueError(
            f"the parameter set {self.source!r} has no [{name}] table; tables: {['csl', 'ms', *sorted(self.extra)]}"
        )

    def to_dict(self) -> dict:
        return {
            "source": self.source,
            "E_c_source": self.E_c_source,
            "csl": module_to_dict(self.csl),
            "ms": module_to_dict(self.ms),
            **{k: dict(v) for k, v in self.extra.items()},
        }


def module_to_dict(module: eqx.Module) -> dict:
    """The fields of a parameter module as plain floats (for JSON metadata)."""
    return {f.name: float(np.asarray(getattr(module, f.name))) for f in fields(module)}


def _build(cls, table: dict, section: str, ranges: dict, defaults: dict | None = None):
    names = set(ranges)
    unknown = sorted(set(table) - names)
    if unknown:
        raise ValueError(f"[{section}] has unknown field(s) {unknown}; valid fields: {sorted(names)}")
    table = {**(defaults or {}), **table}
    missing = sorted(names - set(table))
    if missing:
        raise ValueError(f"[{section}] is missing field(s) {missing}")
    values = {}
    for name in ranges:
        v = table[name]
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise ValueError(f"[{section}] {name} = {v!r} must be a number in {ranges[name].describe()}")
        values[name] = float(v)
    return cls(**values)


DEFAULT_PARAMETERS = "cusatis2011.toml"
SHIPPED_SETS = ("cusatis2011", "cusatis2011-si", "dilger-calibrated")
"""Parameter sets shipped in ``materials/data`` and selected by name (``--params NAME``):
``cusatis2011``, the paper's set as printed (the default); ``cusatis2011-si``, the same with
E_a = 30 000 MPa and c0 = 1e-2 mm/s, labelled as the misprint hypothesis it is;
``dilger-calibrated``, the output of ``cslbench calibrate`` from ``cusatis2011-si`` against the
paper's own results (its targets and report in ``materials/data/dilger-calibrated/``)."""


def load_parameters(path: str | Path | None = None, *, sections=(), **overrides) -> ParameterSet:
    """Load and validate a parameter file (the paper's set when ``path`` is None); ``path``
    may also name a shipped set (``SHIPPED_SETS``: ``"cusatis2011"``, ``"cusatis2011-si"``,
    ``"dilger-calibrated"``).

    The file has tables ``[csl]`` and ``[ms]``.  ``csl.E_c`` may be given as a number
    (MPa) or left out in favour of ``csl.E_c_from_ms_duration_s``: then E_c is the
    Maxwell-equivalent mortar modulus E*_c of the MS compliance for that loading
    duration at the age ``ms.age_at_loading_days`` (paper §5).

    Keyword ``overrides`` replace single fields after loading, named
    ``"csl.sigma_t"`` style or by bare field name; e.g.
    ``load_parameters(**{"csl.c1": 0.0})``.

    ``sections`` names further tables the file may hold (the ``parameter_section`` of laws
    from other packages, ``cslbench.registry`` passes them); they are kept as read in
    ``ParameterSet.extra`` for their law to validate.  Any other table is an error.  Given as
    a mapping {table: its fields}, a field of such a table that is not declared, or whose
    value is not a number (a boolean is not), is an error too.
    """
    if path is None or (isinstance(path, str) and path in SHIPPED_SETS and not Path(path).is_file()):
        name = DEFAULT_PARAMETERS if path is None else f"{path}.toml"
        text = resources.files("materials").joinpath("data", name).read_text()
        source = f"materials/data/{name}"
    else:
        text = read_text(path, "params", "parameter file")
        source = str(Path(path))
    doc = parse_toml(text, f"params = {source!r}")
    return parameters_from_tables(doc, source, sections=sections, **overrides)


def parameters_from_tables(doc: dict, source: str, *, sections=(), named=None, **overrides) -> ParameterSet:
    """The ``ParameterSet`` of a parameter file's parsed tables ``doc`` ({"csl": {...}, "ms":
    {...}, ...}), checked as ``load_parameters`` checks a file; ``source`` labels it (a test
    spec's ``[parameters]`` tables are read this way); ``named`` says in a message where the
    tables are and what a table is called there (``("[parameters]", "parameters.")`` for a
    spec's), where the file's ``params = SOURCE`` and ``[csl]`` would mislead."""
    said, prefix = named or (f"params = {source!r}", "")
    extra_names = sorted(set(sections) - {"csl", "ms"})
    valid = ["csl", "ms", *extra_names]
    unknown = sorted(set(doc) - set(valid))
    if unknown:
        raise ValueError(f"{said} has unknown table(s) {unknown}; valid tables: {valid}")
    csl_table = dict(doc.get("csl", {}))
    ms_table = dict(doc.get("ms", {}))
    extra = {name: dict(doc[name]) for name in extra_names if name in doc}
    fields = {"csl": set(CSL_PARAMETERS) | set(_CSL_DEFAULTS) | {"E_c_from_ms_duration_s"}, "ms": set(MS_PARAMETERS)}
    for key, value in overrides.items():
        section, _, name = key.rpartition(".")
        if not section:
            if name not in fields["csl"] | fields["ms"]:
                raise ValueError(f"overrides = {key!r}: no field {name!r} in [csl] or [ms]")
            section = "csl" if name in fields["csl"] else "ms"
        if section not in valid:
            raise ValueError(f"overrides = {key!r}: no table [{section}]; valid tables: {valid}")
        if section in fields and name not in fields[section]:  # the override's, not the file's
            raise ValueError(
                f"overrides = {key!r}: [{section}] has no field {name!r}; its fields: {sorted(fields[section])}"
            )
        if section in extra_names:
            extra.setdefault(section, {})[name] = value
            continue
        {"csl": csl_table, "ms": ms_table}[section][name] = value
        if section == "csl" and name == "E_c":
            csl_table.pop("E_c_from_ms_duration_s", None)
    # every structural problem of the file at once (missing tables, unknown or missing fields)
    problems = [
        f"there is no [{prefix}{name}] table"
        for name, table in (("csl", csl_table), ("ms", ms_table))
        if name not in doc and not table
    ]
    for name, table, ranges, defaults in (
        ("csl", csl_table, CSL_PARAMETERS, {**_CSL_DEFAULTS, "E_c": 0.0}),
        ("ms", ms_table, MS_PARAMETERS, {}),
    ):
        if name in doc or table:
            known = set(ranges) | ({"E_c_from_ms_duration_s"} if name == "csl" else set())
            if set(table) - known:
                problems.append(f"[{name}] has unknown field(s) {sorted(set(table) - known)}")
            missing = sorted(set(ranges) - set(table) - set(defaults))
            if missing:
                problems.append(f"[{name}] is missing field(s) {missing}")
    if isinstance(sections, dict):  # the laws' declared fields: one check for every plugin table
        for name, table in extra.items():
            declared = sections.get(name, ())
            unknown = sorted(set(table) - set(declared))
            if unknown:
                problems.append(f"[{name}] has unknown field(s) {unknown}; its laws declare {list(declared)}")
            problems += [
                f"[{name}] {key} = {value!r} must be a number"
                for key, value in table.items()
                if key in declared and (isinstance(value, bool) or not isinstance(value, (int, float)))
            ]
    if problems:
        raise ValueError(f"{said}: " + "; ".join(problems))
    try:  # a value out of range: the message says where it came from
        ms = _build(MSParameters, ms_table, "ms", MS_PARAMETERS)

        duration = csl_table.pop("E_c_from_ms_duration_s", None)
        if "E_c" in csl_table and duration is not None:
            raise ValueError("[csl] give either E_c or E_c_from_ms_duration_s, not both")
        if "E_c" not in csl_table:
            if duration is None:
                raise ValueError("[csl] is missing E_c (or E_c_from_ms_duration_s)")
            check_range("E_c_from_ms_duration_s", duration, Parameter("s", "loading duration of the Maxwell E*_c"))
            from .compliance import maxwell_equivalent

            csl_table["E_c"], _ = maxwell_equivalent(float(duration), ms)
            e_c_source = f"Maxwell-equivalent E*_c of the MS compliance, t_load = {float(duration):g} s"
        else:
            e_c_source = "file"
        csl = _build(CSLParameters, csl_table, "csl", CSL_PARAMETERS, _CSL_DEFAULTS)
    except ValueError as err:
        where = said + (f" with overrides {sorted(overrides)}" if overrides else "")
        raise ValueError(f"{where}: {err}") from None
    if overrides:  # the label says what was changed, so a header or report built from it does too
        source += " with " + ", ".join(f"{k} = {v!r}" for k, v in overrides.items())
    return ParameterSet(csl=csl, ms=ms, source=source, E_c_source=e_c_source, extra=extra)


def parameter_set(params=None, *, sections=(), **overrides) -> ParameterSet:
    """A ``ParameterSet`` from what a run function accepts as ``params``: None (the
    paper's set), a TOML file path, a dict of overrides of the paper's set (JSON-ready,
    so sweeps can hash it; e.g. ``{"ms.age_at_loading_days": 90}``) or a ``ParameterSet``
    (returned as is).  ``overrides`` apply on top (not to a ``ParameterSet``)."""
    if isinstance(params, ParameterSet):
        if overrides:
            raise ValueError(f"overrides {sorted(overrides)} cannot apply to a ParameterSet; pass a file or None")
        return params
    if isinstance(params, dict):
        return load_parameters(None, sections=sections, **{**params, **overrides})
    if params is None or isinstance(params, (str, Path)):
        return load_parameters(params, sections=sections, **overrides)
    raise ValueError(f"params = {params!r} must be None, a file path, a dict of overrides or a ParameterSet")


def parameter_tables(ps: ParameterSet) -> dict[str, dict]:
    """{table: {field: value}} of ``ps`` as a parameter file holds it: [csl] (E_c as the number
    it is), [ms] and the extra tables, every number a float."""
    return {
        "csl": module_to_dict(ps.csl),
        "ms": module_to_dict(ps.ms),
        **{n: {k: v if isinstance(v, (bool, str)) else float(v) for k, v in t.items()} for n, t in ps.extra.items()},
    }


def write_parameters(ps: ParameterSet, path, header: str = "") -> Path:
    """Write ``ps`` as a complete parameter TOML file that ``load_parameters`` reads back to
    the same values (E_c as a number; every field of [csl] and [ms], and the extra tables);
    ``header`` lines become comments at the top.  Returns the path."""
    lines = [f"# {line}".rstrip() for line in header.splitlines()]
    for name, table in parameter_tables(ps).items():
        lines += ["", *toml_table(name, table)]
    path = Path(path)
    path.write_text("\n".join(lines).lstrip("\n") + "\n")
    return path
