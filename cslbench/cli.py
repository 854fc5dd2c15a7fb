"""The ``cslbench`` command line: thin, every choice read from the registries.

    cslbench demo  [--out DIR]                       the main job: single-strut law comparison
    cslbench strut --law NAME --direction D --rate R [R ...] --out DIR
    cslbench laws                                    every registered law and its parameters

Law, integrator and specimen names come from the entry-point groups of ``cslbench.registry``,
so a law installed from another package is a choice here like the built-in ones.
"""

from __future__ import annotations

import argparse
import re
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from . import cli_checks
from .constants import EXIT_BAD_INPUT, EXIT_INTERRUPTED, EXIT_PHYSICS

DIRECTION_HELP = (
    "loading direction: tension, shear, tension-shear, compression-shear, compression, or the "
    "coupling angle omega in DEGREES from -90 (compression) through 0 (shear) to 90 (tension); "
    "tan(omega) = eps_N / (sqrt(alpha) eps_T)"
)


BUILT_IN_LAWS = {
    "elastic": "elastic",
    "csl": "rate-independent",
    "csl-rate": "rate-dependent cohesion, Eqs 9-10",
    "maxwell": "Maxwell creep simplification, E*_c and eta*_c from the loading duration, Eq 21",
    "ms": "full Microprestress-Solidification creep, Eqs 11-20",
}
"""One-line descriptions of the built-in laws for the help texts (plugins are listed by name)."""


def law_names() -> list[str]:
    """Every registered law (``cslbench.registry.laws``)."""
    from . import registry

    return registry.laws.names()


def law_help() -> str:
    parts = [f"{n} ({BUILT_IN_LAWS[n]})" if n in BUILT_IN_LAWS else n for n in law_names()]
    return " | ".join(parts) + "; `cslbench laws` lists them with their parameters"


SET_HELP = (
    "override one parameter of the set, e.g. csl.long_strut_margin=0.99 (a value in [0, 1) reduces "
    "the strengths of struts longer than l_t or l_s instead of refusing them); repeatable"
)


class _Parser(argparse.ArgumentParser):
    """An argument parser that reads every negative number as a value, scientific notation
    included (``--rate -1e-3``), where argparse's own pattern knows only ``-1`` and ``-0.5``."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")

    def error(self, message):
        """One line, naming the option (argparse's message does), exit 2; ``--help`` has the usage."""
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _set_option(s):
    s.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE", help=SET_HELP)


def _params_options(s):
    """--params FILE and --set KEY=VALUE: the parameter set a command runs with."""
    s.add_argument(
        "--params",
        default=None,
        metavar="FILE|NAME",
        help="parameter TOML file, or a shipped set: cusatis2011 (the paper's, as printed; the default) | "
        "cusatis2011-si (E_a = 30 000 MPa and c0 = 1e-2 mm/s: the misprint hypothesis) | dilger-calibrated "
        "(fitted by cslbench calibrate to the paper's results)",
    )
    _set_option(s)


def _parameter_set(args, **extra):
    """The ``ParameterSet`` of ``--params`` with the ``--set`` overrides (and ``extra``) applied."""
    import materials

    from . import registry

    return materials.parameter_set(
        args.params, sections=registry.law_sections(), **{**cli_checks.overrides(args.overrides), **extra}
    )


def _strut_options(s, defaults):
    """Strut geometry and output options shared by strut and compare."""
    s.add_argument(
        "--strut-length",
        type=float,
        default=defaults.DEFAULT_LENGTH_MM,
        metavar="MM",
        help=f"centre distance l, mm (default: {defaults.DEFAULT_LENGTH_MM:g})",
    )
    s.add_argument(
        "--diameters",
        type=float,
        nargs=2,
        default=(defaults.DEFAULT_DIAMETER_MM, defaults.DEFAULT_DIAMETER_MM),
        metavar=("D1", "D2"),
        help=f"particle diameters, mm (default: {defaults.DEFAULT_DIAMETER_MM:g} "
        f"{defaults.DEFAULT_DIAMETER_MM:g}); l must exceed (D1+D2)/2",
    )
    _output_options(s)


OVERWRITE_HELP = (
    "write into a folder that holds something: the files earlier cslbench jobs wrote there are removed "
    "first, the user's own are kept"
)
RESUME_HELP = "output directory; the same study's (fit's) folder is reused to resume from its cache"


def _size_option(s, small, paper):
    """--size small|paper of a study, each size described."""
    s.add_argument(
        "--size", default="small", choices=["small", "paper"], help=f"small: {small}; paper: {paper} (default: small)"
    )


def _out_option(s, required=True, default=None):
    """--out DIR and --overwrite."""
    s.add_argument(
        "--out",
        required=required,
        default=default,
        metavar="DIR",
        help="output directory" + ("" if required else f" (default: {default})"),
    )
    s.add_argument("--overwrite", action="store_true", help=OVERWRITE_HELP)


def _geometry_option(s):
    s.add_argument(
        "--geometry",
        default=None,
        metavar="PREFIX",
        help="a Chrono Workbench geometry (the prefix of its PREFIX-data-*.dat files) instead of --specimen; "
        "loaded along z, its bounding box's faces the platens",
    )


REFINE_HELP = (
    "divide the integrator's numerical resolution by K: K x the load steps (and rtol / K), K x the "
    "relaxation's drive, dt / K of the explicit and strut steps; a converged answer does not move (default: 1)"
)


def _refine_option(s):
    """--refine K: every command that runs an integrator takes it (``AbstractIntegrator.refine``)."""
    s.add_argument("--refine", type=int, default=1, metavar="K", help=REFINE_HELP)


def _output_options(s):
    """Parameter file and overrides, output directory and figure switch, common to the run commands."""
    _params_options(s)
    _out_option(s)
    s.add_argument("--no-figure", action="store_true", help="skip the PNG figure")


def _parser() -> argparse.ArgumentParser:
    # nothing heavy here (no JAX): a bad option is refused at once
    from . import registry

    names = SimpleNamespace(
        laws=law_names(),
        law_help=law_help(),
        # by name, without importing the classes; lattice_run refuses any other single-strut integrator
        lattice_integrators=[n for n in registry.integrators.names() if n != "strut-control"],
        former_integrators=[old for old, _ in registry.integrators.aliases],
        specimens=registry.specimens.names(),
    )

    p = _Parser(
        prog="cslbench",
        description="A bench for meso-scale concrete strut laws (CSL with rate effects). Units: N, mm, s, MPa.",
    )
    p.add_argument("--version", action="version", version=f"cslbench {_version()}")
    sub = p.add_subparsers(dest="command", required=True)

    for commands in (
        _spec_command,
        _strut_commands,
        _compare_and_creep_commands,
        _lattice_commands,
        _calibrate_command,
        _study_commands,
    ):
        commands(sub, names)
    return p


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
    from . import constants as protocols
    from . import constants as strut_defaults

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
    s.add_argument("--law", required=True, choices=names.laws, help=names.law_help)
    s.add_argument(
        "--solver",
        default="exponential",
        choices=["exponential", "diffrax"],
        help="creep ODE solver of the ms law (default: exponential)",
    )
    s.add_argument("--direction", default=None, help=DIRECTION_HELP + " (required unless --history)")
    s.add_argument(
        "--rate",
        type=float,
        nargs="+",
        default=None,
        metavar="PER_S",
        help="effective strain rate(s), 1/s; several give one run each (required unless --history)",
    )
    s.add_argument(
        "--history",
        default=None,
        metavar="FILE",
        help="CSV with time_s and, per component X in N, M, L, either strain_X (strain-controlled) "
        "or stress_X_MPa (stress-controlled); the first row must be zero",
    )
    s.add_argument(
        "--steps-per-segment", type=int, default=100, help="steps between consecutive rows of --history (default: 100)"
    )
    s.add_argument(
        "--control",
        default="strain,strain,strain",
        metavar="N,M,L",
        help="with --direction: 'strain' or 'stress' per component N,M,L; stress-controlled "
        "components are held at zero stress, e.g. strain,stress,stress = tension with free "
        "shear (default: strain,strain,strain)",
    )
    s.add_argument(
        "--max-strain",
        type=float,
        default=protocols.DEFAULT_MAX_STRAIN,
        metavar="X",
        help=f"end effective strain, - (default: {protocols.DEFAULT_MAX_STRAIN:g})",
    )
    s.add_argument(
        "--strain-step",
        type=float,
        default=protocols.DEFAULT_STRAIN_STEP,
        metavar="X",
        help=f"effective strain per step, - (default: {protocols.DEFAULT_STRAIN_STEP:g})",
    )
    _strut_options(s, strut_defaults)
    _refine_option(s)
    s.add_argument("--no-progress", action="store_true", help="never show a progress bar")


def _compare_and_creep_commands(sub, names) -> None:
    """compare and creep: one strut under several laws or a held stress."""
    from . import constants as strut_defaults

    c = sub.add_parser(
        "compare",
        help="one strut protocol with several laws: one table, one overlay figure",
        description="Monotonic loading of the default strut along a direction at a constant effective strain "
        "rate, run with each law. Maxwell takes E*_c, eta*_c from the loading duration (max strain / rate); ms "
        "builds its Kelvin chain for the protocol's time range. Writes DIR/results.csv (long format, column "
        "law, the strut columns of `cslbench strut`), DIR/summary.csv, DIR/meta.json, DIR/comparison.png.",
    )
    c.add_argument(
        "--laws",
        default="csl-rate,maxwell,ms",
        help="comma-separated law names (default: csl-rate,maxwell,ms); " + names.law_help,
    )
    c.add_argument("--direction", default="compression", help=DIRECTION_HELP + " (default: compression)")
    c.add_argument(
        "--rate",
        type=float,
        default=3.3e-5,
        metavar="PER_S",
        help="effective strain rate, 1/s (default: 3.3e-5, Dilger's slowest)",
    )
    c.add_argument("--max-strain", type=float, default=2e-3, metavar="X", help="end effective strain (default: 2e-3)")
    c.add_argument(
        "--strain-step", type=float, default=1e-5, metavar="X", help="effective strain per step (default: 1e-5)"
    )
    c.add_argument("--solver", default="exponential", choices=["exponential", "diffrax"], help="ms creep solver")
    _strut_options(c, strut_defaults)
    _refine_option(c)

    k = sub.add_parser(
        "creep",
        help="hold a normal stress on one strut; compliance vs B3",
        description="A normal stress held on one strut from a given age, log-spaced output from 1e-6 days "
        "after loading. Writes DIR/results.csv (time_after_loading_d, strain_N, compliance_per_MPa, "
        "b3_compliance_per_MPa, ...), DIR/meta.json and DIR/compliance.png (against the strut-level B3 curve).",
    )
    k.add_argument("--law", default="ms", choices=names.laws, help="creep law (default: ms): " + names.law_help)
    k.add_argument(
        "--solver",
        default="exponential",
        choices=["exponential", "diffrax"],
        help="ms creep solver (default: exponential)",
    )
    k.add_argument("--age-days", type=float, default=28.0, metavar="T0", help="age at loading, days (default: 28)")
    k.add_argument(
        "--stress-MPa",
        type=float,
        default=2.0,
        metavar="S",
        help="held normal stress, MPa; negative = compression (default: 2, elastic range)",
    )
    k.add_argument("--duration-days", type=float, default=1e4, metavar="D", help="days after loading (default: 1e4)")
    k.add_argument("--per-decade", type=int, default=20, help="steps per decade of time (default: 20)")
    k.add_argument("--l-a", type=float, default=6.0, metavar="MM", help="aggregate length l_a, mm (default: 6)")
    k.add_argument("--l-c", type=float, default=4.0, metavar="MM", help="mortar length l_c, mm (default: 4)")
    _output_options(k)
    _refine_option(k)


def _lattice_commands(sub, names) -> None:
    """lattice build, elastic, export and import."""
    lat = sub.add_parser(
        "lattice", help="3D particle lattices: build, inspect, elastic check, Workbench files in and out"
    )
    lsub = lat.add_subparsers(dest="lattice_command", required=True)
    b = lsub.add_parser(
        "build",
        help="generate a specimen's lattice; print statistics, write VTK + JSON",
        description="Mix design -> particles (seeded try-and-reject placement) -> surface nodes -> Delaunay "
        "struts -> tessellated areas and masses. Writes DIR/lattice.vtu (particles and struts, for ParaView) "
        "and DIR/lattice.json (counts per size, surface nodes, struts, volumes, mass, timings).",
    )
    e = lsub.add_parser(
        "elastic",
        help="quasi-static elastic uniaxial test: macroscopic E and Poisson's ratio",
        description="Builds the lattice, assembles the elastic stiffness of the Elastic law (E0 of Eq 2 per strut, "
        "shear alpha E0) and solves a uniaxial test with laterally free ends. Writes DIR/elastic.json with E_MPa, "
        "nu, E0_MPa (mean strut modulus) and alpha.",
    )
    x = lsub.add_parser(
        "export",
        help="write a specimen's lattice as Chrono Workbench geometry files (Chrono, JAX-LDPM, FERIS, ParaView)",
        description="Writes DIR/NAME-data-nodes.dat, -data-particles.dat (diameter 0: a surface node), "
        "-data-tets.dat, -data-facets.dat (LDPM layout, 12 facets per tetrahedron), -data-facetsVertices.dat "
        "and -para-mesh.000.vtk (docs/lattices.md, Geometry in and out). Reading them back with "
        "'lattice import' gives the same lattice to round-off.",
    )
    x.add_argument("--format", default="workbench", choices=["workbench"], help="file layout (default: workbench)")
    x.add_argument("--name", default=None, help="file prefix inside DIR (default: the specimen's name)")
    x.add_argument(
        "--particles-scale",
        type=float,
        default=1.0,
        metavar="X",
        help="scale the specimen dimensions by X^(1/3): about X times the particles (default: 1)",
    )
    for q in (b, e, x):
        q.add_argument(
            "--specimen",
            default="prism",
            choices=names.specimens,
            help="prism: 60 x 60 x 240 mm (Dilger); notched: 100 x 40 x 100 mm with two 12.5 mm side "
            "notches (default: prism)",
        )
        q.add_argument("--mix", default=None, metavar="FILE", help="mix-design TOML (default: the Dilger mix)")
        q.add_argument("--seed", type=int, default=0, help="placement seed (default: 0)")
        _out_option(q)
    im = lsub.add_parser(
        "import",
        help="read a Chrono Workbench geometry (LDPM or CSL facets): statistics, VTK + JSON",
        description="Reads PREFIX-data-nodes.dat, -data-particles.dat, -data-tets.dat, -data-facets.dat (19 "
        "columns LDPM or 24 CSL, with -data-edges.dat) and -data-facetsVertices.dat into a lattice: a strut per "
        "particle pair that shares facets, its area the facets' projected areas. Writes DIR/lattice.vtu and "
        "DIR/lattice.json as 'lattice build' does; 'lattice elastic --geometry PREFIX' and 'lattice run "
        "--geometry PREFIX' load it.",
    )
    im.add_argument(
        "prefix", metavar="PREFIX", help="the files' common prefix, e.g. DIR/NAME of DIR/NAME-data-nodes.dat"
    )
    im.add_argument("--format", default="workbench", choices=["workbench"], help="file layout (default: workbench)")
    im.add_argument("--mix", default=None, metavar="FILE", help="mix-design TOML for the density (default: Dilger)")
    _out_option(im)
    for q in (e,):
        _geometry_option(q)
    e.add_argument("--alpha", type=float, default=None, help="override alpha (-) of the parameter set")
    _params_options(e)
    _lattice_run_command(lsub, names)


def _lattice_run_command(lsub, names) -> None:
    """lattice run, a subcommand of ``lsub``."""
    rn = lsub.add_parser(
        "run",
        help="uniaxial lattice run with any law, with inertia (explicit) or without (quasistatic)",
        description="Held face z = 0, driven face z = L at a nominal strain rate. Writes DIR/results.csv "
        "(time_s, nominal_strain, gauge_strain, sigma_A_MPa, sigma_R_MPa, external_work_Nmm, elastic_energy_Nmm, "
        "kinetic_energy_Nmm, dissipated_energy_Nmm, damping_energy_Nmm, the equilibrium and platen columns "
        "docs/cli.md lists; notched: displacement_mm, load_N), "
        "DIR/meta.json, DIR/stress_strain.png and DIR/vtk/cracks_NNN.vtu (crack openings, ParaView). A strut "
        "that turns non-finite stops the run with its single-strut reproducer in DIR/failure/.",
    )
    rn.add_argument("--specimen", default="prism", choices=names.specimens, help="specimen (default: prism)")
    _geometry_option(rn)
    rn.add_argument(
        "--platen",
        default="fixed",
        choices=["fixed", "hinged"],
        help="driven platen: fixed (translates only) | hinged (also free to rotate about the thickness axis, "
        "the paper's notched test) (default: fixed)",
    )
    rn.add_argument(
        "--mode",
        default=None,
        choices=["compression", "tension"],
        help="loading mode; with it --rate is a magnitude (default: the sign of --rate)",
    )
    rn.add_argument("--law", default="csl-rate", choices=names.laws, help=names.law_help)
    rn.add_argument(
        "--rate",
        type=float,
        default=-0.2,
        metavar="PER_S",
        help="nominal strain rate, 1/s; without --mode negative = compression (default: -0.2)",
    )
    rn.add_argument(
        "--max-strain",
        type=float,
        default=None,
        metavar="X",
        help="nominal end strain (default: 5e-3 compression, 1e-3 tension); with --control opening the run "
        "lasts X / rate and the opening across the notches reaches about X x height",
    )
    rn.add_argument(
        "--integrator",
        default="explicit",
        choices=names.lattice_integrators + names.former_integrators,
        metavar="{" + ",".join(names.lattice_integrators) + "}",
        help="explicit (inertia) | quasistatic (no inertia, every row an equilibrium: load steps relaxed "
        "to equilibrium, the law at each step's rate, steps cut where the load bends, snap-backs crossed and "
        "recorded; its former second name equilibrium is still accepted) | dynamic-relaxation (damped pseudo-dynamics, the law at the "
        "physical rate; its damping carries part of the post-peak load) | stepped-relaxation (load-stepped "
        "relaxation with a fixed grid and a looser acceptance) | newton (no inertia, Newton per load step; "
        "fails where the descending branch snaps back) (default: explicit)",
    )
    rn.add_argument("--end", default="free", choices=["free", "bonded"], help="end conditions (default: free)")
    rn.add_argument(
        "--ramp-fraction",
        type=float,
        default=0.1,
        help="fraction of the run over which the end velocity starts smoothly (default: 0.1)",
    )
    rn.add_argument(
        "--stop-post-peak",
        "--stop-fraction",
        dest="stop_fraction",
        type=float,
        default=None,
        metavar="F",
        help="stop on the descending branch when |sigma_A| < F x peak (e.g. 0.5); default: run to --max-strain",
    )
    rn.add_argument(
        "--particles-scale",
        type=float,
        default=1.0,
        metavar="X",
        help="scale the specimen (and gauge) dimensions by X^(1/3): about X times the particles "
        "(default: 1, the paper's specimen)",
    )
    rn.add_argument("--seed", type=int, default=0, help="placement seed (default: 0)")
    rn.add_argument(
        "--record-every",
        type=int,
        default=None,
        help="explicit steps per recorded row (default: about 400 rows over the run)",
    )
    rn.add_argument(
        "--periods",
        type=float,
        default=None,
        help="dynamic-relaxation: drive time in loading-mode periods (default: 50)",
    )
    rn.add_argument(
        "--steps", type=int, default=None, help="quasistatic, stepped-relaxation, newton: load steps (default: 200)"
    )
    rn.add_argument(
        "--rtol",
        type=float,
        default=None,
        help="quasistatic, stepped-relaxation, newton: equilibrium when max |residual| <= RTOL x max |reaction| "
        "(default: quasistatic, stepped-relaxation 1e-5; newton 1e-6, use 1e-5 for the rate-dependent laws, whose residual stalls "
        "near 1.3e-6 once struts soften)",
    )
    rn.add_argument("--snapshots", type=int, default=10, help="VTK snapshots over the run (default: 10)")
    rn.add_argument(
        "--control",
        default="platen",
        choices=["platen", "opening"],
        help="what grows at the rate: platen (the driven platen's displacement) | opening (notched only: the "
        "opening across the notches over the gauge grows at rate x height, as a laboratory test keeps the "
        "post-peak stable; quasistatic, stepped-relaxation, newton) (default: platen)",
    )
    _refine_option(rn)
    _params_options(rn)
    _out_option(rn)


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
    cal.add_argument("--seed", type=int, default=0, help="placement seed (default: 0)")
    cal.add_argument(
        "--method",
        default="gradient",
        choices=["gradient", "nelder-mead"],
        help="gradient (bounded least squares on the targets' derivatives) | nelder-mead (derivative-free) "
        "(default: gradient)",
    )
    cal.add_argument(
        "--max-iter",
        type=int,
        default=20,
        metavar="K",
        help="at most K evaluations of the targets' values; the gradient method adds one derivative "
        "evaluation per step, counted apart in history.csv (default: 20)",
    )
    _refine_option(cal)
    _params_options(cal)
    _out_option(cal)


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
    df.add_argument("--rates", type=int, default=5, metavar="N", help="number of rates (default: 5)")
    df.add_argument("--seeds", type=int, default=1, metavar="K", help="placement seeds per rate (default: 1)")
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
    cr.add_argument("--per-decade", type=int, default=5, help="time steps per decade (default: 5)")
    cr.add_argument("--seed", type=int, default=0, help="particle placement seed (default: 0)")
    cr.add_argument("--law", default="ms", choices=names.laws, help="strut law (default: ms, the full MS law)")
    for q in (df, nt, cr, pp):
        _refine_option(q)
        q.add_argument("--scheduler", default=None, metavar="ADDRESS", help="Dask scheduler (default: a local cluster)")
        q.add_argument("--workers", type=int, default=1, help="local cluster workers (default: 1)")
        q.add_argument("--out", required=True, metavar="DIR", help=RESUME_HELP)
        q.add_argument("--overwrite", action="store_true", help=OVERWRITE_HELP)


def _finish(args, written, interrupted, detail: str = "") -> int:
    """The success line, naming every file written; for an interrupted run the note on stderr
    and exit code 130."""
    out = Path(args.out)
    print(f"wrote {out}/: " + ", ".join(written) + (f" ({detail})" if detail else ""))
    if interrupted:
        print(
            f"cslbench {args.command}: interrupted ({interrupted}): the rows computed so far are in {out} "
            '(meta.json: "interrupted": true)',
            file=sys.stderr,
        )
        return EXIT_INTERRUPTED
    return 0


def _strut(args) -> int:
    from .jobs.strut import run_strut_test
    from .spec import StrutTest

    test = StrutTest(
        law=args.law,
        parameters=_parameter_set(args),
        strut_length=args.strut_length,
        diameters=tuple(args.diameters),
        direction=args.direction,
        rate=tuple(args.rate or ()),
        control=args.control,
        max_strain=args.max_strain,
        strain_step=args.strain_step,
        history=args.history,
        steps_per_segment=args.steps_per_segment,
        solver=args.solver,
        refine=args.refine,
    )
    data, _, written, interrupted = run_strut_test(
        test, args.out, progress=False if args.no_progress else None, figure=not args.no_figure
    )
    return _finish(args, written, interrupted, f"{len(data)} rows")


def _demo(args) -> int:
    from .io.output import staged
    from .jobs.compare import demo

    ps = _parameter_set(args)
    with staged(args.out) as out:
        res = demo(out, parameter_set=ps, figure=not args.no_figure, refine=args.refine)
        written = sorted(p.name for p in out.iterdir())
    summary = res["summary"]
    cols = ["label", "direction", "peak_effective_stress_MPa", "effective_strain_at_peak", "work_density_MPa"]
    print(summary[cols].to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    return _finish(args, written, res["interrupted"])


def _compare(args) -> int:
    from integrators import StrutControl

    from . import protocols, registry
    from .io.output import staged
    from .jobs.compare import Case, comparison_figure, run_cases, write_comparison
    from .jobs.strut import direction_of, warn_coarse_step
    from .specimens import SingleStrut

    ps = _parameter_set(args)
    names = [n.strip() for n in args.laws.split(",") if n.strip()]
    for n in names:
        registry.laws.check(n, "--laws entry")
    direction = direction_of(args.direction)
    pr = protocols.monotonic(
        direction, args.rate, max_strain=args.max_strain, alpha=ps.csl.alpha, strain_step=args.strain_step
    )
    label = args.direction
    cases = [
        Case(n, registry.build_law(n, ps, pr, option="--laws entry", solver=args.solver), label, args.rate, pr)
        for n in names
    ]
    specimen = SingleStrut(args.strut_length, *args.diameters)
    warn_coarse_step(args.strain_step, ps, cases[0].material, specimen)
    curves, summary, metas = run_cases(cases, specimen, StrutControl(refine=args.refine))
    interrupted = next((m["interrupted_reason"] for m in metas if m["interrupted"]), None)
    meta = {
        "command": "compare",
        "laws": names,
        "parameters": ps.to_dict(),
        "runs": metas,
        "interrupted": bool(interrupted),
        "interrupted_reason": interrupted,
    }
    with staged(args.out) as out:
        write_comparison(out, curves, summary, meta)
        if not args.no_figure:
            comparison_figure(curves, summary, ps.csl, float(specimen.struts.l[0]), out / "comparison.png")
        written = sorted(p.name for p in out.iterdir())
    print(
        summary[["label", "peak_effective_stress_MPa", "effective_strain_at_peak", "work_density_MPa"]].to_string(
            index=False, float_format=lambda v: f"{v:.4g}"
        )
    )
    return _finish(args, written, interrupted)


def _creep(args) -> int:
    from .io.output import staged
    from .jobs.strut_creep import creep_test

    overrides = cli_checks.overrides(args.overrides)
    if overrides and args.params is not None:
        # the age at loading is applied on top of the file, which a built set no longer allows
        raise ValueError("--set cannot be combined with --params FILE for creep: put the overrides in the file")
    res = creep_test(
        args.law,
        stress_MPa=args.stress_MPa,
        age_days=args.age_days,
        duration_days=args.duration_days,
        l_a=args.l_a,
        l_c=args.l_c,
        solver=args.solver,
        per_decade=args.per_decade,
        params=overrides or args.params,
        refine=args.refine,
    )
    with staged(args.out) as out:
        res.save(out)
        if not args.no_figure:
            from .jobs.strut_creep import compliance_figure

            compliance_figure([res], out / "compliance.png")
        written = sorted(p.name for p in out.iterdir() if not p.name.startswith("."))
    d = res.data
    print(
        f"compliance at {d['time_after_loading_d'].iloc[-1]:.4g} days: {d['compliance_per_MPa'].iloc[-1]:.5g} /MPa "
        f"(B3 {d['b3_compliance_per_MPa'].iloc[-1]:.5g})"
    )
    return _finish(args, written, res.meta["interrupted_reason"])


def _lattice(args) -> int:
    from . import registry
    from .io import write_vtk
    from .io.results import write_json
    from .lattice import MixDesign

    if args.lattice_command == "run":
        print("cslbench: loading JAX and the lattice tools", file=sys.stderr, flush=True)
        from .jobs.lattice import lattice_run

        params = _parameter_set(args)
        res = lattice_run(
            specimen=args.specimen,
            geometry=args.geometry,
            law=args.law,
            rate=args.rate,
            mode=args.mode,
            max_strain=args.max_strain,
            integrator=args.integrator,
            seed=args.seed,
            params=params,
            end=args.end,
            platen=args.platen,
            record_every=args.record_every,
            steps=args.steps,
            rtol=args.rtol,
            periods=args.periods,
            ramp_fraction=args.ramp_fraction,
            stop_fraction=args.stop_fraction,
            particles_scale=args.particles_scale,
            snapshots=args.snapshots,
            control=args.control,
            refine=args.refine,
            out=args.out,
        )
        return _lattice_finish(args, res)
    from .io.output import staged
    from .io.workbench import read_workbench, write_workbench

    mix = MixDesign.from_toml(args.mix)
    if args.lattice_command == "export":
        from .jobs.lattice import placed_geometry

        data = placed_geometry(args.specimen, args.seed, args.particles_scale, mix=mix)[0]
        with staged(args.out) as out:
            names = [p.name for p in write_workbench(data, out / (args.name or args.specimen))]
        print(
            f"{data.n_aggregate} particles, {data.n_particles - data.n_aggregate} surface nodes, {len(data.ends)} "
            f"struts, {len(data.tets)} tetrahedra"
        )
        return _finish(args, names, None)
    if args.lattice_command == "import" or getattr(args, "geometry", None):
        data = read_workbench(args.prefix if args.lattice_command == "import" else args.geometry, mix=mix)
    else:
        data = registry.specimens.get(args.specimen, "--specimen").geometry(args.seed, mix=mix)
    stats = data.statistics()
    if args.lattice_command in ("build", "import"):
        with staged(args.out) as out:
            write_vtk(data, out / "lattice.vtu")
            write_json(out / "lattice.json", stats)
        for key in (
            "particles",
            "particles_per_size",
            "surface_nodes",
            "struts",
            "struts_by_kind",
            "volume_mm3",
            "strut_volume_mm3",
            "aggregate_volume_fraction",
            "mass_t",
            "strut_length_mm",
        ):
            print(f"{key:>26}: {stats[key]}")
        return _finish(args, ["lattice.vtu", "lattice.json"], None)
    import materials

    from .analysis import uniaxial_elastic
    from .specimens import LatticeSpecimen

    ps = _parameter_set(args, **({} if args.alpha is None else {"csl.alpha": args.alpha}))
    spec = LatticeSpecimen.from_data(data)
    k = np.asarray(materials.Elastic(ps.csl).elastic_stiffness(spec.struts))
    res = uniaxial_elastic(data, k)
    res.update(
        {
            "alpha": ps.csl.alpha,
            "E0_MPa": float(k[:, 0].mean()),
            "seed": args.seed if args.geometry is None else None,
            "specimen": args.specimen if args.geometry is None else data.source,
            "lattice": {key: stats[key] for key in ("particles", "struts")},
        }
    )
    with staged(args.out) as out:
        write_json(out / "elastic.json", res)
    print(
        f"E = {res['E_MPa']:.0f} MPa, nu = {res['nu']:.4f} (alpha = {ps.csl.alpha:g}, mean E0 = {res['E0_MPa']:.0f} MPa)"
    )
    return _finish(args, ["elastic.json"], None)


def _lattice_finish(args, res) -> int:
    """The peak line and the success line of a lattice run written into ``args.out``."""
    d = res.data
    k = int(np.argmax(np.abs(d["sigma_A_MPa"])))
    print(
        f"peak |sigma_A| = {abs(d['sigma_A_MPa'].iloc[k]):.3f} MPa at gauge strain "
        f"{d['gauge_strain'].iloc[k]:.4g}" + (" (interrupted: the rows so far)" if res.meta["interrupted"] else "")
    )
    written = [str(p.relative_to(Path(args.out))) for p in res.written]
    return _finish(args, written, res.meta["interrupted_reason"], f"{len(d)} rows")


def _run_spec(args) -> int:
    print("cslbench: loading JAX and the lattice tools", file=sys.stderr, flush=True)
    from .jobs.lattice import run_lattice_test
    from .jobs.strut import run_strut_test
    from .spec import LatticeTest, load_spec

    test = load_spec(args.spec, option="SPEC")
    if isinstance(test, LatticeTest):
        return _lattice_finish(args, run_lattice_test(test, out=args.out))
    data, _, written, interrupted = run_strut_test(test, args.out)
    return _finish(args, written, interrupted, f"{len(data)} rows")


def _calibrate(args) -> int:
    print("cslbench: loading JAX and the lattice tools", file=sys.stderr, flush=True)
    from .calibration.free import values
    from .jobs.calibrate import calibrate

    res = calibrate(
        targets=args.targets,
        free=args.free,
        particles_scale=args.particles_scale,
        seed=args.seed,
        params=_parameter_set(args),
        method=args.method,
        max_iter=args.max_iter,
        refine=args.refine,
        out=args.out,
    )
    problem = res["problem"]
    for t, v in zip(problem.targets, res["best"].values):
        print(f"{t.label}: {v:.4g} {t.unit} (goal {t.value:g} ± {t.tolerance:.0%})")
    fitted = values(res["parameters"], problem.free)
    print("fitted: " + ", ".join(f"{n} = {v:.6g}" for n, v in zip(problem.free, fitted)))
    print(f"stop: {res['reason']}")
    print(f"wrote {args.out}/: " + ", ".join(res["files"]) + f" ({len(res['evaluations'])} evaluations)")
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


def _laws(args) -> int:
    from . import registry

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


def _study(args) -> int:
    from .io.output import write_manifest

    start = time.time()
    try:
        return _run_study(args)
    except KeyboardInterrupt as err:
        print(
            f"cslbench study {args.study_command}: interrupted ({str(err) or 'SIGINT'}): the finished runs are "
            f"kept in {args.out}/cache; the same command resumes from there",
            file=sys.stderr,
        )
        return EXIT_INTERRUPTED
    finally:  # the files the study wrote are its own: an --overwrite by another job removes them
        out = Path(args.out)
        if out.is_dir():
            ours = [p.name for p in out.iterdir() if p.is_file() and not p.name.startswith(".")]
            write_manifest(out, [n for n in ours if (out / n).stat().st_mtime >= start - 1.0])


def _print_study_files(out) -> None:
    """The success line of a study: every file it wrote (its cache aside)."""
    names = sorted(p.name for p in Path(out).iterdir() if p.is_file() and not p.name.startswith("."))
    print(f"wrote {out}/: " + ", ".join(names) + "; runs cached under cache/")


def _run_study(args) -> int:
    from .studies import creep_study, dif_study, notched_study, paper_study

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
        res = paper_study(params=args.params, **common)
        print(res["table"].to_string(index=False))
        _print_study_files(args.out)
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
    name, a fit by its targets file, free parameters, start set and lattice (the method and the
    budget may change on a resume); None for the other commands, whose folder must be new or
    empty."""
    if args.command == "study":
        # every option that changes what the study computes or writes (not where, nor on what)
        where = {"command", "study_command", "scheduler", "workers", "out", "overwrite"}
        return {
            "command": f"study {args.study_command}",
            **{k: v for k, v in sorted(vars(args).items()) if k not in where},
        }
    if args.command == "calibrate":
        import hashlib

        targets = Path(args.targets).read_bytes() if Path(args.targets).is_file() else b""
        return {
            "command": f"calibrate --free {args.free}",
            "targets_sha256": hashlib.sha256(targets).hexdigest(),
            "params": args.params,
            "set": sorted(args.overrides or []),
            "particles_scale": args.particles_scale,
            "seed": args.seed,
            "refine": args.refine,
        }
    return None


def _version() -> str:
    """The installed distribution's version (no heavy import)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("cslbench")
    except PackageNotFoundError:  # run from a source tree that was not installed
        return "unknown (not installed)"


def _raise_on_sigterm(signum, frame):
    # SIGTERM stops a run like Ctrl-C: at the next step, with the rows so far written
    raise KeyboardInterrupt("SIGTERM")


def main(argv=None) -> int:
    """Run one command; returns the exit code: 0 success, 2 bad input, 3 the physics refused or
    the run could not go on, 130 interrupted (SIGINT or SIGTERM; the rows so far are written)."""
    import contextlib
    import signal

    from .io.output import OutputFolder

    args = _parser().parse_args(argv)
    name = f"cslbench {args.command}"
    previous = signal.signal(signal.SIGTERM, _raise_on_sigterm)
    try:
        cli_checks.check(args)
        out = getattr(args, "out", None)
        # a study's (a calibration's) folder holds its cache, so running again into it resumes
        folder = (
            OutputFolder(out, overwrite=getattr(args, "overwrite", False), job=_resumable_job(args))
            if out is not None
            else contextlib.nullcontext()
        )
        with folder:
            return {
                "run": _run_spec,
                "demo": _demo,
                "strut": _strut,
                "compare": _compare,
                "creep": _creep,
                "lattice": _lattice,
                "study": _study,
                "calibrate": _calibrate,
                "laws": _laws,
            }[args.command](args)
    except ValueError as err:
        print(f"{name}: error: {_as_option(_one_line(err), args)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt as err:
        why = str(err) or "SIGINT"
        print(f"{name}: interrupted ({why}) before any row was complete: nothing was written", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # the reader went away (cslbench laws | head): nothing more to say
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except OSError as err:  # the disk, not the input: full, gone, or read-only while writing
        where = f" {err.filename}" if err.filename else ""
        print(f"{name}: cannot write{where}: {err.strerror or err}", file=sys.stderr)
        return EXIT_PHYSICS
    except Exception as err:
        from integrators.errors import IntegrationError

        from .errors import PhysicsRefused

        if not isinstance(err, (IntegrationError, PhysicsRefused)):
            raise
        # the physics refused, or the run started but could not go on: say where (step, time, strut)
        print(f"{name}: run stopped: {_as_option(_one_line(err), args)}", file=sys.stderr)
        if isinstance(err, IntegrationError) and err.result is not None and getattr(args, "out", None):
            if not (Path(args.out) / "results.csv").exists():  # the job did not write them itself
                err.result.save(args.out)
            print(f"{name}: the rows up to the last converged step are in {args.out}", file=sys.stderr)
        return EXIT_PHYSICS
    finally:
        signal.signal(signal.SIGTERM, previous)


def _one_line(err) -> str:
    return " ".join(str(err).split())


# the arguments whose option is not named after them (argparse ``dest``)
OPTION_OF = {"overrides": "--set", "stop_fraction": "--stop-post-peak"}


def _as_option(message: str, args) -> str:
    """A message of the Python API names its arguments in its first clause (``particles_scale =
    0.02 ...``); on the command line it names the options that set them (``--particles-scale 0.02 ...``)."""

    def option(match):
        name = match.group(1)
        if name in OPTION_OF:
            return f"{OPTION_OF[name]} "
        if not name.endswith("command") and hasattr(args, name):
            return f"--{name.replace('_', '-')} "
        return match.group(0)

    # only the first clause names the call's arguments; after a colon come a file's own fields
    # (``targets.toml: target 1: particles_scale = -1``), which keep their names
    head, sep, tail = message.partition(": ")
    return re.sub(r"(?<![-\w.])([a-z][A-Za-z0-9_]*) = ", option, head) + sep + tail


if __name__ == "__main__":
    raise SystemExit(main())
