"""Calibration targets: what a lattice run must measure, read from a TOML file of
``[[target]]`` tables and checked before any run.

    [[target]]
    quantity = "strength"          # one of QUANTITIES
    value = 22.0                   # the goal, in the quantity's unit
    tolerance = 0.05               # relative: met when |measured / value - 1| <= tolerance
    weight = 1.0                   # of its relative residual in the least squares
    mode = "compression"           # prism quantities: compression | tension
    rate_per_s = 3.3e-5            # nominal strain rate magnitude, 1/s

    [bounds]                       # optional: bounds of the free parameters
    "csl.G_s" = [0.05, 2.0]
"""

from __future__ import annotations

import hashlib
import json
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

from materials.files import read_text

from ..constants import MAX_RATE_PER_S, NOTCHED_MAX_STRAIN, WORK_OF_FRACTURE_END
from ..lattice.shapes import NOTCHED_SIZE_MM

QUANTITIES = {
    "strength": ("MPa", "prism", "peak |sigma_A| (parabola through the three rows about the peak)"),
    "modulus": ("MPa", "prism", "slope of sigma_A against the gauge strain, rows at 10-40 % of the peak"),
    "poisson": ("-", "prism", "-(lateral strain)/(gauge strain) slope over the same rows"),
    "strain_at_peak": ("-", "prism", "|gauge strain| at the peak (same parabola)"),
    "dif": ("-", "prism", "strength at rate_per_s / strength at reference_rate_per_s"),
    "notched_peak_load_N": ("N", "notched", "peak load of the notched tension specimen"),
    "work_of_fracture_N_per_m": (
        "N/m",
        "notched",
        "integral of load d(opening over the gauge) to the end of the run / ligament area",
    ),
}
"""Quantity -> (unit, specimen, how it is measured)."""

PHYSICAL_RANGE = {
    "strength": (0.1, 300.0),  # MPa: from a weak mortar's tension to an ultra-high-performance concrete's compression
    "modulus": (1e3, 1e5),  # MPa: lightweight to ultra-high-performance concrete
    "poisson": (0.0, 0.5),  # -: an isotropic solid's thermodynamic range
    "strain_at_peak": (1e-5, 0.05),  # -: tension at the elastic limit to confined compression
    "dif": (0.5, 20.0),  # -: the measured dynamic increase factors of concrete lie in 1-10
    "notched_peak_load_N": (1.0, 1e6),  # N: the paper's 100 x 40 mm specimen carries about 5 kN
    "work_of_fracture_N_per_m": (1.0, 1e3),  # N/m: concrete's fracture energies lie in 20-300
}
"""Quantity -> (lowest, highest) goal a target may have: a goal outside is a typo or a unit
slip (1e6 MPa for 1 MPa, N/mm for N/m), refused before any run."""

QUASI_STATIC_PER_S = 3.3e-5
"""Default strain rate of a prism target: Dilger's quasi-static rate (paper §6), 1/s."""
NOTCHED_SLOW_MM_PER_S = 1e-4
"""Default loading rate of a notched target: the paper's slow rate (§7), mm/s over the height."""

_FIELDS = {
    "quantity",
    "value",
    "tolerance",
    "weight",
    "name",
    "mode",
    "rate_per_s",
    "reference_rate_per_s",
    "integrator",
    "law",
    "max_strain",
    "stop_fraction",
    "particles_scale",
    "platen",
    "control",
}


@dataclass(frozen=True)
class Target:
    """One target: ``quantity`` of a lattice run with these settings should be ``value``
    (within ``tolerance``, relative); ``weight`` scales its relative residual."""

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

    @property
    def unit(self) -> str:
        return QUANTITIES[self.quantity][0]

    @property
    def specimen(self) -> str:
        return QUANTITIES[self.quantity][1]

    @property
    def label(self) -> str:
        return self.name or self.quantity

    def runs(self) -> list[dict]:
        """The ``lattice_run`` inputs this target needs (two for ``dif``: the rate, then the
        reference rate)."""
        rates = [self.rate_per_s] + ([self.reference_rate_per_s] if self.quantity == "dif" else [])
        return [self._run(r) for r in rates]

    def _run(self, rate: float) -> dict:
        notched = self.specimen == "notched"
        stop = self.stop_fraction
        if stop is None:
            # past the peak far enough to see it; the notched work of fracture complete, to
            # the notched study's end fraction of it
            stop = WORK_OF_FRACTURE_END if self.quantity == "work_of_fracture_N_per_m" else 0.8
        return {
            **({"platen": self.platen, "control": self.control} if notched else {}),
            "specimen": self.specimen,
            "mode": "tension" if notched else self.mode,
            "rate": float(rate),
            "integrator": self.integrator,
            "law": self.law,
            "max_strain": self.max_strain if self.max_strain is not None else (NOTCHED_MAX_STRAIN if notched else None),
            "stop_fraction": stop,
            "particles_scale": self.particles_scale,
        }


def run_key(inputs: dict) -> str:
    """A short stable name of a run's inputs (which targets share a run)."""
    return hashlib.sha256(json.dumps(inputs, sort_keys=True).encode()).hexdigest()[:12]


def _number(where, key, v, lo, hi, lo_open=True, hi_open=False):
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise ValueError(f"{where}: {key} = {v!r} must be a finite number")
    if (v <= lo if lo_open else v < lo) or (v >= hi if hi_open else v > hi):
        left, right = "(" if lo_open else "[", ")" if hi_open else "]"
        raise ValueError(f"{where}: {key} = {v!r} must lie in {left}{lo:g}, {hi:g}{right}")
    return float(v)


def _target(i: int, table: dict, source: str) -> Target:
    from .. import registry

    where = f"{source}: target {i + 1}"
    unknown = sorted(set(table) - _FIELDS)
    if unknown:
        raise ValueError(f"{where}: unknown field(s) {unknown}; valid: {sorted(_FIELDS)}")
    for key in ("quantity", "value"):
        if key not in table:
            raise ValueError(f"{where}: missing field {key!r}")
    q = table["quantity"]
    if q not in QUANTITIES:
        raise ValueError(f"{where}: quantity = {q!r} must be one of {sorted(QUANTITIES)}")
    where = f"{where} ({table.get('name') or q})"
    t = dict(table)
    t["value"] = _number(where, "value", t["value"], *PHYSICAL_RANGE[q], lo_open=False)
    t["tolerance"] = _number(where, "tolerance", t.get("tolerance", 0.05), 0.0, 1.0, hi_open=True)
    # weight 0 would be a target that measures nothing the fit sees
    t["weight"] = _number(where, "weight", t.get("weight", 1.0), 0.0, math.inf)
    if "mode" in t and t["mode"] not in ("compression", "tension"):
        raise ValueError(f"{where}: mode = {t['mode']!r} must be 'compression' or 'tension'")
    if QUANTITIES[q][1] == "notched":
        if t.get("mode", "tension") != "tension":
            raise ValueError(f"{where}: the notched specimen is loaded in tension; mode = {t['mode']!r}")
        t.pop("mode", None)
        if t.get("platen", "hinged") not in ("hinged", "fixed"):
            raise ValueError(f"{where}: platen = {t['platen']!r} must be 'hinged' or 'fixed'")
        if t.get("control", "opening") not in ("opening", "platen"):
            raise ValueError(f"{where}: control = {t['control']!r} must be 'opening' or 'platen'")
        t.setdefault("rate_per_s", NOTCHED_SLOW_MM_PER_S / NOTCHED_SIZE_MM[2])
    else:
        for key in ("platen", "control"):
            if key in t:
                raise ValueError(f"{where}: {key} belongs to the notched quantities only")
    for key in ("rate_per_s", "reference_rate_per_s"):
        if key in t:
            t[key] = _number(where, key, t[key], 0.0, MAX_RATE_PER_S)
    if "reference_rate_per_s" in t and q != "dif":
        raise ValueError(f"{where}: reference_rate_per_s belongs to quantity 'dif' only")
    if q == "dif":  # a DIF of a rate against itself is 1 whatever the parameters: it measures nothing
        rate = t.get("rate_per_s", QUASI_STATIC_PER_S)
        reference = t.get("reference_rate_per_s", QUASI_STATIC_PER_S)
        if math.isclose(rate, reference, rel_tol=1e-9):
            raise ValueError(
                f"{where}: rate_per_s = {rate:g} equals reference_rate_per_s = {reference:g} 1/s: the DIF is 1 "
                "by construction; give a rate away from the reference"
            )
    if "max_strain" in t:
        t["max_strain"] = _number(where, "max_strain", t["max_strain"], 0.0, 0.1)
    if "particles_scale" in t:
        t["particles_scale"] = _number(where, "particles_scale", t["particles_scale"], 1e-3, 1e3, lo_open=False)
    if "stop_fraction" in t:
        t["stop_fraction"] = _number(where, "stop_fraction", t["stop_fraction"], 0.0, 1.0, hi_open=True)
    if "integrator" in t:
        names = registry.lattice_integrator_names()
        if t["integrator"] not in names:
            raise ValueError(f"{where}: integrator = {t['integrator']!r} must be one of {names}")
        opening = QUANTITIES[q][1] == "notched" and t.get("control", "opening") == "opening"
        if opening and not registry.load_stepped(t["integrator"]):
            raise ValueError(
                f"{where}: control = 'opening' (the notched targets' default) needs a load-stepping "
                f"integrator, not {t['integrator']!r}; set control = 'platen'"
            )
    if "law" in t:
        registry.laws.check(t["law"], f"{where}: law")
    if "name" in t and not isinstance(t["name"], str):
        raise ValueError(f"{where}: name = {t['name']!r} must be a string")
    return Target(**t)


def load_targets(path) -> tuple[tuple[Target, ...], dict]:
    """The targets of the TOML file ``path`` and its ``[bounds]`` ({name: (lower, upper)}),
    every field checked (``ValueError`` naming the file, the target and the field)."""
    p = Path(path)
    src = f"targets = {str(p)!r}"  # the command line names it --targets
    try:
        doc = tomllib.loads(read_text(path, "targets", "targets file"))
    except tomllib.TOMLDecodeError as err:
        raise ValueError(f"targets = {str(p)!r} is not valid TOML: {err}") from None
    unknown = sorted(set(doc) - {"target", "bounds"})
    if unknown:
        raise ValueError(f"{src}: unknown table(s) {unknown}; a targets file has [[target]] tables and [bounds]")
    tables = doc.get("target")
    if not isinstance(tables, list) or not tables:
        raise ValueError(f"{src}: no [[target]] table")
    targets = tuple(_target(i, t, src) for i, t in enumerate(tables))
    seen = {}
    for i, t in enumerate(targets):  # a report, a weight, a fit could not tell the two apart
        key = json.dumps([t.quantity, t.runs()], sort_keys=True, default=str)
        if key in seen:
            raise ValueError(
                f"{src}: targets {seen[key] + 1} and {i + 1} measure the same {t.quantity} on the same runs; "
                "give one (with the weight it should have)"
            )
        seen[key] = i
        if t.label in {u.label for u in targets[:i]}:
            raise ValueError(f"{src}: two targets are named {t.label!r}; give each its own name")
    bounds = {}
    for name, pair in doc.get("bounds", {}).items():
        ok = isinstance(pair, list) and len(pair) == 2
        ok = ok and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in pair)
        if not ok or not (0 < pair[0] < pair[1] < math.inf):
            raise ValueError(f"{src}: [bounds] {name} = {pair!r} must be [lower, upper] with 0 < lower < upper")
        bounds[name] = (float(pair[0]), float(pair[1]))
    return targets, bounds
