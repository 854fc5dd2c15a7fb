"""The single-strut commands: ``laws``, ``demo``, ``strut``, ``compare``, ``creep``, and ``run SPEC``
(a saved test spec run again)."""

from __future__ import annotations

import sys

from .. import cli_checks
from ..spec.options import COMPARE, CREEP, STRUT
from .lattice import _lattice_finish
from .options import (
    _finish,
    _out_option,
    _output_options,
    _parameter_set,
    _params_options,
    _refine_option,
    add_test_options,
)


def _spec_command(sub, names) -> None:
    """run SPEC: a test spec file run again."""
    sp = sub.add_parser(
        "run",
        help="run a test spec again (the spec.toml every run writes beside its results.csv)",
        description="Runs the test that SPEC describes (a spec.toml that a run wrote, edited or not) and "
        "writes what that run writes into DIR, spec.toml included: an unedited spec gives the same results.csv "
        "byte for byte. docs/cli.md shows a spec.",
    )
    sp.add_argument("spec", metavar="SPEC", help="the test spec file (TOML: [test] and [parameters])")
    _out_option(sp)


def _strut_commands(sub, names) -> None:
    """laws, demo and strut."""
    lw = sub.add_parser(
        "laws",
        help="list every registered law (built-in and plugin) with its parameters",
        description="One line per law registered in the entry-point group cslbench.laws: name, class, "
        "the parameter table it reads and its parameters. With --parameters: one line per declared "
        "parameter instead (section.field, unit, valid range, meaning; static ones cannot be freed).",
    )
    lw.add_argument("--parameters", action="store_true", help="list the declared parameters of every law")
    d = sub.add_parser(
        "demo",
        help="run the main job: single-strut law comparison (table + figure)",
        description="Elastic, rate-independent CSL and rate-dependent CSL at 3.3e-5, 3.3e-3 and 0.2 1/s in "
        "pure tension, pure shear, tension-shear and compression, on the default strut. Writes results.csv "
        "(every curve, tidy), summary.csv (peaks and work per case), meta.json and comparison.png.",
    )
    _out_option(d, required=False, default="demo_out")
    _params_options(d)
    _refine_option(d)
    d.add_argument("--no-figure", action="store_true", help="skip the PNG figure")

    s = sub.add_parser(
        "strut",
        help="load one strut with one law",
        description="Monotonic loading of a single strut at a constant effective strain rate along a "
        "direction, or any piecewise-linear history from a CSV file. Writes DIR/results.csv (tidy; one "
        "block per rate, column rate_per_s), DIR/meta.json and DIR/curves.png.",
    )
    add_test_options(s, STRUT, names)
    _output_options(s)
    _refine_option(s)
    s.add_argument("--no-progress", action="store_true", help="never show a progress bar")


def _compare_and_creep_commands(sub, names) -> None:
    """compare and creep: one strut under several laws or a held stress."""
    c = sub.add_parser(
        "compare",
        help="one strut protocol with several laws: one table, one overlay figure",
        description="Monotonic loading of the default strut along a direction at a constant effective strain "
        "rate, run with each law. Maxwell takes E*_c, eta*_c from the loading duration (max strain / rate); ms "
        "builds its Kelvin chain for the protocol's time range. Writes DIR/results.csv (long format, column "
        "law, the strut columns of `cslbench strut`), DIR/summary.csv, DIR/meta.json, DIR/comparison.png.",
    )
    add_test_options(c, COMPARE, names)
    _output_options(c)
    _refine_option(c)

    k = sub.add_parser(
        "creep",
        help="hold a normal stress on one strut; compliance vs B3",
        description="A normal stress held on one strut from a given age, log-spaced output from 1e-6 days "
        "after loading. Writes DIR/results.csv (time_after_loading_d, strain_N, compliance_per_MPa, "
        "b3_compliance_per_MPa, ...), DIR/meta.json and DIR/compliance.png (against the strut-level B3 curve).",
    )
    add_test_options(k, CREEP, names)
    _output_options(k)
    _refine_option(k)


def _strut(args) -> int:
    from ..jobs.strut import run_strut_test
    from ..spec import StrutTest

    # the test's fields are the command's options of the same names
    test = StrutTest(parameters=_parameter_set(args), **{n: getattr(args, n) for n in StrutTest.option_names()})
    data, _, written, interrupted = run_strut_test(
        test, args.out, progress=False if args.no_progress else None, figure=not args.no_figure
    )
    return _finish(args, written, interrupted, f"{len(data)} rows")


def _demo(args) -> int:
    from ..io.output import staged
    from ..jobs.compare import demo

    ps = _parameter_set(args)
    with staged(args.out) as out:
        res = demo(out, parameter_set=ps, figure=not args.no_figure, refine=args.refine)
        written = sorted(p.name for p in out.iterdir())
    summary = res["summary"]
    cols = ["label", "direction", "peak_effective_stress_MPa", "effective_strain_at_peak", "work_density_MPa"]
    print(summary[cols].to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    return _finish(args, written, res["interrupted"])


def _compare(args) -> int:
    from ..jobs.compare import run_compare_test
    from ..spec import CompareTest

    # the test's fields are the command's options of the same names
    test = CompareTest(parameters=_parameter_set(args), **{n: getattr(args, n) for n in CompareTest.option_names()})
    summary, written, interrupted = run_compare_test(test, args.out, figure=not args.no_figure)
    return _compare_finish(args, summary, written, interrupted)


def _compare_finish(args, summary, written, interrupted) -> int:
    print(
        summary[["label", "peak_effective_stress_MPa", "effective_strain_at_peak", "work_density_MPa"]].to_string(
            index=False, float_format=lambda v: f"{v:.4g}"
        )
    )
    return _finish(args, written, interrupted)


def _creep(args) -> int:
    from ..jobs.strut_creep import creep_test

    overrides = cli_checks.overrides(args.overrides)
    if overrides and args.params is not None:
        # the age at loading is applied on top of the file, which a built set no longer allows
        raise ValueError("--set cannot be combined with --params FILE for creep: put the overrides in the file")
    # the test's declared fields are the command's options of the same names
    options = {name: getattr(args, name) for name in CREEP if name != "law"}
    res = creep_test(args.law, **options, params=overrides or args.params, refine=args.refine)
    return _creep_finish(args, res, figure=not args.no_figure)


def _creep_finish(args, res, figure: bool) -> int:
    """A creep test's files (the result, its spec and the compliance figure) and its lines."""
    from ..io.output import staged

    with staged(args.out) as out:
        res.save(out)
        if figure:
            from ..jobs.strut_creep import compliance_figure

            compliance_figure([res], out / "compliance.png")
        written = sorted(p.name for p in out.iterdir() if not p.name.startswith("."))
    d = res.data
    print(
        f"compliance at {d['time_after_loading_d'].iloc[-1]:.4g} days: {d['compliance_per_MPa'].iloc[-1]:.5g} /MPa "
        f"(B3 {d['b3_compliance_per_MPa'].iloc[-1]:.5g})"
    )
    return _finish(args, written, res.meta["interrupted_reason"])


def _run_spec(args) -> int:
    print("cslbench: loading JAX and the lattice tools", file=sys.stderr, flush=True)
    from ..jobs.lattice import run_lattice_test
    from ..jobs.strut import run_strut_test
    from ..spec import CompareTest, CreepTest, LatticeCreepTest, LatticeTest, load_spec

    test = load_spec(args.spec, option="SPEC")
    if isinstance(test, CompareTest):
        from ..jobs.compare import run_compare_test

        return _compare_finish(args, *run_compare_test(test, args.out))
    if isinstance(test, LatticeTest):
        return _lattice_finish(args, run_lattice_test(test, out=args.out))
    if isinstance(test, LatticeCreepTest):
        from ..jobs.lattice import run_lattice_creep_test

        return _creep_finish(args, run_lattice_creep_test(test), figure=True)
    if isinstance(test, CreepTest):
        from ..jobs.strut_creep import run_creep_test

        return _creep_finish(args, run_creep_test(test), figure=True)
    data, _, written, interrupted = run_strut_test(test, args.out)
    return _finish(args, written, interrupted, f"{len(data)} rows")


def _laws(args) -> int:
    from .. import registry

    if args.parameters:
        declared = registry.declared_parameters()
        width = max(map(len, declared), default=0)
        for name, p in declared.items():
            print(f"{name:<{width}}  {p.describe():<24}  {p.description}" + ("  (static)" if p.static else ""))
        return 0
    sources = registry.laws.sources()
    width = max(map(len, sources), default=0)
    source_width = max(map(len, sources.values()), default=0)
    loadable = registry.loadable_laws()
    for name, source in sources.items():
        cls = loadable.get(name)
        what = (
            "(cannot be loaded: see the warning)"
            if cls is None
            else f"[{cls.parameter_section}] " + ", ".join(cls.parameter_names())
        )
        print(f"{name:<{width}}  {source:<{source_width}}  {what}")
    return 0
