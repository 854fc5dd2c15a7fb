"""The lattice jobs, each a composition over ``cslbench.run``: a uniaxial run by name
(specimen + law + integrator + a uniaxial protocol) and a creep test under a held load."""

from __future__ import annotations

from pathlib import Path

import numpy as np

import materials
from integrators import ConvergenceError, ExplicitDynamics, RunTooLong
from integrators.progress import status

from ..constants import LATTICE_CREEP_FIRST_HELD_S, LATTICE_CREEP_RAMP_S
from ..driver import run
from ..io.results import Result
from ..spec.build import aggregate_ratio
from ..spec.creep import LatticeCreepTest
from ..spec.lattice import LatticeTest
from .strut_creep import DAY


def lattice_run(*, out=None, keep_stopped=False, **options) -> Result:
    """Uniaxial run of a lattice specimen at the nominal strain rate ``rate`` (1/s; negative =
    compression, or give ``mode`` "compression"/"tension" and the magnitude) up to the nominal end
    strain ``max_strain`` (default 5e-3 in compression, 1e-3 in tension), the end velocity reached
    with a half-cosine start over ``ramp_fraction`` of the run (a sudden start sends a stress wave
    ρcv that can break the ends at high rates).

    ``specimen``, ``law`` and ``integrator`` are registered names (``cslbench.registry``):
    specimens ``prism``, ``notched``; or ``geometry``, the prefix of a Chrono Workbench geometry's
    files (``io.workbench``), loaded on its bounding box's z faces, the gauge half its height; integrators ``explicit`` (inertia), ``quasistatic``
    (``steps`` load steps, each relaxed to equilibrium, the steps cut where the
    load bends, snap-backs crossed and recorded; the recommended inertia-free one and the
    studies' default), ``dynamic-relaxation`` (damped pseudo-dynamics over ``periods``
    loading-mode periods), ``stepped-relaxation`` (load steps on a fixed grid, a looser
    acceptance) and ``newton`` (``steps`` load steps, equilibrium to ``rtol``).  ``steps``,
    ``rtol``, ``periods`` None: the integrator's default (200 load steps, its own tolerance, 50
    periods); one given to an integrator that has no such setting is refused, not ignored.  ``refine`` K divides the integrator's numerical
    resolution by K (``AbstractIntegrator.refine``).  ``control`` "opening" (notched, load-stepping
    integrators): the opening across the notches grows at the rate instead of the platen.  ``particles_scale`` X scales every specimen dimension (and
    the gauge) by X^(1/3): about X times the particles of the same mix.  ``stop_fraction`` F
    ends the run at F × peak on the descending branch; ``jump = (fraction, factor)`` multiplies
    the loading rate by factor once σ_A has fallen to fraction × peak (the inertia-free
    integrators: the paper's rate-jump tests).  ``platen`` "hinged" lets the rigid driven platen rotate
    about the specimen's thickness axis (the notched test as the paper loads it, §7), "fixed"
    (default) holds it parallel.  ``record_every`` steps per recorded row; None (default):
    about 400 rows over the run.  ``differentiate`` names parameters (``cslbench.calibration.freeable()``,
    e.g. ``("csl.G_s",)``) to differentiate with respect to: the run then also propagates the
    forward-mode derivatives of every observation with respect to their logarithms (every
    lattice integrator), returned as ``Result.tangents``.

    Returns the ``Result`` (and with ``out`` writes it: ``results.csv`` with time_s,
    nominal_strain, gauge_strain, sigma_A_MPa, sigma_R_MPa, the energies in N·mm, notched also
    displacement_mm over the gauge and load_N; ``meta.json``; ``stress_strain.png``; VTK
    snapshots of the per-strut crack openings, and with the load steppers' step control each
    strut's dissipated energy so far (N·mm), under ``vtk/``; ``snapshots`` 0 writes none, 1 the
    final state only).  A non-finite strut state stops
    the run with the strut's single-strut reproducer written to ``out/failure/``.  Where Newton
    stops (a snap-back, ``ConvergenceError``; also stepped relaxation after its cut-backs), the
    rows up to its last converged step are written (``meta.json`` "stopped" says why) and the
    error is raised with them as ``err.result``; with ``keep_stopped`` they are returned as the
    result instead (a study's cache entry: its reader checks "stopped" and how far the run got)."""
    return run_lattice_test(LatticeTest.create(**options), out=out, keep_stopped=keep_stopped)


def run_lattice_test(test: LatticeTest, *, out=None, keep_stopped=False) -> Result:
    """Run the lattice test ``test`` (``spec.LatticeTest``); with ``out`` write its result
    and ``spec.toml`` there.  ``lattice_run`` documents the result and the stops."""
    if out is not None:  # refused now, not after the run (a command's own folder passes)
        from ..io.output import claim

        claim(out, option="out")
    failure_dir = None if out is None else str(Path(out) / "failure")
    built = test.build(failure_dir=failure_dir)
    data, shape, gauge, integ, law, ps = (
        built.data,
        built.shape,
        built.gauge_mm,
        built.integrator,
        test.law,
        test.parameters,
    )
    stopped = None
    status(
        f"{data.n_particles} particles, {built.specimen.struts.n} struts; running {test.integrator} with {law} "
        "(the first steps compile)"
    )
    try:
        result = run(*built, law_name=law)
    except RunTooLong as err:
        if not isinstance(integ, ExplicitDynamics):  # a relaxation names its own settings
            raise
        raise err.renamed(
            f"rate = {test.rate:g} 1/s up to max_strain = {test.max_strain:g} would take {err.steps:.3g} explicit "
            f"steps of dt = {err.dt:.3g} s, more than {err.bound:.3g}: raise the rate or lower the end strain"
        ) from None
    except ConvergenceError as err:
        # Newton stops where the descending branch snaps back: the curve up to there is the
        # result a user asked for (its peak the inertia-free strength), so it is written
        # before the error goes on
        if err.result is None:
            raise
        stopped, result = err, err.result
    if shape is not None:
        result.data = shape.add_columns(result.data)
    if test.snapshots == 0:  # the integrators keep the final state; none asked for
        result.snapshots = []
    imported = test.geometry is not None
    result.meta.update(
        {
            "job": "lattice run",
            "specimen_name": data.source if imported else test.specimen,
            "integrator_name": test.integrator,
            "seed": None if imported else test.seed,
            "particles_scale": None if imported else test.particles_scale,
            "gauge_mm": gauge,
            "control": test.control,
            "refine": test.refine,
            "parameters": ps.to_dict(),
            "differentiated": list(test.differentiate),
            "stopped": None if stopped is None else str(stopped),
            "title": test.title,
        }
    )
    result.spec = test
    if out is not None:
        result.save(out, figure=True)
    if stopped is not None and not keep_stopped:
        raise stopped
    return result


RAMP_S = LATTICE_CREEP_RAMP_S
FIRST_HELD_S = LATTICE_CREEP_FIRST_HELD_S


def lattice_creep(*, out=None, **options) -> Result:
    """Hold the nominal stress ``stress_MPa`` (MPa, negative = compression) on the Dilger prism
    (``particles_scale`` X: dimensions × X^(1/3)) from age ``age_days`` for ``duration_days``,
    with the creep law ``law`` (default ``ms``, the full MS law), load applied over
    ``RAMP_S`` through the rigid top platen, step times log-spaced from ``FIRST_HELD_S``
    (``per_decade`` a decade).  ``uniform``: every strut gets the lattice's mean l_a/l
    (see ``spec.build.uniform_ratio``).

    The options are ``spec.LatticeCreepTest``'s fields (``params``: a parameter set, a file or
    shipped name, a dict of overrides, as ``lattice_run``'s).  Returns the ``Result`` (and with
    ``out`` writes ``results.csv``, ``meta.json`` and ``spec.toml``): the rows time_s, time_after_loading_d, sigma_A_MPa, sigma_R_MPa, gauge_strain, nominal_strain,
    compliance_per_MPa (gauge strain / stress), creep_coefficient (J(t)/J(FIRST_HELD_S) − 1),
    and the strut-level B3 curve at the mean l_a/l (``b3_compliance_per_MPa``,
    ``b3_creep_coefficient``, docs/equations.md, Microprestress–Solidification creep)."""
    return run_lattice_creep_test(LatticeCreepTest.create(**options), out=out)


def run_lattice_creep_test(test: LatticeCreepTest, *, out=None) -> Result:
    """Run the lattice creep test ``test`` (``spec.LatticeCreepTest``); with ``out`` write its
    result and ``spec.toml`` there.  ``lattice_creep`` documents the rows."""
    law, ps, seed, particles_scale = test.law, test.parameters, test.seed, test.particles_scale
    stress_MPa, uniform, age_days = test.stress_MPa, test.uniform, test.age_days
    built = test.build()
    ratio = aggregate_ratio(built.specimen)
    result = run(*built, law_name=law)
    t = result.data["time_s"]
    df = result.data[["time_s", "sigma_A_MPa", "sigma_R_MPa", "gauge_strain", "nominal_strain", "iterations"]].copy()
    df.insert(1, "time_after_loading_d", t / DAY)
    df["compliance_per_MPa"] = df["gauge_strain"] / stress_MPa + 0.0  # + 0.0: row 0 is 0, not -0
    held = df["time_s"] >= FIRST_HELD_S * (1 - 1e-9)
    j1 = float(df.loc[held, "compliance_per_MPa"].iloc[0])
    df["creep_coefficient"] = df["compliance_per_MPa"] / j1 - 1.0
    t_pos = np.maximum(df["time_after_loading_d"].to_numpy(), 1e-300)
    b3 = materials.strut_creep_compliance(t_pos, ps.ms, ps.csl.E_a, ratio, 1.0 - ratio)
    b3_1 = float(
        materials.strut_creep_compliance(np.array([FIRST_HELD_S / DAY]), ps.ms, ps.csl.E_a, ratio, 1.0 - ratio)[0]
    )
    df["b3_compliance_per_MPa"] = np.where(df["time_s"] > 0, b3, np.nan)
    df["b3_creep_coefficient"] = df["b3_compliance_per_MPa"] / b3_1 - 1.0
    result.data = df
    result.spec = test
    result.meta.update(
        {
            "job": "lattice creep",
            "seed": seed,
            "particles_scale": particles_scale,
            "uniform_ratio": bool(uniform),
            "mean_aggregate_ratio": ratio,
            "age_at_loading_days": float(age_days),
            "stress_MPa": float(stress_MPa),
            "parameters": ps.to_dict(),
        }
    )
    if out is not None:
        result.save(out)
    return result
