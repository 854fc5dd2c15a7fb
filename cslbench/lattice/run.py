"""A lattice run from the public pieces: specimen + law + integrator + uniaxial loading."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pandas as pd

import materials
from integrators import ExplicitDynamics, QuasiStatic

from ..compare import build_law
from ..driver import describe_material, versions
from ..protocols import monotonic
from ..results import _json_default
from . import notched, prism
from .lattice import LatticeSpecimen
from .loading import uniaxial
from .vtk import write_vtk

INTEGRATORS = {"explicit": ExplicitDynamics, "quasi-static": QuasiStatic}


def lattice_run(*, specimen="prism", law="csl-rate", rate=-0.2, max_strain=3e-3, integrator="explicit", seed=0,
                params=None, end="free", record_every=50, steps=200, ramp_fraction=0.1, stop_fraction=None,
                out=None) -> dict:
    """Uniaxial run of a lattice specimen at the nominal strain rate ``rate`` (1/s, negative =
    compression) up to the nominal end strain ``max_strain`` (-), the end velocity reached with a
    half-cosine start over ``ramp_fraction`` of the run (a sudden start sends a stress wave ρcv
    that can break the ends at high rates).  Returns (and with ``out``
    writes) ``results.csv`` (time, σ_A, σ_R, gauge strain, energies), ``meta.json``,
    ``stress_strain.png`` and ``cracks.vtu`` (per-strut crack openings at the end)."""
    if specimen not in ("prism", "notched"):
        raise ValueError(f"specimen = {specimen!r} must be 'prism' or 'notched'")
    if integrator not in INTEGRATORS:
        raise ValueError(f"integrator = {integrator!r} must be one of {sorted(INTEGRATORS)}")
    if not (np.isfinite(max_strain) and max_strain > 0):
        raise ValueError(f"max_strain = {max_strain!r} must be > 0")
    start = time.perf_counter()
    ps = materials.load_parameters(params)
    data = (prism if specimen == "prism" else notched)(seed)
    spec = LatticeSpecimen.from_data(data)
    duration = max_strain / abs(rate)
    gauge = 160.0 if specimen == "prism" else 0.5 * data.shape.size[2]
    if not 0 <= ramp_fraction <= 1:
        raise ValueError(f"ramp_fraction = {ramp_fraction!r} must lie in [0, 1]")
    loading = uniaxial(data, rate, duration, end=end, gauge=gauge, ramp=ramp_fraction * duration,
                       stop_fraction=stop_fraction)
    # the loading duration sets the Maxwell parameters and the MS chain range
    material = build_law(law, ps, monotonic("compression", abs(rate), max_strain=max_strain, alpha=ps.csl.alpha))
    integ = ExplicitDynamics(record_every=record_every) if integrator == "explicit" else QuasiStatic(steps=steps)
    raw = integ.integrate(spec, material, loading)
    rows = {k: v for k, v in raw.items() if isinstance(v, np.ndarray) and v.ndim == 1 and len(v) == len(raw["time_s"])}
    df = pd.DataFrame(rows)
    df.insert(1, "nominal_strain", df["time_s"] * rate)
    result = {"data": df, "meta": {
        "job": "lattice run", "specimen": spec.describe(), "law": describe_material(material),
        "loading": loading.describe(), "integrator": integ.describe(), "seed": seed,
        "dt_s": raw.get("dt_s"), "versions": versions(), "wall_time_s": time.perf_counter() - start}}
    if "final_strain" in raw:
        k = np.asarray(material.elastic_stiffness(spec.struts))
        result["crack_opening_mm"] = np.asarray(materials.crack_opening(raw["final_strain"], raw["final_stress"], k,
                                                                        np.asarray(spec.struts.l)))
    if out is not None:
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        df.to_csv(out / "results.csv", index=False, float_format="%.10g")
        (out / "meta.json").write_text(json.dumps(result["meta"], indent=2, default=_json_default) + "\n")
        if "crack_opening_mm" in result:
            write_vtk(data, out / "cracks.vtu", strut_fields={"crack_opening_mm": result["crack_opening_mm"]})
        import matplotlib

        matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(6, 4), constrained_layout=True)
        sign = -1.0 if rate < 0 else 1.0
        ax.plot(sign * df["gauge_strain"] * 1e3, sign * df["sigma_A_MPa"], label="σ_A (driven end)")
        ax.plot(sign * df["gauge_strain"] * 1e3, sign * df["sigma_R_MPa"], "--", label="σ_R (fixed end)")
        ax.set_xlabel(("−" if rate < 0 else "") + "gauge strain (‰)")
        ax.set_ylabel(("−" if rate < 0 else "") + "nominal stress (MPa)")
        ax.set_title(f"{specimen}, {law}, {rate:g}/s, {integrator}, seed {seed}")
        ax.grid(alpha=0.3)
        ax.legend()
        fig.savefig(out / "stress_strain.png", dpi=120)
        plt.close(fig)
    return result
