"""What the commands share: the options made from a test spec's declared fields, the
parameter-set, output-folder, strut and ``--refine`` options, the help texts they reuse, and
the success line every command ends with."""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

from .. import cli_checks
from ..constants import EXIT_BAD_INPUT, EXIT_INTERRUPTED

BUILT_IN_LAWS = {
    "elastic": "linear elastic, E0 of Eq 2",
    "csl": "rate-independent",
    "csl-rate": "rate-dependent cohesion, Eqs 9-10",
    "maxwell": "Maxwell creep simplification, E*_c and eta*_c from the loading duration, Eq 21",
    "ms": "full Microprestress-Solidification creep, Eqs 11-20",
}
"""One-line descriptions of the built-in laws for the help texts (plugins are listed by name)."""


def law_names() -> list[str]:
    """Every registered law (``cslbench.registry.laws``)."""
    from .. import registry

    return registry.laws.names()


def law_help() -> str:
    parts = [f"{n} ({BUILT_IN_LAWS[n]})" if n in BUILT_IN_LAWS else n for n in law_names()]
    return " | ".join(parts) + "; `cslbench laws` lists them with their parameters"


SET_HELP = (
    "override one parameter of the set, e.g. csl.long_strut_margin=0.99 (a value in [0, 1) reduces "
    "the strengths of struts longer than l_t or l_s instead of refusing them); repeatable"
)


class _Parser(argparse.ArgumentParser):
    """An argument parser that reads as a value whatever starts like a negative number (a minus
    sign, then a digit, a point and a digit, ``inf`` or ``nan``): scientific notation, lists and
    typos included (``--rate -1e-3``, ``--seeds -1,2``, ``-0x1``), which the option's check then
    refuses by name, where argparse knows only ``-1`` and ``-0.5`` and says of the rest that the
    option "expected one argument".  No option of the command line starts so."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = re.compile(r"^-(\d|\.\d|inf|nan)", re.IGNORECASE)

    def error(self, message):
        """One line, naming the option (argparse's message does), exit 2; ``--help`` has the usage."""
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def integer(text: str):
    """argparse's type of an integer option: the integer, or the text as typed for
    ``cli_checks.count`` to refuse with the option's range (argparse's own ``type=int`` says
    "invalid int value" without it; a float would echo ``1e3`` as the in-range ``1000.0``)."""
    if re.fullmatch(r"[-+]?[0-9]+", text, re.ASCII):  # not int()'s "1_000" nor other scripts' digits
        return int(text)
    return text


class _Offered(list):
    """An option's choices: the names offered (argparse lists them in its "invalid choice"
    message) and former names ``also`` read but not offered."""

    def __init__(self, offered, also=()):
        super().__init__(offered)
        self.also = tuple(also)

    def __contains__(self, name):
        return list.__contains__(self, name) or name in self.also


def add_test_options(s, declared: dict, names) -> None:
    """One option per declared field (``spec.options.Option``, e.g. ``spec.options.LATTICE``):
    ``--field-name`` with the field's default (None where ``create`` resolves it), type and
    choices, the registry's lists (``"laws"``, …) taken from ``names``."""
    for name, opt in declared.items():
        default = opt.default
        kw = {"dest": name, "default": None if opt.resolved or opt.required else default}
        text = opt.help.replace("{default}", f"{default:g}" if isinstance(default, float) else str(default))
        if "{laws}" in text:
            text = text.replace("{laws}", names.law_help)
        kind = opt.kind or type(default)
        if kind is bool:
            kw["action"] = "store_true"
        else:
            kw["type"] = integer if kind is int else kind
        choices = opt.choices
        if choices == "laws":
            choices, text = names.laws, text + names.law_help
        elif choices == "specimens":
            choices = names.specimens
        elif choices == "lattice_integrators":  # a former name is still read, not offered
            kw["metavar"] = "{" + ",".join(names.lattice_integrators) + "}"
            choices = _Offered(names.lattice_integrators, also=names.former_integrators)
        if choices is not None:
            kw["choices"] = choices if isinstance(choices, _Offered) else list(choices)
        if opt.metavar is not None:
            kw["metavar"] = opt.metavar
        if opt.nargs is not None:
            kw["nargs"] = opt.nargs
        if opt.required:
            kw["required"] = True
        s.add_argument(*opt.flag, "--" + name.replace("_", "-"), help=text, **kw)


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

    from .. import registry

    return materials.parameter_set(
        args.params, sections=registry.law_sections(), **{**cli_checks.overrides(args.overrides), **extra}
    )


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
    from ..spec.options import LATTICE

    add_test_options(s, {"geometry": LATTICE["geometry"]}, None)


REFINE_HELP = (
    "divide the integrator's numerical resolution by K: K x the load steps (and rtol / K), K x the "
    "relaxation's drive, dt / K of the explicit and strut steps; a converged answer does not move; K <= 1000 "
    "(default: 1)"
)


def _refine_option(s):
    """--refine K: every command that runs an integrator takes it (``AbstractIntegrator.refine``)."""
    s.add_argument("--refine", type=integer, default=1, metavar="K", help=REFINE_HELP)


def _output_options(s):
    """Parameter file and overrides, output directory and figure switch, common to the run commands."""
    _params_options(s)
    _out_option(s)
    s.add_argument("--no-figure", action="store_true", help="skip the PNG figure")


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
