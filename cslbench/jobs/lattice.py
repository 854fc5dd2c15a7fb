"""The lattice jobs, each a composition over ``cslbench.run``: a uniaxial run by name
(specimen + law + integrator + a uniaxial protocol) and a creep test under a held load."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import equinox as eqx
import numpy as np

import materials
from integrators import ConvergenceError, ExplicitDynamics, LoadStepping, Newton, RunTooLong
from integrators.base import check_count
from integrators.interfaces import AbstractLatticeSpecimen
from integrators.progress import status

from .. import registry
from ..constants import MIN_ROWS
from ..driver import run
from ..io.results import Result
from ..lattice.geometry import PlacementError
from ..protocols.lattice import sustained, uniaxial
from ..specimens import LatticeSpecimen, Prism
from .strut_creep import DAY, creep_parameters

MODES = {"compression": -1.0, "tension": 1.0}
"""Loading modes and the sign they give the strain rate."""


def placed_geometry(specimen: str, seed: int, particles_scale: float, *, mix=None):
    """(``LatticeData``, size mm, gauge length mm) of the registered ``specimen`` scaled by
    ``particles_scale``; a mix whose particles cannot be placed in it is a ``ValueError`` that
    names ``particles_scale`` (and, where one particle is wider than the specimen, the smallest
    scale that takes it)."""
    shape = registry.specimens.get(specimen, "specimen")
    size, gauge = shape.scaled(particles_scale)
    status(f"building the {specimen} lattice ({' x '.join(f'{v:.4g}' for v in size)} mm, seed {seed})")
    try:
        return shape.geometry(seed, size=size, mix=mix), size, gauge
    except PlacementError as err:
        if err.needed_mm is None:  # they fit one by one, not all together: a denser packing than the mix allows
            raise ValueError(
                f"particles_scale = {particles_scale:g} is too small for the mix: {err}; give a larger scale"
            ) from None
        # the sides scale as particles_scale^(1/3): the scale at which the narrowest fits
        smallest = particles_scale * (err.needed_mm / min(size)) ** 3
        raise ValueError(
            f"particles_scale = {particles_scale:g} is too small for the mix: {err}; "
            f"the {specimen} needs a scale above {smallest:.3g}"
        ) from None


def _integrator_settings(integrator: str, integrator_cls, **settings) -> dict:
    """The settings given (not None; None is the integrator's own default). One the integrator
    does not have is refused, not ignored: a user who gave it expects it to act."""
    given = {k: v for k, v in settings.items() if v is not None}
    own = {f.name for f in dataclasses.fields(integrator_cls)}
    for name, value in given.items():
        if name not in own:
            raise ValueError(
                f"{name} = {value} is not a setting of integrator = {integrator!r}, whose settings "
                f"of these are {', '.join(sorted(own & set(settings)))}"
            )
    return given


def imported_geometry(prefix):
    """(``LatticeData``, size mm, gauge length mm) of the Workbench geometry ``prefix``
    (``io.workbench.read_workbench``): the gauge is half its height, as the notched specimen's."""
    from ..io.workbench import read_workbench

    status(f"reading the Workbench geometry {prefix}")
    data = read_workbench(prefix)
    return data, data.shape.size, 0.5 * data.shape.size[2]


def lattice_run(
    *,
    specimen="prism",
    geometry=None,
    law="csl-rate",
    rate=-0.2,
    mode=None,
    max_strain=None,
    integrator="explicit",
    seed=0,
    params=None,
    end="free",
    platen="fixed",
    record_every=None,
    steps=None,
    rtol=None,
    periods=None,
    ramp_fraction=0.1,
    stop_fraction=None,
    particles_scale=1.0,
    snapshots=10,
    jump=None,
    differentiate=(),
    control="platen",
    refine=1,
    keep_stopped=False,
    out=None,
) -> Result:
    """Uniaxial run of a lattice specimen at the nominal strain rate ``rate`` (1/s; negative =
    compression, or give ``mode`` "compression"/"tension" and the magnitude) up to the nominal end
    strain ``max_strain`` (default 5e-3 in compression, 1e-3 in tension), the end velocity reached
    with a half-cosine start over ``ramp_fraction`` of the run (a sudden start sends a stress wave
    ρcv that can break the ends at high rates).

    ``specimen``, ``law`` and ``integrator`` are registered names (``cslbench.registry``):
    specimens ``prism``, ``notched``; or ``geometry``, the prefix of a Chrono Workbench geometry's
    files (``io.workbench``), loaded on its bounding box's z faces, the gauge half its height; integrators ``explicit`` (inertia), ``quasistatic`` =
    ``equilibrium`` (``steps`` load steps, each relaxed to equilibrium, the steps cut where the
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
    about 400 rows over the run.  ``differentiate`` names parameters (``cslbench.calibration.FREEABLE``,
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
    shape = registry.specimens.get(specimen, "specimen")
    integrator_cls = registry.integrators.get(integrator, "integrator")
    registry.laws.check(law, "law")
    for name, value in (("rate", rate), ("max_strain", max_strain), ("particles_scale", particles_scale)):
        if value is not None and (isinstance(value, bool) or not isinstance(value, (int, float))):
            raise ValueError(f"{name} = {value!r} must be a number")
    if out is not None:  # refused now, not after the run (a command's own folder passes)
        from ..io.output import claim

        claim(out, option="out")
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
    if isinstance(snapshots, bool) or not isinstance(snapshots, int) or snapshots < 0:
        raise ValueError(f"snapshots = {snapshots!r} must be an integer >= 0")
    if stop_fraction is not None and not 0 < stop_fraction < 1:
        raise ValueError(f"stop_fraction = {stop_fraction!r} must lie in (0, 1)")
    check_count("refine", refine)
    if geometry is not None and (specimen != "prism" or particles_scale != 1.0 or seed != 0):
        raise ValueError(
            f"geometry = {geometry!r} is the lattice: specimen, seed and particles_scale do not apply "
            f"(given {specimen!r}, {seed!r}, {particles_scale!r})"
        )
    if control == "opening":
        if specimen != "notched":
            raise ValueError(f"control = 'opening' needs the notched specimen, not {specimen!r}")
        if not issubclass(integrator_cls, LoadStepping):
            raise ValueError(
                "control = 'opening' needs a load-stepping integrator (quasistatic = equilibrium, "
                f"stepped-relaxation, newton), not {integrator!r}: a dynamic run drives its platen at a set velocity"
            )
    if not issubclass(integrator_cls.specimen_type, AbstractLatticeSpecimen):
        raise ValueError(
            f"integrator = {integrator!r} steps a single strut, not a lattice; "
            f"choose one of {registry.lattice_integrator_names()}"
        )
    ps = materials.parameter_set(params, sections=registry.law_sections())
    duration = max_strain / abs(rate)
    times = tuple(float(t) for t in np.linspace(0.0, duration, snapshots + 1)[1:-1]) if snapshots > 1 else ()
    # the integrator is built before the lattice, so that its settings are refused before any work
    given = _integrator_settings(
        integrator, integrator_cls, steps=steps, rtol=rtol, periods=periods, record_every=record_every
    )
    options = dict(
        failure_dir=None if out is None else str(Path(out) / "failure"),
        snapshot_times=times,
        refine=refine,
        min_rows=MIN_ROWS,
        **given,
    )
    options["record_every"] = record_every  # None, too, is a setting: about 400 rows (explicit)
    integ = integrator_cls.from_options(**options)
    if differentiate:
        from ..calibration.names import check_free

        if "material_tangents" not in {f.name for f in dataclasses.fields(integrator_cls)}:
            raise ValueError(
                f"integrator = {integrator!r} cannot propagate derivatives; differentiate needs "
                "'quasistatic' (or 'dynamic-relaxation', 'explicit')"
            )
        differentiate = check_free(differentiate)
    if geometry is None:
        data, size, gauge = placed_geometry(specimen, seed, particles_scale)
    else:
        data, size, gauge = imported_geometry(geometry)
    spec = LatticeSpecimen.from_data(data)
    loading = uniaxial(
        data,
        rate,
        duration,
        end=end,
        gauge=gauge,
        ramp=ramp_fraction * duration,
        stop_fraction=stop_fraction,
        jump=None if jump is None else tuple(jump),
        platen=platen,
        control=control,
    )
    # the loading duration sets the Maxwell parameters and the MS chain range
    material = registry.build_law(law, ps, loading)
    if differentiate:
        from ..calibration.free import law_tangents

        tangents = law_tangents(lambda p: registry.build_law(law, p, loading), ps, differentiate)
        integ = integrator_cls.from_options(**options, material_tangents=tangents)
    stopped = None
    status(
        f"{data.n_particles} particles, {spec.struts.n} struts; running {integrator} with {law} "
        "(the first steps compile)"
    )
    try:
        result = run(spec, material, integ, loading, law_name=law)
    except RunTooLong as err:
        if not isinstance(integ, ExplicitDynamics):  # a relaxation names its own settings
            raise
        raise err.renamed(
            f"rate = {rate:g} 1/s up to max_strain = {max_strain:g} would take {err.steps:.3g} explicit steps "
            f"of dt = {err.dt:.3g} s, more than {err.bound:.3g}: raise the rate or lower the end strain"
        ) from None
    except ConvergenceError as err:
        # Newton stops where the descending branch snaps back: the curve up to there is the
        # result a user asked for (its peak the inertia-free strength), so it is written
        # before the error goes on
        if err.result is None:
            raise
        stopped, result = err, err.result
    result.data = shape.add_columns(result.data, size, gauge)
    if snapshots == 0:  # the integrators keep the final state; none asked for
        result.snapshots = []
    result.meta.update(
        {
            "job": "lattice run",
            "specimen_name": specimen if geometry is None else data.source,
            "integrator_name": integrator,
            "seed": seed if geometry is None else None,
            "particles_scale": particles_scale if geometry is None else None,
            "gauge_mm": gauge,
            "control": control,
            "refine": refine,
            "parameters": ps.to_dict(),
            "differentiated": list(differentiate),
            "stopped": None if stopped is None else str(stopped),
            "title": f"{specimen if geometry is None else Path(str(geometry)).name}, {law}, {rate:g}/s, "
            f"{integrator}" + (f", seed {seed}" if geometry is None else ""),
        }
    )
    if out is not None:
        result.save(out, figure=True)
    if stopped is not None and not keep_stopped:
        raise stopped
    return result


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


def lattice_creep(
    *,
    stress_MPa=-10.0,
    duration_days=1e4,
    age_days=28.0,
    per_decade=5,
    law="ms",
    seed=0,
    particles_scale=1.0,
    uniform=False,
    solver="exponential",
    params=None,
    out=None,
) -> Result:
    """Hold the nominal stress ``stress_MPa`` (MPa, negative = compression) on the Dilger prism
    (``particles_scale`` X: dimensions × X^(1/3)) from age ``age_days`` for ``duration_days``,
    with the creep law ``law`` (default ``ms``, the full MS law), load applied over
    ``RAMP_S`` through the rigid top platen, step times log-spaced from ``FIRST_HELD_S``
    (``per_decade`` a decade).  ``uniform``: every strut gets the lattice's mean l_a/l
    (see ``uniform_ratio``).

    Returns the ``Result`` (and with ``out`` writes ``results.csv`` and ``meta.json``): the rows
    time_s, time_after_loading_d, sigma_A_MPa, sigma_R_MPa, gauge_strain, nominal_strain,
    compliance_per_MPa (gauge strain / stress), creep_coefficient (J(t)/J(FIRST_HELD_S) − 1),
    and the strut-level B3 curve at the mean l_a/l (``b3_compliance_per_MPa``,
    ``b3_creep_coefficient``, docs/equations.md, Microprestress–Solidification creep)."""
    for name, v in (("duration_days", duration_days), ("age_days", age_days), ("particles_scale", particles_scale)):
        if not (isinstance(v, (int, float)) and np.isfinite(v) and v > 0):
            raise ValueError(f"{name} = {v!r} must be a finite number > 0")
    if duration_days * DAY <= FIRST_HELD_S:
        raise ValueError(
            f"duration_days = {duration_days!r} must exceed {FIRST_HELD_S / DAY:.3g} days (the "
            f"first held time, {FIRST_HELD_S:g} s)"
        )
    registry.laws.check(law, "law")
    ps = creep_parameters(params, age_days)
    size, gauge = Prism.scaled(particles_scale)
    data = Prism.geometry(seed, size=size)
    spec = LatticeSpecimen.from_data(data)
    st = spec.struts
    ratio = float(np.mean(np.asarray(st.l_a) / np.asarray(st.l)))
    if uniform:
        spec = uniform_ratio(spec, ratio)
    duration = float(duration_days) * DAY
    loading = sustained(
        data,
        float(stress_MPa),
        duration,
        ramp=RAMP_S,
        start=FIRST_HELD_S,
        per_decade=per_decade,
        gauge=gauge,
    )
    # the law's time range: the ramp (the loading's shortest step) to the end
    material = registry.build_law(law, ps, loading, solver=solver)
    result = run(spec, material, Newton(), loading, law_name=law)
    t = result.data["time_s"]
    df = result.data[["time_s", "sigma_A_MPa", "sigma_R_MPa", "gauge_strain", "nominal_strain", "iterations"]].copy()
    df.insert(1, "time_after_loading_d", t / DAY)
    df["compliance_per_MPa"] = df["gauge_strain"] / stress_MPa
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
