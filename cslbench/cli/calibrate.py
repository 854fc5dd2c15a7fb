"""The ``calibrate`` command: a fit of free parameters to targets measured on lattice runs."""

from __future__ import annotations

import sys

from ..constants import EXIT_INTERRUPTED, EXIT_PHYSICS
from .options import _out_option, _parameter_set, _params_options, _refine_option, integer


def _calibrate_command(sub, names) -> None:
    """calibrate."""
    cal = sub.add_parser(
        "calibrate",
        help="fit free parameters so that lattice runs hit targets (inverse analysis, JAX derivatives)",
        description="Reads [[target]] tables (quantity, value, tolerance, weight, run settings; optional "
        "[bounds]) from --targets, fits the --free parameters of --params by bounded least squares in "
        "log-parameters (derivatives: forward-mode JAX through the runs for the elastic-branch targets and for "
        "peak targets whose load steps all converged, 5 % secants elsewhere) or by Nelder-Mead, and "
        "writes DIR/params.toml (a complete set for --params), DIR/report.md, DIR/history.csv, "
        "DIR/convergence.png and DIR/curves.png; evaluations cached under DIR/cache (the same command resumes).",
    )
    cal.add_argument("--targets", required=True, metavar="FILE", help="targets TOML ([[target]] tables)")
    cal.add_argument(
        "--free",
        required=True,
        metavar="NAMES",
        help="comma-separated parameters to fit, section.field: any declared parameter of any registered law "
        "(csl.*, ms.*, a plugin's table; cslbench laws lists them), e.g. csl.G_s,csl.c0",
    )
    cal.add_argument(
        "--particles-scale",
        type=float,
        default=0.15,
        metavar="X",
        help="lattice size: about X times the paper specimen's particles (default: 0.15)",
    )
    cal.add_argument("--seed", type=integer, default=None, help="placement seed (default: 0)")
    cal.add_argument(
        "--seeds",
        default=None,
        metavar="S1,S2,...",
        help="a seed ensemble instead of --seed: distinct integers >= 0, comma-separated (at most 64); each "
        "lattice target is the mean over the lattices of these seeds, with its standard error (a strut target, "
        "creep_compliance, runs once); their runs go in parallel on a local Dask cluster; a target's own "
        "seeds = [...] overrides it",
    )
    cal.add_argument(
        "--method",
        default="gradient",
        choices=["gradient", "nelder-mead"],
        help="gradient (bounded least squares on the targets' derivatives) | nelder-mead (derivative-free) "
        "(default: gradient)",
    )
    cal.add_argument(
        "--max-iter",
        type=integer,
        default=20,
        metavar="K",
        help="at most K evaluations of the targets' values; the gradient method adds one derivative "
        "evaluation per step, counted apart in history.csv (default: 20)",
    )
    cal.add_argument(
        "--jacobian",
        default="auto",
        choices=["auto", "broyden"],
        help="auto (at every accepted point: forward-mode JAX where it holds, 5 %% secants elsewhere) | "
        "broyden (secants at the start only, then rank-one updates from each step, which cost no run: for "
        "runs too dear for a secant per free parameter per step) (default: auto)",
    )
    cal.add_argument(
        "--workers",
        type=integer,
        default=None,
        metavar="N",
        help="Dask workers of the runs (a local cluster): with N > 1 the runs of one evaluation, and the secant "
        "steps of a Jacobian, run N at a time, also for one seed (default: one per core, at most one per run, "
        "for --seeds; else the runs go one after another in this process)",
    )
    _refine_option(cal)
    _params_options(cal)
    _out_option(cal)


def _calibrate(args) -> int:
    print("cslbench: loading JAX and the lattice tools", file=sys.stderr, flush=True)
    from materials.free import values

    from ..calibration.job import calibrate

    res = calibrate(
        targets=args.targets,
        free=args.free,
        particles_scale=args.particles_scale,
        seed=0 if args.seed is None else args.seed,
        seeds=args.seeds,
        params=_parameter_set(args),
        method=args.method,
        max_iter=args.max_iter,
        jacobian=args.jacobian,
        refine=args.refine,
        workers=args.workers,
        out=args.out,
    )
    problem = res["problem"]
    best = res["best"]
    for t, v, se in zip(problem.targets, best.values, problem.scatter_of(best)):
        scatter = f" ± {se:.2g} (standard error over {len(problem.seeds_of(t))} seeds)" if se > 0 else ""
        print(f"{t.label}: {v:.4g}{scatter} {t.unit} (goal {t.value:g} ± {t.tolerance_text})")
    fitted = values(res["parameters"], problem.free)
    print("fitted: " + ", ".join(f"{n} = {v:.6g}" for n, v in zip(problem.free, fitted)))
    print(f"stop: {res['reason']}")
    n = len(res["evaluations"])
    print(f"wrote {args.out}/: " + ", ".join(res["files"]) + f" ({n} evaluation{'' if n == 1 else 's'})")
    if res["reason"].startswith("interrupted"):
        print(
            f"cslbench calibrate: {res['reason']}; the best point so far is in {args.out}, a rerun resumes",
            file=sys.stderr,
        )
        return EXIT_INTERRUPTED
    if res["missed"]:  # an honest stop: a fit that did not meet its targets is not a success
        for line in res["missed"]:
            print(f"cslbench calibrate: not met: {line}", file=sys.stderr)
        return EXIT_PHYSICS
    return 0
