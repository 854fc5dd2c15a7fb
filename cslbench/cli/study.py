"""The ``study`` commands: ``dif``, ``notched``, ``creep`` and ``paper``, each a cached sweep."""

from __future__ import annotations

import sys
import time
from pathlib import Path

from .. import cli_checks
from ..constants import EXIT_INTERRUPTED
from .options import OVERWRITE_HELP, RESUME_HELP, _params_options, _refine_option, _size_option, integer


def _study_commands(sub, names) -> None:
    """study dif, notched, creep and paper."""
    st = sub.add_parser(
        "study",
        help="the paper's studies: DIF vs strain rate (with and without inertia), the "
        "notched specimen's rate jumps, lattice creep",
    )
    ssub = st.add_subparsers(dest="study_command", required=True)
    df = ssub.add_parser(
        "dif",
        help="dynamic increase factor of the Dilger prism vs strain rate, with and without inertia",
        description="Log-spaced rates over the paper's range (compression 1e-6..10/s, tension 1e-9..10/s), each "
        "run without inertia (quasistatic) and, where the explicit run is affordable, with inertia; on Dask "
        "(local cluster or --scheduler), cached under DIR/cache. Writes DIR/dif.csv, DIR/dif.png, "
        "DIR/stress_strain.png and DIR/report.md.",
    )
    df.add_argument(
        "--mode", required=True, choices=["compression", "tension"], help="uniaxial compression or tension of the prism"
    )
    df.add_argument("--rates", type=integer, default=5, metavar="N", help="number of rates (default: 5)")
    df.add_argument("--seeds", type=integer, default=1, metavar="K", help="placement seeds per rate (default: 1)")
    df.add_argument(
        "--static",
        default="quasistatic",
        choices=["quasistatic", "stepped-relaxation", "dynamic-relaxation"],
        help="inertia-free integrator: quasistatic (load steps relaxed to equilibrium, the law at each "
        "step's rate) | stepped-relaxation (a fixed grid of load steps, looser acceptance) | "
        "dynamic-relaxation (damped pseudo-dynamics; its rate-law peaks are a few %% low in tension) "
        "(default: quasistatic)",
    )
    _size_option(df, "~900 particles", "the 60 x 60 x 240 mm prism, ~3 900")
    df.add_argument(
        "--law",
        default="maxwell",
        choices=names.laws,
        help="strut law (default: maxwell, the paper's section 6 combination)",
    )
    _params_options(df)
    nt = ssub.add_parser(
        "notched",
        help="notched direct tension: two rates 1000x apart and the two rate jumps on the descending branch",
        description="The notched specimen (100 x 40 x 100 mm, or scaled for --size small) at 1e-4 and 1e-1 mm/s, "
        "and the 1000x rate increase / decrease once the load fell to 0.9 of its peak, without inertia "
        "(quasistatic, the opening across the notches growing at the rate), each to 1 % of its peak. Writes DIR/notched.csv (case, peak_load_N, fracture_energy_N_per_m), DIR/notched.png and "
        "DIR/report.md; runs cached under DIR/cache.",
    )
    _size_option(nt, "~800 particles", "the full specimen, ~2 000")
    nt.add_argument("--law", default="csl-rate", choices=names.laws, help="strut law (default: csl-rate)")
    nt.add_argument(
        "--params", default=None, metavar="FILE|NAME", help="parameter file or shipped set (default: the paper's)"
    )
    nt.add_argument(
        "--platen",
        default="fixed",
        choices=["fixed", "hinged"],
        help="top platen: fixed | hinged (free to rotate, the paper's boundary) (default: fixed)",
    )
    pp = ssub.add_parser(
        "paper",
        help="the paper's sections 6-7 for the printed set and another side by side, one report",
        description="Reruns the DIF study in compression and tension (with and without inertia, at 3.3e-5, "
        "3.3e-3, 0.2, 1 and 10/s) and the notched study (hinged top platen) for the printed set (cusatis2011) and "
        "--params (default dilger-calibrated). Writes DIR/report.md (paper | printed | calibrated), DIR/paper.csv, "
        "DIR/fig2a_stress_strain.png, DIR/fig2c_dif_compression.png, DIR/fig2f_dif_tension.png, "
        "DIR/fig3b_notched.png and each set's study folders; runs cached (the same command resumes).",
    )
    pp.add_argument(
        "--params",
        default="dilger-calibrated",
        metavar="FILE|NAME",
        help="the set beside the printed one (default: dilger-calibrated)",
    )
    _size_option(pp, "the studies' small specimens", "the paper's specimens")
    pp.add_argument("--law", default="csl-rate", choices=names.laws, help="strut law (default: csl-rate)")
    pp.add_argument(
        "--convergence",
        action="store_true",
        help="run the whole study at --refine K and at 2K (DIR/refine-K, DIR/refine-2K); the report gives "
        "every number at both and its relative change",
    )
    cr = ssub.add_parser(
        "creep",
        help="a lattice prism under sustained compression with the MS law, its compliance against B3",
        description="Measures the prism's compressive strength with the law (quasistatic, 3.3e-5/s), holds "
        "--stress-fraction of it from --age-days for --duration-days (load control, log-spaced steps), and "
        "repeats the test on the lattice with every strut at the mean aggregate share (where the creep "
        "coefficient must equal the strut's B3 curve). Writes DIR/creep.csv, DIR/creep.png and DIR/report.md; "
        "runs cached under DIR/cache.",
    )
    _size_option(cr, "~900 particles", "the 60 x 60 x 240 mm prism, ~3 900")
    cr.add_argument(
        "--stress-fraction", type=float, default=0.3, help="held stress / measured strength, in (0, 1) (default: 0.3)"
    )
    cr.add_argument("--duration-days", type=float, default=1e4, help="days under load (default: 1e4)")
    cr.add_argument("--age-days", type=float, default=28.0, help="age at loading, days (default: 28)")
    cr.add_argument("--per-decade", type=integer, default=5, help="time steps per decade (default: 5)")
    cr.add_argument("--seed", type=integer, default=0, help="particle placement seed (default: 0)")
    cr.add_argument("--law", default="ms", choices=names.laws, help="strut law (default: ms, the full MS law)")
    for q in (df, nt, cr, pp):
        _refine_option(q)
        q.add_argument("--scheduler", default=None, metavar="ADDRESS", help="Dask scheduler (default: a local cluster)")
        q.add_argument("--workers", type=integer, default=1, help="local cluster workers (default: 1)")
        q.add_argument("--out", required=True, metavar="DIR", help=RESUME_HELP)
        q.add_argument("--overwrite", action="store_true", help=OVERWRITE_HELP)


def _study(args) -> int:
    from ..io.output import write_manifest

    start = time.time()
    try:
        return _run_study(args)
    except KeyboardInterrupt as err:
        # study paper composes the others: each of its studies keeps its own cache/ in its folder
        where = f"the cache/ folders under {args.out}" if args.study_command == "paper" else f"{args.out}/cache"
        print(
            f"cslbench study {args.study_command}: interrupted ({str(err) or 'SIGINT'}): the finished runs are "
            f"kept in {where}; the same command resumes from there",
            file=sys.stderr,
        )
        return EXIT_INTERRUPTED
    finally:  # the files the study wrote are its own: an --overwrite by another job removes them
        out = Path(args.out)
        if out.is_dir():
            ours = [p.name for p in out.iterdir() if p.is_file() and not p.name.startswith(".")]
            write_manifest(out, [n for n in ours if (out / n).stat().st_mtime >= start - 1.0])


def _print_study_files(out, cache: str = "cache/") -> None:
    """The success line of a study: every file it wrote (its cache, ``cache``, aside)."""
    names = sorted(p.name for p in Path(out).iterdir() if p.is_file() and not p.name.startswith("."))
    print(f"wrote {out}/: " + ", ".join(names) + f"; runs cached under {cache}")


def _run_study(args) -> int:
    from ..studies import creep_study, dif_study, notched_study, paper_study

    # what every study takes from the command line
    common = {
        "size": args.size,
        "law": args.law,
        "refine": args.refine,
        "scheduler": args.scheduler,
        "workers": args.workers,
        "out": args.out,
    }
    if args.study_command == "paper":
        res = paper_study(params=args.params, convergence=args.convergence, **common)
        print(res["table"].to_string(index=False))
        _print_study_files(args.out, "each study's cache/ in its folder")
        return 0

    if args.study_command == "creep":
        try:
            res = creep_study(
                stress_fraction=args.stress_fraction,
                duration_days=args.duration_days,
                age_days=args.age_days,
                per_decade=args.per_decade,
                seed=args.seed,
                **common,
            )
        except RuntimeError as err:  # a failed run of the study, reported with its inputs
            print(f"cslbench study creep: {err}", file=sys.stderr)
            return 3
        t = res["table"]
        print(
            f"strength {res['strength_MPa']:.2f} MPa, held {-res['stress_MPa']:.2f} MPa; creep coefficient at "
            f"{t['time_after_loading_d'].iloc[-1]:g} d: lattice {t['creep_coefficient'].iloc[-1]:.4f}, uniform "
            f"{t['creep_coefficient_uniform'].iloc[-1]:.4f}, B3 strut {t['b3_creep_coefficient'].iloc[-1]:.4f}"
        )
        _print_study_files(args.out)
        return 0
    if args.study_command == "notched":
        res = notched_study(params=args.params, platen=args.platen, **common)
        print(res["table"][["case", "peak_load_N", "fracture_energy_N_per_m"]].to_string(index=False))
        _print_study_files(args.out)
        return 0 if res["table"]["failed"].fillna("").eq("").all() else 3
    res = dif_study(
        mode=args.mode,
        n_rates=args.rates,
        seeds=args.seeds,
        params=args.params or cli_checks.overrides(args.overrides) or None,
        static=args.static,
        **common,
    )
    print(res["table"][["rate_per_s", "seed", "dif_inertia", "dif_no_inertia"]].to_string(index=False))
    print(
        f"{res['computed']} runs computed, {len(res['records']) - res['computed'] - len(res['failed'])} cached, "
        f"{len(res['failed'])} failed"
    )
    _print_study_files(args.out)
    return 0 if not res["failed"] else 3


def _resumable_job(args) -> dict | None:
    """What a resumable job's folder is the folder of (its manifest's ``job``): a study by its
    name, a fit by its targets file's path, free parameters, start set and lattice (the method, the
    budget and the targets' goals may change on a resume); None for the other commands, whose folder must be new or
    empty."""
    if args.command == "study":
        # every option that changes what the study computes or writes (not where, nor on what)
        where = {"command", "study_command", "scheduler", "workers", "out", "overwrite"}
        return {
            "command": f"study {args.study_command}",
            **{k: v for k, v in sorted(vars(args).items()) if k not in where},
        }
    if args.command == "calibrate":
        # the targets file by its path, not its text: a new goal, tolerance or weight resumes
        # the fit in its folder and reuses the cached runs (keyed by what they run)
        return {
            "command": f"calibrate --free {args.free}",
            "targets": str(Path(args.targets).resolve()),
            "params": args.params,
            "set": sorted(args.overrides or []),
            "particles_scale": args.particles_scale,
            "seed": 0 if args.seed is None else args.seed,
            "seeds": args.seeds,
            "refine": args.refine,
        }
    return None
