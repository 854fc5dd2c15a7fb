"""The calibration job: fit free parameters so that lattice runs hit measured targets
(``cslbench calibrate``), and write what it found."""

from __future__ import annotations

import json
import time
from pathlib import Path

import materials
from materials.free import values

from .. import cli_checks, registry
from ..io.output import staged
from ..spec.free import check_free
from .fit import check_jacobian, fit
from .problem import Problem
from .report import missed, seeds_text, write_figures, write_history, write_report
from .targets import load_targets


def calibrate(
    *,
    targets,
    free,
    particles_scale: float = 0.15,
    seed: int = 0,
    seeds=None,
    params=None,
    method: str = "gradient",
    max_iter: int = 20,
    jacobian: str = "auto",
    refine: int = 1,
    workers=None,
    out,
) -> dict:
    """Fit the parameters ``free`` (``"csl.G_s,ms.q2"`` or a sequence; any declared parameter,
    ``cslbench.calibration.freeable()``) of the set ``params`` (file, shipped name or
    ``ParameterSet``; default the paper's) so that the ``targets`` (a TOML file,
    ``cslbench.calibration.targets``) measured on the lattice at ``particles_scale`` and
    ``seed`` reach their goals; ``seeds`` (a list, or comma-separated): a seed ensemble
    instead, each lattice target the mean over their lattices (a target's own ``seeds``
    overrides it), with its standard error in the report and ``params.toml``'s header, the
    weights scaled by it and a target within its tolerance plus one standard error met; the
    seeds' runs go in parallel on the studies' Dask sweep, cached under ``cache/runs``.  ``method``: ``"gradient"`` (bounded least squares, scipy's
    trust-region reflective, on the targets' derivatives: forward-mode JAX for the elastic-branch
    targets and for peak targets of load-stepped runs whose every step to the peak converged,
    5 % secants elsewhere, ``calibration.fit``) or ``"nelder-mead"``;
    ``max_iter``: at most this many evaluations of the targets; ``jacobian``: ``"auto"`` or
    ``"broyden"`` (``calibration.fit.JACOBIANS``: secants at the start, then rank-one updates
    that cost no run); ``refine``: the runs' ``lattice_run(refine=...)``; ``workers``: the Dask
    workers of the runs (default one a run, at most one a core, for an ensemble; for one seed
    the runs stay in this process unless ``workers`` > 1, when an evaluation's runs and the
    secant steps of a Jacobian run that many at a time, ``Problem``).

    Writes into ``out``: ``params.toml`` (the complete fitted set), ``report.md``,
    ``history.csv``, ``convergence.png``, ``curves.png``, ``fit.json`` (the stop, whether it was
    interrupted, each target's value and whether it is met, the fitted values), and ``cache/``
    (every complete evaluation, checksummed: the same call resumes from it).  Returns {"parameters", "best", "evaluations", "reason",
    "wall_time_s", "files", "problem", "missed"}; "missed" has a sentence per target not met
    (``calibration.report.missed``: why), empty when every target is met.  An interrupt stops the
    fit: the files are written for the best point so far and "reason" starts with "interrupted"."""
    start = time.perf_counter()
    check_jacobian(jacobian, method)
    if not isinstance(particles_scale, (int, float)) or not 1e-3 <= particles_scale <= 1e3:
        raise ValueError(f"particles_scale = {particles_scale!r} must lie in [1e-3, 1e3]")
    if seeds is not None:
        seeds = cli_checks.seeds("seeds", seeds)
    target_list, bounds = load_targets(targets)
    ps = materials.parameter_set(params, sections=registry.law_sections())
    free = check_free(free)  # before the lattices are placed
    laws = sorted({t.law for t in target_list})
    read = {n for law in laws for n in registry.laws.get(law, "law").parameter_names()}
    unread = [n for n in free if n not in read]
    if unread:  # its column of the Jacobian would be zero: a fit that cannot move it
        raise ValueError(f"free = {unread[0]!r} is read by none of the targets' laws {laws}: freeing it moves nothing")
    out = Path(out)
    lattices = _placed_lattices(target_list, particles_scale, (seed,) if seeds is None else seeds)
    try:
        problem = Problem(
            target_list,
            free,
            ps,
            particles_scale=particles_scale,
            seed=seed,
            seeds=seeds,
            bounds=bounds,
            cache=out / "cache",
            refine=refine,
            lattices=lattices,
            workers=workers,
        )
    except ValueError as err:
        if "[bounds]" not in str(err):
            raise
        raise ValueError(f"targets = {str(Path(targets))!r}: {err}") from None  # the file that gave the bounds
    try:
        problem.check_runs()
    except ValueError as err:
        raise ValueError(f"targets = {str(Path(targets))!r}: {err}") from None
    out.mkdir(parents=True, exist_ok=True)
    try:
        best, evals, reason = fit(
            problem,
            method=method,
            max_iter=max_iter,
            jacobian=jacobian,
            history=lambda e: write_history(problem, e, out),
        )
    finally:
        try:
            problem.close()
        except KeyboardInterrupt:
            # during the cluster's shutdown, after the fit stopped: what it found is written
            # all the same (a second interrupt stops that too)
            pass
    first = next(ev for kind, ev in evals if kind == "values")
    how = method if jacobian == "auto" or method != "gradient" else f"{method} (jacobian {jacobian})"
    fitted = problem.parameters(best.x)
    wall = time.perf_counter() - start
    header = _header(problem, best, ps, targets, how, reason)
    # the final files all at once (a failing writer leaves the folder as it was)
    with staged(out) as d:
        materials.write_parameters(fitted, d / "params.toml", header)
        write_history(problem, evals, d)
        write_report(problem, best, first, evals, reason, d, method=how, wall_s=wall)
        figures = write_figures(problem, first, best, evals, d)
        not_met = [] if reason.startswith("interrupted") else missed(problem, best, evals, reason)
        summary = _summary(problem, best, fitted, evals, reason, not_met)
        (d / "fit.json").write_text(json.dumps(summary, indent=1) + "\n")
    result = {
        "parameters": fitted,
        "best": best,
        "evaluations": evals,
        "reason": reason,
        "missed": not_met,
        "wall_time_s": wall,
        "files": ["params.toml", "report.md", "history.csv", "fit.json", *figures],
        "problem": problem,
    }
    return result


def _placed_lattices(targets, particles_scale, seeds) -> list:
    """The struts (``StrutGeometry``) of each lattice the ``targets`` run on (their own
    ``particles_scale`` and ``seeds``, else these), each placed once before any evaluation: a
    scale too small for the mix is refused here, naming particles_scale, not scored as failed
    evaluations; their struts give the law's admissible region (calibration.admissible)."""
    from ..spec.build import placed_geometry

    return [
        placed_geometry(specimen, s, scale)[0].struts()
        for specimen, scale, s in sorted(
            {(t.specimen, t.particles_scale or particles_scale, s) for t in targets for s in (t.seeds or seeds)}
        )
        if specimen != "strut"  # a strut test's strut is its own (a creep target's l_a + l_c)
    ]


def _header(problem, best, start, targets, how: str, reason: str) -> str:
    """``params.toml``'s header: where the set came from, the lattice, the stop, and for a seed
    ensemble each target's mean ± standard error."""
    lines = [
        "Written by cslbench calibrate: a complete parameter set (--params FILE).",
        f"Start set: {start.source}; targets: {Path(targets).name}; free: {', '.join(problem.free)};",
        f"lattice particles_scale {problem.particles_scale:g}, {seeds_text(problem)}; method {how}; stop: {reason.rstrip('.')}.",
    ]
    if best.scatter is not None:
        each = zip(problem.targets, best.values, problem.scatter_of(best))
        lines.append(
            "Targets (mean ± standard error over the seeds): "
            + "; ".join(f"{t.label} {v:.4g} ± {e:.2g} {t.unit}" for t, v, e in each)
            + "."
        )
    lines.append("Every value not freed is the start set's (E_c written as the number it was).")
    return "\n".join(lines)


def _summary(problem, best, fitted, evals, reason: str, not_met) -> dict:
    """``fit.json``: the stop, each target's value (and standard error, seeds) and whether it is
    met, the fitted values."""
    met = problem.met_each(best.values, best.scatter)
    return {
        "stop": reason,
        "not_met": not_met,
        "interrupted": reason.startswith("interrupted"),
        "evaluations": len(evals),
        "targets": [
            {
                "target": t.label,
                "unit": t.unit,
                "goal": t.value,
                "value": float(v),
                "standard_error": float(e),
                "seeds": [s for s in problem.seeds_of(t) if s is not None],
                "met": bool(m),
            }
            for t, v, e, m in zip(problem.targets, best.values, problem.scatter_of(best), met)
        ],
        "fitted": dict(zip(problem.free, values(fitted, problem.free).tolist())),
    }
