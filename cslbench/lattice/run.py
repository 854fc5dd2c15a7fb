"""A lattice run from the public pieces: specimen + law + integrator + uniaxial loading."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pandas as pd

import materials
from integrators import ConvergenceError, DynamicRelaxation, ExplicitDynamics, QuasiStatic, SteppedRelaxation

from ..compare import build_law
from ..driver import describe_material, versions
from ..protocols import monotonic
from ..results import _json_default
from .specimens import GAUGE_LENGTH_MM, NOTCHED_SIZE_MM, PRISM_SIZE_MM, notched, prism
from .lattice import LatticeSpecimen
from .loading import uniaxial
from .vtk import write_vtk

INTEGRATORS = {"explicit": ExplicitDynamics, "quasistatic": DynamicRelaxation, "stepped": SteppedRelaxation,
               "newton": QuasiStatic}
"""explicit: with inertia; quasistatic: without (dynamic relaxation, robust after the
peak); stepped: without, relaxation per load step (the law at each step's rate, robust
after the peak); newton: without, Newton equilibrium per load step (stops where the
descending branch snaps back)."""
ALIASES = {"quasi-static": "quasistatic", "dynamic-relaxation": "quasistatic"}
MODES = {"compression": -1.0, "tension": 1.0}


def _integrator(name, *, record_every, steps, rtol, periods, failure_dir, snapshot_times):
    if name == "explicit":
        return ExplicitDynamics(record_every=record_every, failure_dir=failure_dir, snapshot_times=snapshot_times)
    if name == "quasistatic":
        return DynamicRelaxation(periods=periods, record_every=record_every, failure_dir=failure_dir,
                                 snapshot_times=snapshot_times)
    cls = INTEGRATORS[name]
    return cls(steps=steps) if rtol is None else cls(steps=steps, rtol=rtol)


def lattice_run(*, specimen="prism", law="csl-rate", rate=-0.2, mode=None, max_strain=None, integrator="explicit",
                seed=0, params=None, end="free", record_every=None, steps=200, rtol=None, periods=50.0,
                ramp_fraction=0.1, stop_fraction=None, particles_scale=1.0, snapshots=10, jump=None, out=None) -> dict:
    """Uniaxial run of a lattice specimen at the nominal strain rate ``rate`` (1/s; negative =
    compression, or give ``mode`` "compression"/"tension" and the magnitude) up to the nominal end
    strain ``max_strain`` (default 5e-3 in compression, 1e-3 in tension), the end velocity reached
    with a half-cosine start over ``ramp_fraction`` of the run (a sudden start sends a stress wave
    ρcv that can break the ends at high rates).

    ``integrator``: "explicit" (inertia), "quasistatic" (dynamic relaxation over ``periods``
    loading-mode periods, the law at the physical rate), "stepped" (``steps`` load steps,
    relaxation per step to ``rtol``: ``integrators.SteppedRelaxation``) or "newton" (``steps``
    load steps, equilibrium to ``rtol``: ``integrators.QuasiStatic``); ``rtol`` None: the
    integrator's default.  ``particles_scale`` X
    scales every specimen dimension (and the gauge) by X^(1/3): about X times the particles of
    the same mix.  ``stop_fraction`` F ends the run at F × peak on the descending branch;
    ``jump = (fraction, factor)`` multiplies the loading rate by factor once σ_A has fallen to
    fraction × peak (quasistatic only: the paper's rate-jump tests).  ``record_every`` steps per
    recorded row; None (default): about 400 rows over the run.

    Returns (and with ``out`` writes) ``results.csv`` (time_s, nominal_strain, gauge_strain,
    sigma_A_MPa, sigma_R_MPa, the energies in N·mm; notched: also displacement_mm over the
    gauge and load_N), ``meta.json``, ``stress_strain.png`` and VTK snapshots of the
    per-strut crack openings under ``vtk/``.  A non-finite strut state stops the run with the
    strut's single-strut reproducer written to ``out/failure/``.  Where Newton stops (a
    snap-back, ``ConvergenceError``; also "stepped" after its cut-backs), the rows up to its
    last converged step are written
    (``meta.json`` "stopped" says why) and the error is raised with them as ``err.result``."""
    integrator = ALIASES.get(integrator, integrator)
    if specimen not in ("prism", "notched"):
        raise ValueError(f"specimen = {specimen!r} must be 'prism' or 'notched'")
    if integrator not in INTEGRATORS:
        raise ValueError(f"integrator = {integrator!r} must be one of {sorted(INTEGRATORS)}")
    if mode is not None:
        if mode not in MODES:
            raise ValueError(f"mode = {mode!r} must be one of {sorted(MODES)}")
        rate = MODES[mode] * abs(rate)
    if not (np.isfinite(rate) and rate != 0):
        raise ValueError(f"rate = {rate!r} 1/s must be finite and non-zero")
    if max_strain is None:
        max_strain = 5e-3 if rate < 0 else 1e-3
    if not (np.isfinite(max_strain) and max_strain > 0):
        raise ValueError(f"max_strain = {max_strain!r} must be > 0")
    if not (np.isfinite(particles_scale) and 1e-3 <= particles_scale <= 1e3):
        raise ValueError(f"particles_scale = {particles_scale!r} must lie in [1e-3, 1e3]")
    if not 0 <= ramp_fraction <= 1:
        raise ValueError(f"ramp_fraction = {ramp_fraction!r} must lie in [0, 1]")
    start = time.perf_counter()
    ps = materials.parameter_set(params)
    build = prism if specimen == "prism" else notched
    size = np.array(PRISM_SIZE_MM if specimen == "prism" else NOTCHED_SIZE_MM) * particles_scale ** (1 / 3)
    data = build(seed, size=tuple(size))
    spec = LatticeSpecimen.from_data(data)
    duration = max_strain / abs(rate)
    gauge = (GAUGE_LENGTH_MM if specimen == "prism" else 0.5 * NOTCHED_SIZE_MM[2]) * particles_scale ** (1 / 3)
    loading = uniaxial(data, rate, duration, end=end, gauge=gauge, ramp=ramp_fraction * duration,
                       stop_fraction=stop_fraction, jump=None if jump is None else tuple(jump))
    # the loading duration sets the Maxwell parameters and the MS chain range
    material = build_law(law, ps, monotonic("compression", abs(rate), max_strain=max_strain, alpha=ps.csl.alpha))
    failure_dir = None if out is None else str(Path(out) / "failure")
    if isinstance(snapshots, bool) or not isinstance(snapshots, int) or snapshots < 0:
        raise ValueError(f"snapshots = {snapshots!r} must be an integer >= 0")
    times = tuple(float(t) for t in np.linspace(0.0, duration, snapshots + 1)[1:-1]) if snapshots > 1 else ()
    integ = _integrator(integrator, record_every=record_every, steps=steps, rtol=rtol, periods=periods,
                        failure_dir=failure_dir, snapshot_times=times)
    stopped = None
    try:
        raw = integ.integrate(spec, material, loading)
    except ConvergenceError as err:
        # Newton stops where the descending branch snaps back: the curve up to there is the
        # result a user asked for (its peak the inertia-free strength), so it is written
        # before the error goes on
        if not err.partial or len(err.partial.get("time_s", ())) < 2:
            raise
        stopped, raw = err, err.partial
    rows = {k: v for k, v in raw.items() if isinstance(v, np.ndarray) and v.ndim == 1 and len(v) == len(raw["time_s"])}
    df = pd.DataFrame(rows)
    df.insert(1, "nominal_strain", df.pop("end_displacement_mm") / data.shape.size[2])
    if specimen == "notched":
        area = float(np.prod(size[:2]))
        df["displacement_mm"] = df["gauge_strain"] * gauge
        df["load_N"] = df["sigma_A_MPa"] * area
    result = {"data": df, "meta": {
        "job": "lattice run", "specimen": spec.describe(), "law": describe_material(material),
        "loading": loading.describe(), "integrator": integ.describe(), "seed": seed,
        "particles_scale": particles_scale, "gauge_mm": gauge,
        "dt_s": raw.get("dt_s"), "time_scale": raw.get("time_scale", 1.0), "versions": versions(),
        "wall_time_s": time.perf_counter() - start, "stopped": None if stopped is None else str(stopped)}}
    k = np.asarray(material.elastic_stiffness(spec.struts))
    l = np.asarray(spec.struts.l)
    result["snapshots"] = [(t, np.asarray(materials.crack_opening(e, s, k, l)))
                           for t, e, s in raw.get("snapshots", [])]
    if result["snapshots"]:
        result["crack_opening_mm"] = result["snapshots"][-1][1]
    if out is not None:
        _write(result, data, Path(out), specimen, law, rate, integrator, seed)
    if stopped is not None:
        stopped.result = result
        raise stopped
    return result


def _write(result, data, out, specimen, law, rate, integrator, seed):
    df = result["data"]
    out.mkdir(parents=True, exist_ok=True)
    df.to_csv(out / "results.csv", index=False, float_format="%.10g")
    (out / "meta.json").write_text(json.dumps(result["meta"], indent=2, default=_json_default) + "\n")
    if result["snapshots"]:
        (out / "vtk").mkdir(exist_ok=True)
        for i, (t, w) in enumerate(result["snapshots"]):
            write_vtk(data, out / "vtk" / f"cracks_{i:03d}.vtu", strut_fields={"crack_opening_mm": w})
        (out / "vtk" / "times.csv").write_text("file,time_s\n" + "".join(
            f"cracks_{i:03d}.vtu,{t:.10g}\n" for i, (t, _) in enumerate(result["snapshots"])))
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
