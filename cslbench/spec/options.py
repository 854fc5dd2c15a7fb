"""The fields of the test specs that their commands offer as options: each declared once,
with its default and help, so that the spec (``LatticeTest``, ``CreepTest``) and the command
line (``cli.options.add_test_options``) are made from the same declaration.  JAX-free: the
command line reads it before anything heavy loads."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from ..constants import DEFAULT_DIAMETER_MM, DEFAULT_LENGTH_MM, DEFAULT_STRAIN_STEP
from ..constants import DEFAULT_MAX_STRAIN as STRUT_MAX_STRAIN

MODES = {"compression": -1.0, "tension": 1.0}
"""Loading modes and the sign they give the strain rate."""
DEFAULT_MAX_STRAIN = {"compression": 5e-3, "tension": 1e-3}
"""Nominal end strain when none is given: past the compressive peak (about 2e-3 at the paper's
strengths) and well past the tensile one (about 2e-4)."""
CHOICES = {"end": ("free", "bonded"), "platen": ("fixed", "hinged"), "control": ("platen", "opening")}
"""The boundary's named choices (``protocols.lattice.uniaxial``)."""
CREEP_SOLVERS = ("exponential", "diffrax")
"""Creep ODE solvers of the ``ms`` law."""


@dataclass(frozen=True)
class Option:
    """A test field that its command offers as ``--field-name`` (and the spellings in
    ``flag`` before it): ``default`` is both the field's and the option's; ``help`` the
    option's text, ``{default}`` in it replaced by the default; ``choices`` a tuple, or the
    name of a list the command resolves from the registry (``"laws"``, ``"specimens"``,
    ``"lattice_integrators"``), the laws' descriptions appended to the help (as ``{laws}`` in
    it places them); ``kind`` the value's (or each value's) type where the default
    does not say it; ``resolved``: the option's default is None, which the spec resolves;
    ``nargs`` and ``required`` as argparse's."""

    default: object
    help: str
    metavar: str | None = None
    choices: tuple | str | None = None
    kind: type | None = None
    flag: tuple = ()
    resolved: bool = False
    nargs: int | str | None = None
    required: bool = False

    def field(self):
        """The spec's dataclass field of this option (its default, the option in its metadata)."""
        return dataclasses.field(default=self.default, metadata={"option": self})


def _text(*parts: str) -> str:
    return " ".join(parts)


LATTICE = {
    "specimen": Option("prism", "specimen (default: {default})", choices="specimens"),
    "geometry": Option(
        None,
        _text(
            "a Chrono Workbench geometry (the prefix of its PREFIX-data-*.dat files) instead of --specimen;",
            "loaded along z, its bounding box's faces the platens",
        ),
        metavar="PREFIX",
        kind=str,
    ),
    "law": Option("csl-rate", "", choices="laws"),
    "rate": Option(
        -0.2, "nominal strain rate, 1/s; without --mode negative = compression (default: {default})", metavar="PER_S"
    ),
    "max_strain": Option(
        DEFAULT_MAX_STRAIN["compression"],
        _text(
            "nominal end strain (default: 5e-3 compression, 1e-3 tension); with --control opening the run",
            "lasts X / rate and the opening across the notches reaches about X x height",
        ),
        metavar="X",
        resolved=True,
    ),
    "integrator": Option(
        "explicit",
        _text(
            "explicit (inertia) | quasistatic (no inertia, every row an equilibrium: load steps relaxed to",
            "equilibrium, the law at each step's rate, steps cut where the load bends, snap-backs crossed and",
            "recorded; its former second name equilibrium is still accepted) | dynamic-relaxation (damped",
            "pseudo-dynamics, the law at the physical rate; its damping carries part of the post-peak load) |",
            "stepped-relaxation (load-stepped relaxation with a fixed grid and a looser acceptance) | newton (no",
            "inertia, Newton per load step; fails where the descending branch snaps back) (default: {default})",
        ),
        choices="lattice_integrators",
    ),
    "seed": Option(0, "placement seed (default: {default})"),
    "end": Option("free", "end conditions (default: {default})", choices=CHOICES["end"]),
    "platen": Option(
        "fixed",
        _text(
            "driven platen: fixed (translates only) | hinged (also free to rotate about the thickness axis,",
            "the paper's notched test) (default: {default})",
        ),
        choices=CHOICES["platen"],
    ),
    "record_every": Option(None, "explicit steps per recorded row (default: about 400 rows over the run)", kind=int),
    "steps": Option(None, "quasistatic, stepped-relaxation, newton: load steps (default: 200)", kind=int),
    "rtol": Option(
        None,
        _text(
            "quasistatic, stepped-relaxation, newton: equilibrium when max |residual| <= RTOL x max |reaction|",
            "(default: quasistatic, stepped-relaxation 1e-5; newton 1e-6, use 1e-5 for the rate-dependent laws,",
            "whose residual stalls near 1.3e-6 once struts soften)",
        ),
        kind=float,
    ),
    "periods": Option(None, "dynamic-relaxation: drive time in loading-mode periods (default: 50)", kind=float),
    "ramp_fraction": Option(
        0.1, "fraction of the run over which the end velocity starts smoothly (default: {default})"
    ),
    "stop_fraction": Option(
        None,
        "stop on the descending branch when |sigma_A| < F x peak (e.g. 0.5); default: run to --max-strain",
        metavar="F",
        kind=float,
        flag=("--stop-post-peak",),
    ),
    "particles_scale": Option(
        1.0,
        _text(
            "scale the specimen (and gauge) dimensions by X^(1/3): about X times the particles",
            "(default: 1, the paper's specimen)",
        ),
        metavar="X",
    ),
    "snapshots": Option(10, "VTK snapshots over the run (default: {default})"),
    "control": Option(
        "platen",
        _text(
            "what grows at the rate: platen (the driven platen's displacement) | opening (notched only: the",
            "opening across the notches over the gauge grows at rate x height, as a laboratory test keeps the",
            "post-peak stable; quasistatic, stepped-relaxation, newton) (default: {default})",
        ),
        choices=CHOICES["control"],
    ),
}
"""``LatticeTest``'s fields that ``lattice run`` offers (``--refine`` and ``--params`` are every
command's; ``jump`` and ``differentiate`` are Python's and a spec file's)."""

CREEP = {
    "law": Option("ms", "creep law (default: {default}): ", choices="laws"),
    "solver": Option("exponential", "ms creep solver (default: {default})", choices=CREEP_SOLVERS),
    "age_days": Option(28.0, "age at loading, days (default: {default})", metavar="T0"),
    "stress_MPa": Option(
        2.0, "held normal stress, MPa; negative = compression (default: {default}, elastic range)", metavar="S"
    ),
    "duration_days": Option(1e4, "days after loading (default: 1e4)", metavar="D"),
    "per_decade": Option(20, "steps per decade of time (default: {default})"),
    "l_a": Option(6.0, "aggregate length l_a, mm (default: {default})", metavar="MM"),
    "l_c": Option(4.0, "mortar length l_c, mm (default: {default})", metavar="MM"),
}
"""``CreepTest``'s fields that ``creep`` offers."""

DIRECTION_HELP = (
    "loading direction: tension, shear, tension-shear, compression-shear, compression, or the "
    "coupling angle omega in DEGREES from -90 (compression) through 0 (shear) to 90 (tension); "
    "tan(omega) = eps_N / (sqrt(alpha) eps_T)"
)

STRUT_GEOMETRY = {
    "strut_length": Option(DEFAULT_LENGTH_MM, "centre distance l, mm (default: {default})", metavar="MM"),
    "diameters": Option(
        (DEFAULT_DIAMETER_MM, DEFAULT_DIAMETER_MM),
        f"particle diameters, mm (default: {DEFAULT_DIAMETER_MM:g} {DEFAULT_DIAMETER_MM:g}); l must exceed (D1+D2)/2",
        metavar=("D1", "D2"),
        kind=float,
        nargs=2,
    ),
}
"""The strut's geometry, which ``strut`` and ``compare`` share."""

STRUT = {
    "law": Option("csl-rate", "", choices="laws", required=True),
    "solver": Option("exponential", "creep ODE solver of the ms law (default: {default})", choices=CREEP_SOLVERS),
    "direction": Option(None, DIRECTION_HELP + " (required unless --history)", kind=str),
    "rate": Option(
        (),
        "effective strain rate(s), 1/s; several give one run each (required unless --history)",
        metavar="PER_S",
        kind=float,
        nargs="+",
        resolved=True,
    ),
    "history": Option(
        None,
        _text(
            "CSV with time_s and, per component X in N, M, L, either strain_X (strain-controlled)",
            "or stress_X_MPa (stress-controlled); the first row must be zero",
        ),
        metavar="FILE",
        kind=str,
    ),
    "steps_per_segment": Option(100, "steps between consecutive rows of --history (default: {default})"),
    "control": Option(
        "strain,strain,strain",
        _text(
            "with --direction: 'strain' or 'stress' per component N,M,L; stress-controlled",
            "components are held at zero stress, e.g. strain,stress,stress = tension with free",
            "shear (default: {default})",
        ),
        metavar="N,M,L",
    ),
    "max_strain": Option(STRUT_MAX_STRAIN, "end effective strain, - (default: {default})", metavar="X"),
    "strain_step": Option(DEFAULT_STRAIN_STEP, "effective strain per step, - (default: {default})", metavar="X"),
    **STRUT_GEOMETRY,
}
"""``StrutTest``'s fields that ``strut`` offers (``--refine`` and ``--params`` are every command's)."""

COMPARE = {
    "laws": Option("csl-rate,maxwell,ms", "comma-separated law names (default: {default}); {laws}"),
    "direction": Option("compression", DIRECTION_HELP + " (default: {default})"),
    "rate": Option(3.3e-5, "effective strain rate, 1/s (default: 3.3e-5, Dilger's slowest)", metavar="PER_S"),
    "max_strain": Option(2e-3, "end effective strain (default: 2e-3)", metavar="X"),
    "strain_step": Option(1e-5, "effective strain per step (default: 1e-5)", metavar="X"),
    "solver": Option("exponential", "ms creep solver (default: {default})", choices=CREEP_SOLVERS),
    **STRUT_GEOMETRY,
}
"""``CompareTest``'s fields that ``compare`` offers."""


LATTICE_FIELDS = (*LATTICE, "jump", "differentiate", "refine")
"""A lattice test's fields (``spec.lattice.LatticeTest``, but its parameter set): the options
above, the rate jump, the differentiated parameters and ``--refine``."""
