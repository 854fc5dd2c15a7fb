"""A lattice prism under sustained load: specimen + creep law + load-controlled
quasi-static equilibrium (``integrators.QuasiStatic`` with ``loading.sustained``)."""

from __future__ import annotations

import json
import time
from pathlib import Path

import equinox as eqx
import numpy as np
import pandas as pd

import materials
from integrators import QuasiStatic

from ..compare import build_law
from ..creep import DAY, creep_parameters
from ..driver import describe_material, versions
from ..protocols import Protocol
from ..results import _json_default
from .lattice import LatticeSpecimen
from .loading import sustained
from .specimens import GAUGE_LENGTH_MM, PRISM_SIZE_MM, prism

RAMP_S = 1.0
"""Loading ramp of a creep test, s (linear)."""
FIRST_HELD_S = 100.0
"""First log-spaced time after loading, s: the creep coefficient's reference time (the
ramp's effect on the compliance there is of order RAMP_S / FIRST_HELD_S = 1 %)."""


def uniform_ratio(spec: LatticeSpecimen, ratio: float) -> LatticeSpecimen:
    """The specimen with every strut's aggregate share l_a/l set to ``ratio`` (lengths and
    areas kept).  Then every strut has the same creep function up to its elastic scale, and
    aging linear viscoelasticity makes the lattice's compliance that function times the
    elastic lattice's — exactly (the verification case of ``lattice_creep``)."""
    if not 0 <= ratio < 1:
        raise ValueError(f"ratio = {ratio!r} must lie in [0, 1)")
    l = spec.struts.l
    return eqx.tree_at(lambda s: (s.struts.l_a, s.struts.l_c), spec, (ratio * l, (1.0 - ratio) * l))


def lattice_creep(*, stress_MPa=-10.0, duration_days=1e4, age_days=28.0, per_decade=5, law="ms", seed=0,
                  particles_scale=1.0, uniform=False, solver="exponential", params=None, out=None) -> dict:
    """Hold the nominal stress ``stress_MPa`` (MPa, negative = compression) on the Dilger prism
    (``particles_scale`` X: dimensions × X^(1/3)) from age ``age_days`` for ``duration_days``,
    with the creep law ``law`` (default ``ms``, the full MS law), load applied over
    ``RAMP_S`` through the rigid top platen, step times log-spaced from ``FIRST_HELD_S``
    (``per_decade`` a decade).  ``uniform``: every strut gets the lattice's mean l_a/l
    (see ``uniform_ratio``).

    Returns (and with ``out`` writes ``results.csv`` and ``meta.json``) the rows
    time_s, time_after_loading_d, sigma_A_MPa, sigma_R_MPa, gauge_strain, nominal_strain,
    compliance_per_MPa (gauge strain / stress), creep_coefficient (J(t)/J(FIRST_HELD_S) − 1),
    and the strut-level B3 curve at the mean l_a/l (``b3_compliance_per_MPa``,
    ``b3_creep_coefficient``, EQUATIONS.md §5)."""
    for name, v in (("duration_days", duration_days), ("age_days", age_days), ("particles_scale", particles_scale)):
        if not (isinstance(v, (int, float)) and np.isfinite(v) and v > 0):
            raise ValueError(f"{name} = {v!r} must be a finite number > 0")
    if duration_days * DAY <= FIRST_HELD_S:
        raise ValueError(f"duration_days = {duration_days!r} must exceed {FIRST_HELD_S / DAY:.3g} days (the "
                         f"first held time, {FIRST_HELD_S:g} s)")
    start = time.perf_counter()
    ps = creep_parameters(params, age_days)
    size = tuple(np.array(PRISM_SIZE_MM) * particles_scale ** (1 / 3))
    data = prism(seed, size=size)
    spec = LatticeSpecimen.from_data(data)
    st = spec.struts
    ratio = float(np.mean(np.asarray(st.l_a) / np.asarray(st.l)))
    if uniform:
        spec = uniform_ratio(spec, ratio)
    duration = float(duration_days) * DAY
    loading = sustained(data, float(stress_MPa), duration, ramp=RAMP_S, start=FIRST_HELD_S, per_decade=per_decade,
                        gauge=GAUGE_LENGTH_MM * particles_scale ** (1 / 3))
    # the law's time range: the ramp (its shortest step) to the end
    material = build_law(law, ps, Protocol(np.array([0.0, RAMP_S, duration]), np.zeros((3, 3)), "strain", {}),
                         solver=solver)
    integ = QuasiStatic()
    raw = integ.integrate(spec, material, loading)
    t = raw["time_s"]
    df = pd.DataFrame({"time_s": t, "time_after_loading_d": t / DAY, "sigma_A_MPa": raw["sigma_A_MPa"],
                       "sigma_R_MPa": raw["sigma_R_MPa"], "gauge_strain": raw["gauge_strain"],
                       "nominal_strain": raw["end_displacement_mm"] / size[2], "iterations": raw["iterations"]})
    df["compliance_per_MPa"] = df["gauge_strain"] / stress_MPa
    held = df["time_s"] >= FIRST_HELD_S * (1 - 1e-9)
    j1 = float(df.loc[held, "compliance_per_MPa"].iloc[0])
    df["creep_coefficient"] = df["compliance_per_MPa"] / j1 - 1.0
    t_pos = np.maximum(df["time_after_loading_d"].to_numpy(), 1e-300)
    b3 = materials.strut_creep_compliance(t_pos, ps.ms, ps.csl.E_a, ratio, 1.0 - ratio)
    b3_1 = float(materials.strut_creep_compliance(np.array([FIRST_HELD_S / DAY]), ps.ms, ps.csl.E_a, ratio,
                                                  1.0 - ratio)[0])
    df["b3_compliance_per_MPa"] = np.where(df["time_s"] > 0, b3, np.nan)
    df["b3_creep_coefficient"] = df["b3_compliance_per_MPa"] / b3_1 - 1.0
    result = {"data": df, "meta": {
        "job": "lattice creep", "specimen": spec.describe(), "law": describe_material(material),
        "loading": loading.describe(), "integrator": integ.describe(), "seed": seed,
        "particles_scale": particles_scale, "uniform_ratio": bool(uniform), "mean_aggregate_ratio": ratio,
        "age_at_loading_days": float(age_days), "stress_MPa": float(stress_MPa), "versions": versions(),
        "wall_time_s": time.perf_counter() - start}}
    if out is not None:
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        df.to_csv(out / "results.csv", index=False, float_format="%.10g")
        (out / "meta.json").write_text(json.dumps(result["meta"], indent=2, default=_json_default) + "\n")
    return result
