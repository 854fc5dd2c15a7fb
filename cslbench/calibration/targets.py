"""Calibration targets: what runs must measure, read from a TOML file of ``[[target]]``
tables and checked before any run.  The fields beyond the common ones are the quantity's
(``quantities.AbstractQuantity.fields``).

    [[target]]
    quantity = "strength"          # a registered quantity (cslbench.registry.quantities)
    value = 22.0                   # the goal, in the quantity's unit
    tolerance = 0.05               # relative: met when |measured / value - 1| <= tolerance
    weight = 1.0                   # of its relative residual in the least squares
    mode = "compression"           # prism quantities: compression | tension
    rate_per_s = 3.3e-5            # nominal strain rate magnitude, 1/s

    [[target]]                     # a creep curve: one target per time
    quantity = "creep_compliance"
    times_days = [1.0, 10.0, 100.0]   # after loading, at age_days
    value = [4.1e-5, 4.6e-5, 5.2e-5]  # 1/MPa
    age_days = 28.0

    [bounds]                       # optional: bounds of the free parameters
    "csl.G_s" = [0.05, 2.0]
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from dataclasses import dataclass
from pathlib import Path

from materials.files import parse_toml, read_text

from .quantities import QUASI_STATIC_PER_S, _number, quantity

COMMON_FIELDS = ("quantity", "value", "tolerance", "weight", "name", "law")
"""The fields every target has; a quantity adds its own (``AbstractQuantity.fields``)."""


@dataclass(frozen=True)
class Target:
    """One target: ``quantity`` (a registered quantity's name) of runs with these settings
    should be ``value`` (within ``tolerance``, relative); ``weight`` scales its relative
    residual.  The lattice quantities' settings are fields; another quantity's own fields
    (a creep time) are in ``options``, read with ``option(name)``."""

    quantity: str
    value: float
    tolerance: float = 0.05
    weight: float = 1.0
    name: str = ""
    mode: str = "compression"
    rate_per_s: float = QUASI_STATIC_PER_S
    reference_rate_per_s: float = QUASI_STATIC_PER_S
    integrator: str = "quasistatic"
    law: str = "csl-rate"
    max_strain: float | None = None
    stop_fraction: float | None = None
    platen: str = "hinged"
    """Notched targets: the driven platen, ``"hinged"`` as the paper loads it (§7) or ``"fixed"``."""
    control: str = "opening"
    """Notched targets: what grows at the rate, ``"opening"`` (across the notches, as a laboratory
    keeps the post-peak stable; its work of fracture moves 2 % under ``--refine 2`` where platen
    control's moves 4 %, docs/integrators.md) or ``"platen"`` (which a dynamic integrator needs)."""
    particles_scale: float | None = None
    """The lattice of this target's runs, if not the calibration's (e.g. a notched specimen
    that needs more particles than the prism)."""
    seeds: tuple | None = None
    """The lattices (placement seeds) this target is the mean over, if not the calibration's
    (``--seeds``, or its one ``--seed``)."""
    options: tuple = ()
    """((field, value), ...): the quantity's own fields that are not attributes here."""

    @property
    def measured(self):
        """The quantity, an ``AbstractQuantity`` instance (``cslbench.registry.quantities``)."""
        return quantity(self.quantity)

    @property
    def unit(self) -> str:
        return self.measured.unit

    @property
    def specimen(self) -> str:
        return self.measured.specimen

    @property
    def label(self) -> str:
        return self.name or self.quantity

    @property
    def tolerance_text(self) -> str:
        """The tolerance as a percentage, to three digits (0.03 is "3%", 1e-4 "0.01%")."""
        return f"{100 * self.tolerance:.3g}%"

    def option(self, name: str):
        """The field ``name`` of this target: an attribute, one of ``options``, or the
        quantity's default for it."""
        if name in _OWN:
            return getattr(self, name)
        given = dict(self.options)
        return given[name] if name in given else self.measured.fields[name]

    def runs(self) -> list[dict]:
        """The inputs of the runs this target needs (``AbstractQuantity.runs``; two for
        ``dif``: the rate, then the reference rate)."""
        return self.measured.runs(self)


_OWN = {f.name for f in dataclasses.fields(Target)} - {"options"}


def run_key(inputs: dict) -> str:
    """A short stable name of a run's inputs (which targets share a run)."""
    return hashlib.sha256(json.dumps(inputs, sort_keys=True).encode()).hexdigest()[:12]


def _unknown(fields: list[str], name: str) -> str:
    """Why the ``fields`` are not ``name``'s: the quantities they belong to, where some do."""
    from .. import registry

    owners = {}
    for other in registry.quantities.names():
        if other != name:
            for f in set(fields) & set(quantity(other).fields):
                owners.setdefault(f, []).append(other)
    orphans = [f for f in fields if f not in owners]
    parts = [f"unknown field(s) {orphans}"] if orphans else []
    for f in fields:
        who = owners.get(f)
        if not who:
            continue
        if len(who) == 1:
            parts.append(f"{f} belongs to quantity {who[0]!r} only")
        else:
            specimens = {quantity(o).specimen for o in who}
            kind = f"the {specimens.pop()} quantities" if len(specimens) == 1 else "the quantities"
            parts.append(f"{f} belongs to {kind} only ({', '.join(who)})")
    return "; ".join(parts)


def _targets(i: int, table: dict, source: str) -> list[Target]:
    """The targets of the ``[[target]]`` table number ``i`` (several for a curve)."""
    from .. import registry

    where = f"{source}: target {i + 1}"
    if not isinstance(table, dict):
        raise ValueError(f"{where}: a [[target]] must be a table, not {table!r}")
    for key in ("quantity", "value"):
        if key not in table:
            raise ValueError(f"{where}: missing field {key!r}")
    q = table["quantity"]
    if not isinstance(q, str) or q not in registry.quantities.names():
        raise ValueError(
            f"{where}: quantity = {q!r} must be one of {registry.quantities.names()} "
            "(the quantities registered under the entry-point group cslbench.quantities)"
        )
    measured = quantity(q)
    valid = set(COMMON_FIELDS) | set(measured.fields)
    unknown = sorted(set(table) - valid)
    if unknown:
        raise ValueError(f"{where}: {_unknown(unknown, q)}; the fields of quantity {q!r}: {sorted(valid)}")
    if "name" in table and not isinstance(table["name"], str):
        raise ValueError(f"{where}: name = {table['name']!r} must be a string")
    out = []
    for t in measured.expand(dict(table), f"{where} ({table.get('name') or q})"):
        at = f"{where} ({t.get('name') or q})"
        t["value"] = _number(at, "value", t["value"], *measured.physical_range, lo_open=False)
        t["tolerance"] = _number(at, "tolerance", t.get("tolerance", 0.05), 0.0, 1.0, hi_open=True)
        # weight 0 would be a target that measures nothing the fit sees
        t["weight"] = _number(at, "weight", t.get("weight", 1.0), 0.0, math.inf)
        measured.check(t, at)
        t.setdefault("law", measured.default_law)
        if not isinstance(t["law"], str):
            raise ValueError(
                f"{at}: law = {t['law']!r} must be a law's name (a string), one of {registry.laws.names()}"
            )
        registry.laws.check(t["law"], f"{at}: law")
        own = {k: v for k, v in t.items() if k in _OWN}
        out.append(Target(**own, options=tuple(sorted((k, v) for k, v in t.items() if k not in _OWN))))
    return out


def load_targets(path) -> tuple[tuple[Target, ...], dict]:
    """The targets of the TOML file ``path`` and its ``[bounds]`` ({name: (lower, upper)}),
    every field checked (``ValueError`` naming the file, the target and the field)."""
    p = Path(path)
    src = f"targets = {str(p)!r}"  # the command line names it --targets
    doc = parse_toml(read_text(path, "targets", "targets file"), src)
    unknown = sorted(set(doc) - {"target", "bounds"})
    if unknown:
        raise ValueError(f"{src}: unknown table(s) {unknown}; a targets file has [[target]] tables and [bounds]")
    tables = doc.get("target")
    if not isinstance(tables, list) or not tables:
        raise ValueError(f"{src}: no [[target]] table")
    targets = tuple(t for i, table in enumerate(tables) for t in _targets(i, table, src))
    seen = {}
    for i, t in enumerate(targets):  # a report, a weight, a fit could not tell the two apart
        key = json.dumps([t.quantity, t.runs(), t.options, t.seeds], sort_keys=True, default=str)
        if key in seen:
            raise ValueError(
                f"{src}: targets {seen[key] + 1} and {i + 1} measure the same {t.quantity} on the same runs; "
                "give one (with the weight it should have)"
            )
        seen[key] = i
        if t.label in {u.label for u in targets[:i]}:
            raise ValueError(f"{src}: two targets are named {t.label!r}; give each its own name")
    bounds = {}
    if not isinstance(doc.get("bounds", {}), dict):
        raise ValueError(f"{src}: [bounds] must be one table of name = [lower, upper] (not [[bounds]])")
    for name, pair in doc.get("bounds", {}).items():
        ok = isinstance(pair, list) and len(pair) == 2
        ok = ok and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in pair)
        if not ok or not (0 < pair[0] < pair[1] < math.inf):
            raise ValueError(f"{src}: [bounds] {name} = {pair!r} must be [lower, upper] with 0 < lower < upper")
        bounds[name] = (float(pair[0]), float(pair[1]))
    return targets, bounds
