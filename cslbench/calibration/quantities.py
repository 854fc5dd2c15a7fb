"""What a calibration target measures: each quantity an ``AbstractQuantity`` (its unit, its
specimen, the runs it needs, the measurement on their rows and when its forward-mode derivative
holds), registered by name under the entry-point group ``cslbench.quantities``, the built-ins
as a plugin's would be.  The measurements are written once in ``jax.numpy``, so that their
derivatives with respect to the free parameters follow from the rows' derivatives by ``jvp``
(the discrete choices, which rows, are taken on the values and held)."""

from __future__ import annotations

import abc
import math
from dataclasses import dataclass
from typing import ClassVar

import jax
import jax.numpy as jnp
import numpy as np

import materials  # noqa: F401  (float64 everywhere: importing materials switches JAX to x64)

from ..constants import MAX_RATE_PER_S, NOTCHED_MAX_STRAIN, WORK_OF_FRACTURE_END
from ..lattice.shapes import NOTCHED_SIZE_MM

ELASTIC_BRANCH = (0.1, 0.4)
"""Rows whose |sigma_A| lies between these fractions of the peak, before it: the elastic
branch the modulus and Poisson's ratio are fitted on (the 40 % chord of ASTM C469)."""
COLUMNS = ("sigma_A_MPa", "gauge_strain", "lateral_strain")
"""The observations a lattice quantity reads."""
QUASI_STATIC_PER_S = 3.3e-5
"""Default strain rate of a prism target: Dilger's quasi-static rate (paper §6), 1/s."""
NOTCHED_SLOW_MM_PER_S = 1e-4
"""Default loading rate of a notched target: the paper's slow rate (§7), mm/s over the height."""


@dataclass
class RunRows:
    """One run's rows as a quantity reads them: ``columns`` {name: (rows,)} (the quantity's
    ``columns``), their
    derivatives ``tangents`` {name: (rows, p)} (None without), and the specimen's ``area``
    (mm², of the loaded face), ``gauge`` (mm) and ``ligament`` (mm², the section a crack separates).  For a
    load-stepped run, ``residual_ratio`` (rows,) of its accepted steps and the ``rtol`` they
    were solved to (None for dynamic relaxation and explicit runs): what
    ``derivative_caveat`` reads."""

    columns: dict
    tangents: dict | None
    area: float
    gauge: float
    ligament: float = float("nan")
    residual_ratio: np.ndarray | None = None
    rtol: float | None = None

    @classmethod
    def from_result(
        cls, res, area: float = 1.0, gauge: float = 1.0, ligament: float = float("nan"), columns=COLUMNS
    ) -> RunRows:
        """The rows of a run's result: its ``columns``, their tangents, and for a load-stepped
        run (the kind whose integrator has an ``rtol``) the residual ratios and the ``rtol`` its
        integrator solved to."""
        stepped = "rtol" in res.meta.get("integrator", {}) and "residual_ratio" in res.data
        return cls(
            {k: res.data[k].to_numpy() for k in columns},
            res.tangents,
            area,
            gauge,
            ligament,
            res.data["residual_ratio"].to_numpy() if stepped else None,
            float(res.meta["integrator"]["rtol"]) if stepped else None,
        )


class _Choices:
    """The discrete choices of one measurement (the peak row, the elastic rows), made on the
    values at its first, concrete, evaluation and replayed in the same order when the
    measurement is traced for its ``jvp``."""

    def __init__(self):
        self.made, self.at = [], None

    def __call__(self, choose, y):
        if self.at is None:
            self.made.append(choose(np.asarray(y)))
            return self.made[-1]
        self.at += 1
        return self.made[self.at - 1]

    def replay(self):
        self.at = 0


def _peak(ch, y):
    """(peak value, fractional row u of the peak, k): the vertex of the parabola through the
    three rows about the largest ``y`` (the row itself at either end)."""
    k = ch(lambda v: int(np.argmax(v)), y)
    if k == 0 or k == y.shape[0] - 1:
        return y[k], 0.0, k
    a, b, c = y[k - 1], y[k], y[k + 1]
    curv = a - 2.0 * b + c
    u = jnp.where(curv < 0, 0.5 * (a - c) / jnp.where(curv < 0, curv, -1.0), 0.0)
    return b - 0.25 * (a - c) * u, u, k


def _at(x, u, k):
    """``x`` at the fractional row k + u (the quadratic through rows k − 1, k, k + 1)."""
    if k == 0 or k == x.shape[0] - 1:
        return x[k]
    return x[k] + 0.5 * u * (x[k + 1] - x[k - 1]) + 0.5 * u**2 * (x[k + 1] - 2.0 * x[k] + x[k - 1])


def _branch(yv):
    k = int(np.argmax(yv))
    lo, hi = ELASTIC_BRANCH
    return np.flatnonzero((yv >= lo * yv[k]) & (yv <= hi * yv[k]) & (np.arange(yv.size) < k))


def _elastic_rows(ch, y):
    lo, hi = ELASTIC_BRANCH
    rows = ch(_branch, y)
    if rows.size < 3:
        raise ValueError(
            f"only {rows.size} recorded rows on the elastic branch ({lo:g}-{hi:g} of the peak): record more rows "
            "(a smaller record_every, more steps) to fit the modulus"
        )
    return rows


def _slope(x, y):
    x, y = x - jnp.mean(x), y - jnp.mean(y)
    return jnp.sum(x * y) / jnp.sum(x * x)


def _strength(ch, c):
    return _peak(ch, jnp.abs(c["sigma_A_MPa"]))[0]


def _strain_at_peak(ch, c):
    _, u, k = _peak(ch, jnp.abs(c["sigma_A_MPa"]))
    return jnp.abs(_at(c["gauge_strain"], u, k))


def _modulus(ch, c):
    rows = _elastic_rows(ch, jnp.abs(c["sigma_A_MPa"]))
    return _slope(c["gauge_strain"][rows], c["sigma_A_MPa"][rows])


def _poisson(ch, c):
    rows = _elastic_rows(ch, jnp.abs(c["sigma_A_MPa"]))
    return -_slope(c["gauge_strain"][rows], c["lateral_strain"][rows])


CONVERGED = 2.0
"""A step counts as converged when its ``residual_ratio`` is at most this many times the
``rtol`` it was solved to (the test is ``r <= rtol * reaction + 1e-9 N``, so a converged step
can sit a little above ``rtol``)."""


def _number(where, key, v, lo, hi, lo_open=True, hi_open=False):
    """``v`` as a float in the interval (``ValueError`` naming ``where`` and ``key`` else)."""
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise ValueError(f"{where}: {key} = {v!r} must be a finite number")
    if (v <= lo if lo_open else v < lo) or (v >= hi if hi_open else v > hi):
        left, right = "(" if lo_open else "[", ")" if hi_open else "]"
        raise ValueError(f"{where}: {key} = {v!r} must lie in {left}{lo:g}, {hi:g}{right}")
    return float(v)


class AbstractQuantity(abc.ABC):
    """What a target measures.  A subclass states its ``name`` (the targets file's
    ``quantity``), ``unit``, ``specimen`` (``"prism"``, ``"notched"`` or ``"strut"``: what its
    runs load), a one-line ``description``, the ``physical_range`` (lowest, highest) a goal may
    have (outside it is a typo or a unit slip, refused before any run), the target ``fields`` it
    reads beyond the common ones ({name: default}), the ``columns`` of the rows it reads and its
    ``default_law``; and implements ``runs`` (the specs' inputs), ``value`` (the measurement, in
    ``jax.numpy``) and, where it may be differentiated, ``forward_mode`` and
    ``derivative_caveat``.  Register it under the entry-point group ``cslbench.quantities``
    (docs/calibration.md, "A quantity of your own"); it is then a ``quantity`` of any targets
    file."""

    name: ClassVar[str]
    unit: ClassVar[str]
    specimen: ClassVar[str]
    description: ClassVar[str]
    physical_range: ClassVar[tuple[float, float]]
    fields: ClassVar[dict] = {}
    columns: ClassVar[tuple] = COLUMNS
    default_law: ClassVar[str] = "csl-rate"

    def expand(self, table: dict, where: str) -> list[dict]:
        """The targets one ``[[target]]`` table stands for (one; a curve's several points)."""
        return [table]

    def check(self, t: dict, where: str) -> None:  # noqa: B027  (a quantity without fields checks nothing)
        """Check and normalise the quantity's own fields of the target table ``t`` in place
        (``ValueError`` naming ``where`` and the field)."""

    @abc.abstractmethod
    def runs(self, target) -> list[dict]:
        """The inputs of the runs ``target`` needs, each a dict whose ``"kind"`` names the spec
        (``"lattice"``: ``LatticeTest``'s options; ``"creep"``: ``CreepTest``'s), in order."""

    @abc.abstractmethod
    def value(self, ch, cols: list[dict], runs: list[RunRows], target):
        """The measured value (a ``jax.numpy`` scalar) from the runs' columns ``cols``;
        ``ch(choose, y)`` makes (and replays) a discrete choice on the values."""

    def forward_mode(self, target) -> str | None:
        """None where a forward-mode derivative run of ``target`` may hold (then
        ``derivative_caveat`` judges its rows), else why not: the fit takes secants."""
        return "its runs carry no tangents"

    def derivative_caveat(self, runs: list[RunRows]) -> str | None:
        """None where the forward-mode derivative on ``runs`` is the derivative of the response."""
        return "its runs carry no tangents"

    def describe_run(self, target) -> str:
        """The report's one-line account of the runs."""
        return ", ".join(f"{k} {v}" for k, v in self.runs(target)[0].items() if k != "kind")


LATTICE_FIELDS = {
    "mode": "compression",
    "rate_per_s": QUASI_STATIC_PER_S,
    "integrator": "quasistatic",
    "max_strain": None,
    "stop_fraction": None,
    "particles_scale": None,
    "seeds": None,
}
"""The target fields of a lattice quantity ({name: default}; ``Target`` documents each)."""


class LatticeQuantity(AbstractQuantity):
    """A quantity of uniaxial lattice runs (``LatticeTest``) on the prism: the target fields
    ``LATTICE_FIELDS``, one run at ``rate_per_s`` (``rates``), its derivative through a
    load-stepping integrator where every step to the measured rows converged.  A plugin's
    prism quantity subclasses it and writes ``value``."""

    specimen: ClassVar[str] = "prism"
    fields: ClassVar[dict] = LATTICE_FIELDS
    stop: ClassVar[float] = 0.8
    """The runs end at this fraction of the peak, past it: far enough to see it."""

    def check(self, t, where):
        if "mode" in t and t["mode"] not in ("compression", "tension"):
            raise ValueError(f"{where}: mode = {t['mode']!r} must be 'compression' or 'tension'")
        for key in ("rate_per_s", "reference_rate_per_s"):
            if key in t:
                t[key] = _number(where, key, t[key], 0.0, MAX_RATE_PER_S)
        if "max_strain" in t:
            t["max_strain"] = _number(where, "max_strain", t["max_strain"], 0.0, 0.1)
        if "particles_scale" in t:
            t["particles_scale"] = _number(where, "particles_scale", t["particles_scale"], 1e-3, 1e3, lo_open=False)
        if "stop_fraction" in t:
            t["stop_fraction"] = _number(where, "stop_fraction", t["stop_fraction"], 0.0, 1.0, hi_open=True)
        if "seeds" in t:
            from ..cli_checks import seeds

            if not isinstance(t["seeds"], list):
                raise ValueError(f"{where}: seeds = {t['seeds']!r} must be a list of integers >= 0, e.g. [0, 1, 2, 3]")
            t["seeds"] = seeds(f"{where}: seeds", t["seeds"])
        if "integrator" in t:
            from .. import registry

            names = registry.lattice_integrator_names()
            if t["integrator"] not in names:
                raise ValueError(f"{where}: integrator = {t['integrator']!r} must be one of {names}")

    def rates(self, target) -> list[float]:
        return [target.rate_per_s]

    def runs(self, target) -> list[dict]:
        stop = self.stop if target.stop_fraction is None else target.stop_fraction
        return [
            {
                "kind": "lattice",
                "specimen": self.specimen,
                "mode": target.mode,
                "rate": float(r),
                "integrator": target.integrator,
                "law": target.law,
                "max_strain": target.max_strain,
                "stop_fraction": stop,
                "particles_scale": target.particles_scale,
            }
            for r in self.rates(target)
        ]

    def forward_mode(self, target) -> str | None:
        from .. import registry

        if not registry.load_stepped(target.integrator):
            return f"{target.integrator} is not load-stepped (its tangents do not hold past cracking)"
        return None

    def derivative_caveat(self, runs) -> str | None:
        """The derivative of a load-stepped run is exact for every converged step (direct
        differentiation of its equilibrium).  A step accepted above its ``rtol`` is where struts
        chatter or the lattice snaps back to another equilibrium: there, and for every row after
        it, the derivative is that of a nearby equilibrium, not of the path.  So a peak
        quantity's derivative holds when every step up to the row after the peak converged (the
        work of fracture's, when every step did).  Through dynamic relaxation and explicit
        dynamics the tangent of the damped pseudo-dynamics grows without bound once struts crack."""
        for r in runs:
            if r.rtol is None or r.residual_ratio is None:
                return "not load-stepped: dynamic relaxation's tangents do not hold once struts crack"
            y = np.abs(np.asarray(r.columns["sigma_A_MPa"]))
            last = self._last_row(y)
            ratio = np.asarray(r.residual_ratio)[:last]
            bad = np.flatnonzero(ratio > CONVERGED * r.rtol)
            if bad.size:
                return (
                    f"step {int(bad[0])} accepted at residual ratio {ratio[bad[0]]:.2g} > rtol {r.rtol:g} "
                    "(chattering struts or a snap-back) before the measured rows end"
                )
        return None

    def _last_row(self, y) -> int:
        """The rows the measurement reads end before this row (the row after the peak)."""
        return min(int(np.argmax(y)) + 2, y.size)

    def describe_run(self, target) -> str:
        return (
            f"{self.specimen} {self.runs(target)[0]['mode']} {target.rate_per_s:g}/s, {target.integrator}, {target.law}"
        )


class ElasticQuantity(LatticeQuantity):
    """A quantity of the elastic branch, before the struts crack: its forward-mode derivative
    is that of the response through every integrator (tested against central differences)."""

    def forward_mode(self, target):
        return None

    def derivative_caveat(self, runs):
        return None


class Strength(LatticeQuantity):
    name = "strength"
    unit = "MPa"
    description = "peak |sigma_A| (parabola through the three rows about the peak)"
    physical_range = (0.1, 300.0)  # a weak mortar's tension to an ultra-high-performance concrete's compression

    def value(self, ch, cols, runs, target):
        return _strength(ch, cols[0])


class Modulus(ElasticQuantity):
    name = "modulus"
    unit = "MPa"
    description = "slope of sigma_A against the gauge strain, rows at 10-40 % of the peak"
    physical_range = (1e3, 1e5)  # lightweight to ultra-high-performance concrete

    def value(self, ch, cols, runs, target):
        return _modulus(ch, cols[0])


class Poisson(ElasticQuantity):
    name = "poisson"
    unit = "-"
    description = "-(lateral strain)/(gauge strain) slope over the same rows"
    physical_range = (0.0, 0.5)  # an isotropic solid's thermodynamic range

    def value(self, ch, cols, runs, target):
        return _poisson(ch, cols[0])


class StrainAtPeak(LatticeQuantity):
    name = "strain_at_peak"
    unit = "-"
    description = "|gauge strain| at the peak (same parabola)"
    physical_range = (1e-5, 0.05)  # tension at the elastic limit to confined compression

    def value(self, ch, cols, runs, target):
        return _strain_at_peak(ch, cols[0])


class DIF(LatticeQuantity):
    name = "dif"
    unit = "-"
    description = "strength at rate_per_s / strength at reference_rate_per_s"
    physical_range = (0.5, 20.0)  # the measured dynamic increase factors of concrete lie in 1-10
    fields = {**LATTICE_FIELDS, "reference_rate_per_s": QUASI_STATIC_PER_S}

    def check(self, t, where):
        super().check(t, where)
        # a DIF of a rate against itself is 1 whatever the parameters: it measures nothing
        rate = t.get("rate_per_s", QUASI_STATIC_PER_S)
        reference = t.get("reference_rate_per_s", QUASI_STATIC_PER_S)
        if math.isclose(rate, reference, rel_tol=1e-9):
            raise ValueError(
                f"{where}: rate_per_s = {rate:g} equals reference_rate_per_s = {reference:g} 1/s: the DIF is 1 "
                "by construction; give a rate away from the reference"
            )

    def rates(self, target):
        return [target.rate_per_s, target.option("reference_rate_per_s")]

    def value(self, ch, cols, runs, target):
        return _strength(ch, cols[0]) / _strength(ch, cols[1])

    def describe_run(self, target):
        return super().describe_run(target) + f", reference {target.option('reference_rate_per_s'):g}/s"


NOTCHED_FIELDS = LATTICE_FIELDS | {"mode": "tension", "platen": "hinged", "control": "opening"}
"""A notched quantity's target fields: the lattice's, in tension only, with the driven
``platen`` (``"hinged"`` as the paper loads it, §7, or ``"fixed"``) and ``control`` (what grows
at the rate: ``"opening"`` across the notches, as a laboratory keeps the post-peak stable; its
work of fracture moves 2 % under ``--refine 2`` where platen control's moves 4 %,
docs/integrators.md; or ``"platen"``, which a dynamic integrator needs)."""


class _Notched(LatticeQuantity):
    specimen: ClassVar[str] = "notched"
    fields: ClassVar[dict] = NOTCHED_FIELDS

    def check(self, t, where):
        from .. import registry

        if t.get("mode", "tension") != "tension":
            raise ValueError(f"{where}: the notched specimen is loaded in tension; mode = {t['mode']!r}")
        t.pop("mode", None)
        if t.get("platen", "hinged") not in ("hinged", "fixed"):
            raise ValueError(f"{where}: platen = {t['platen']!r} must be 'hinged' or 'fixed'")
        if t.get("control", "opening") not in ("opening", "platen"):
            raise ValueError(f"{where}: control = {t['control']!r} must be 'opening' or 'platen'")
        t.setdefault("rate_per_s", NOTCHED_SLOW_MM_PER_S / NOTCHED_SIZE_MM[2])
        super().check(t, where)
        if (
            "integrator" in t
            and t.get("control", "opening") == "opening"
            and not registry.load_stepped(t["integrator"])
        ):
            raise ValueError(
                f"{where}: control = 'opening' (the notched targets' default) needs a load-stepping "
                f"integrator, not {t['integrator']!r}; set control = 'platen'"
            )

    def runs(self, target):
        notched = {"mode": "tension", "platen": target.platen, "control": target.control}
        if target.max_strain is None:
            notched["max_strain"] = NOTCHED_MAX_STRAIN
        return [{**r, **notched} for r in super().runs(target)]


class NotchedPeakLoad(_Notched):
    name = "notched_peak_load_N"
    unit = "N"
    description = "peak load of the notched tension specimen"
    physical_range = (1.0, 1e6)  # the paper's 100 x 40 mm specimen carries about 5 kN

    def value(self, ch, cols, runs, target):
        return _peak(ch, cols[0]["sigma_A_MPa"] * runs[0].area)[0]


class WorkOfFracture(_Notched):
    name = "work_of_fracture_N_per_m"
    unit = "N/m"
    description = "integral of load d(opening over the gauge) to the end of the run / ligament area"
    physical_range = (1.0, 1e3)  # concrete's fracture energies lie in 20-300
    stop = WORK_OF_FRACTURE_END  # complete, to the notched study's end fraction of the peak

    def value(self, ch, cols, runs, target):
        first = runs[0]
        load = cols[0]["sigma_A_MPa"] * first.area
        opening = cols[0]["gauge_strain"] * first.gauge
        return 1e3 * jnp.sum(0.5 * (load[1:] + load[:-1]) * jnp.diff(opening)) / first.ligament

    def _last_row(self, y):
        return y.size


def quantity(name) -> AbstractQuantity:
    """The quantity registered as ``name`` (``cslbench.registry.quantities``), an instance; a
    quantity instance is returned as is."""
    if isinstance(name, AbstractQuantity):
        return name
    from .. import registry

    return registry.quantities.get(name, "quantity")()


def derivative_caveat(quantity_name, runs: list[RunRows]) -> str | None:
    """None where the forward-mode derivative of the quantity on ``runs`` is the derivative of
    the response; else why not, in words for the report (``AbstractQuantity.derivative_caveat``)."""
    return quantity(quantity_name).derivative_caveat(runs)


def measure(quantity_name, runs: list[RunRows], target=None):
    """(value, derivative (p,) with respect to the log-parameters, or None) of the quantity (a
    registered name or an instance) on ``runs`` (two for ``dif``: at the rate, at the
    reference); ``target`` the target whose own fields the measurement reads (a creep time)."""
    q = quantity(quantity_name)
    ch = _Choices()

    def f(*cols):
        return q.value(ch, list(cols), runs, target)

    cols = [{k: jnp.asarray(r.columns[k]) for k in r.columns} for r in runs]
    value = float(f(*cols))
    if any(r.tangents is None for r in runs):
        return value, None
    tang = [{k: jnp.asarray(r.tangents[k]) for k in c} for c, r in zip(cols, runs)]

    def along(*directions):
        ch.replay()
        return jax.jvp(f, tuple(cols), directions)[1]

    # every parameter's direction at once: the tangents' parameter axis (1) mapped
    return value, np.asarray(jax.vmap(along, in_axes=1)(*tang))
