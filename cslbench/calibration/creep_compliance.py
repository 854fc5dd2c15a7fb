"""The ``creep_compliance`` quantity: J(t0 + t, t0) of a strut under a held normal stress, what a
creep test measures, so that ``--free ms.q1c,ms.q2,ms.q3,ms.q4`` fits the MS law to a measured
creep curve (docs/calibration.md, "Creep compliance")."""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from .quantities import AbstractQuantity, _number

CREEP_FIELDS = {
    "time_days": None,
    "duration_days": None,
    "age_days": 28.0,
    "stress_MPa": 2.0,
    "l_a": 6.0,
    "l_c": 4.0,
    "per_decade": 20,
    "solver": "exponential",
}
"""A creep compliance target's fields: ``time_days`` after loading (or ``times_days``, a list,
with ``value`` a list: one target per point), the run's ``duration_days`` (default: the
latest time), and the strut creep test's ``age_days`` (t0), ``stress_MPa`` (normal, in the
elastic range), ``l_a``, ``l_c`` (mm), ``per_decade`` and ``solver`` (``spec.CreepTest``)."""


class CreepCompliance(AbstractQuantity):
    """J(t0 + t, t0): the normal strain per unit normal stress (1/MPa) of a strut under a
    stress held from the age t0 (``age_days``), ``time_days`` after loading: the compliance
    a creep test measures, log-interpolated between the run's rows (``per_decade`` a decade)."""

    name = "creep_compliance"
    unit = "1/MPa"
    specimen = "strut"
    description = "strain / held stress of a strut loaded at age_days, time_days after loading"
    physical_range = (1e-7, 1e-2)  # 1/MPa: a stiff aggregate's elastic compliance to a young paste's creep
    fields = {**CREEP_FIELDS, "times_days": None}
    columns = ("time_after_loading_d", "compliance_per_MPa")
    default_law = "ms"

    def expand(self, table, where):
        if "times_days" not in table:
            if "time_days" not in table:
                raise ValueError(f"{where}: a creep_compliance target needs time_days (or times_days, a list)")
            return [table]
        if "time_days" in table:
            raise ValueError(f"{where}: give time_days or times_days, not both")
        times, goals = table["times_days"], table["value"]
        if not isinstance(times, list) or not times:
            raise ValueError(f"{where}: times_days = {times!r} must be a non-empty list of days after loading")
        if not isinstance(goals, list) or len(goals) != len(times):
            raise ValueError(f"{where}: value must be a list as long as times_days ({len(times)}), not {goals!r}")
        for i, t in enumerate(times):
            if isinstance(t, bool) or not isinstance(t, (int, float)):
                raise ValueError(f"{where}: times_days[{i}] = {t!r} must be a number of days after loading")
            self._check_time(where, f"times_days[{i}]", t, table.get("duration_days", max(times)))
        if len(set(times)) != len(times):
            raise ValueError(f"{where}: times_days = {times!r} repeats a time")
        base = {k: v for k, v in table.items() if k not in ("times_days", "value")}
        label = table.get("name") or self.name
        base.setdefault("duration_days", max(times))
        return [{**base, "time_days": t, "value": v, "name": f"{label} at {t:.10g} d"} for t, v in zip(times, goals)]

    def check(self, t, where):
        from ..constants import CREEP_FIRST_HELD_DAYS, MAX_PER_DECADE
        from ..spec.options import CREEP_SOLVERS

        t["time_days"] = self._check_time(where, "time_days", t.get("time_days"), None)
        t.setdefault("duration_days", t["time_days"])
        t["duration_days"] = _number(where, "duration_days", t["duration_days"], CREEP_FIRST_HELD_DAYS, 1e5)
        self._check_time(where, "time_days", t["time_days"], t["duration_days"])
        for key, lo, hi in (("age_days", 0.0, 1e5), ("l_a", 0.0, 1e3), ("l_c", 0.0, 1e3)):
            if key in t:
                t[key] = _number(where, key, t[key], lo, hi)
        if "stress_MPa" in t:
            t["stress_MPa"] = _number(where, "stress_MPa", t["stress_MPa"], -1e3, 1e3)
            if t["stress_MPa"] == 0.0:
                raise ValueError(f"{where}: stress_MPa = 0 holds no stress: a compliance needs one")
        pd_ = t.get("per_decade", 20)
        if isinstance(pd_, bool) or not isinstance(pd_, int) or not 1 <= pd_ <= MAX_PER_DECADE:
            raise ValueError(f"{where}: per_decade = {pd_!r} must be an integer in [1, {MAX_PER_DECADE}]")
        if t.get("solver", "exponential") not in CREEP_SOLVERS:
            raise ValueError(f"{where}: solver = {t['solver']!r} must be one of {list(CREEP_SOLVERS)}")

    @staticmethod
    def _check_time(where, key, t, duration):
        """``t`` (days after loading) as a float within the run: after its first held time, by
        its end ``duration`` (``ValueError`` naming ``key`` else)."""
        from ..constants import CREEP_FIRST_HELD_DAYS

        t = _number(where, key, t, 0.0, 1e5)
        if t < CREEP_FIRST_HELD_DAYS:
            raise ValueError(
                f"{where}: {key} = {t!r} is before the creep run's first held time "
                f"({CREEP_FIRST_HELD_DAYS:g} days after loading)"
            )
        if isinstance(duration, (int, float)) and not isinstance(duration, bool) and t > duration * (1 + 1e-12):
            raise ValueError(f"{where}: {key} = {t:g} is after the run's end, duration_days = {duration:g}")
        return t

    def runs(self, target):
        opts = {k: target.option(k) for k in CREEP_FIELDS if k != "time_days"}
        return [{"kind": "creep", "law": target.law, **opts}]

    def value(self, ch, cols, runs, target):
        t = cols[0]["time_after_loading_d"]
        J = cols[0]["compliance_per_MPa"]
        held = ch(lambda v: np.flatnonzero(v > 0), t)
        # J is close to linear in log t between rows a twentieth of a decade apart
        return jnp.interp(jnp.log(target.option("time_days")), jnp.log(t[held]), J[held])

    def describe_run(self, target):
        o = {k: target.option(k) for k in CREEP_FIELDS}
        return (
            f"strut creep {o['stress_MPa']:g} MPa from {o['age_days']:g} d for {o['duration_days']:g} d "
            f"(l_a {o['l_a']:g}, l_c {o['l_c']:g} mm), {target.law}"
        )
