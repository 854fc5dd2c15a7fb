"""The command line's checks of its options: every value against its valid range, before any
work and without any heavy import (no JAX), so that a bad option fails in well under a second
with one line naming the option as typed, its value and the range.

What needs the parameter set or the geometry (a strut step against the elastic limit, a
strut longer than its snap-back length) is checked by the jobs once those are built, still
before the run starts.
"""

from __future__ import annotations

import math
import os
import re
from pathlib import Path

from .constants import (
    CREEP_FIRST_HELD_DAYS,
    DIRECTIONS,
    MAX_FIT_ITERATIONS,
    MAX_LOAD_STEPS,
    MAX_PER_DECADE,
    MAX_RATE_PER_S,
    MAX_REFINE,
    MAX_SEED,
    MAX_SNAPSHOTS,
    MAX_STRAIN,
    MAX_STRUT_STEPS,
    MAX_STUDY_RUNS,
    MAX_WORKERS,
    REFINE_WHY,
    SEED_WHY,
    SPEC_KINDS,
    WORKERS_WHY,
)

LOAD_STEPPERS = ("quasistatic", "stepped-relaxation", "newton")
INTEGRATOR_OPTIONS = {
    "--steps": ("steps", LOAD_STEPPERS),
    "--rtol": ("rtol", LOAD_STEPPERS),
    "--periods": ("periods", ("dynamic-relaxation",)),
    "--record-every": ("record_every", ("explicit", "dynamic-relaxation")),
}
"""The ``lattice run`` options that set some built-in integrators only: option -> (the
integrators' field, the integrators that have it). Given to another built-in integrator, one is
refused here, before JAX loads; a plugin integrator's are checked by ``lattice_run`` against its
fields (a test checks this table against the built-ins' fields)."""


def geometry_options(args) -> None:
    """A Workbench geometry (``--geometry PREFIX``, ``lattice import PREFIX``) is the lattice: the
    options that make one do not apply to it; its files are checked when read."""
    prefix = args.prefix if args.lattice_command == "import" else getattr(args, "geometry", None)
    if prefix is None:
        return
    if not prefix or prefix.endswith(("/", "\\")):
        raise ValueError(
            f"{'PREFIX' if args.lattice_command == 'import' else '--geometry'} = {prefix!r} must be "
            "a path prefix such as DIR/NAME (of DIR/NAME-data-nodes.dat, ...)"
        )
    out = getattr(args, "out", None)
    if out and Path(prefix).parent.resolve() == Path(out).resolve():
        # --overwrite would clear the geometry before it is read
        raise ValueError(f"--out {out} is the folder of the geometry {prefix}: give another folder for the results")
    if args.lattice_command == "import":
        return
    given = [
        f"{name} {value}"
        for name, value, default in (
            ("--specimen", args.specimen, "prism"),
            ("--seed", args.seed, 0),
            ("--particles-scale", getattr(args, "particles_scale", 1.0), 1.0),
            ("--control", getattr(args, "control", "platen"), "platen"),
        )
        if value != default
    ]
    if given:
        verb = "does" if len(given) == 1 else "do"
        raise ValueError(f"--geometry {prefix} is the lattice: {', '.join(given)} {verb} not apply to it")


def integrator_options(args, opt=None) -> None:
    """Refuse a ``lattice run`` option that the chosen built-in integrator has no setting for,
    and an integrator option's value out of its range (``opt`` names them: the options, or a
    spec's fields)."""
    from . import registry

    opt = opt or option_name
    known = {name for _, owners in INTEGRATOR_OPTIONS.values() for name in owners} | {"explicit"}
    name = registry.integrators.canonical(args.integrator) if isinstance(args.integrator, str) else None
    for dest, owners in INTEGRATOR_OPTIONS.values():
        if name in known and getattr(args, dest) is not None and name not in owners:
            takes = [opt(d) for d, own in INTEGRATOR_OPTIONS.values() if name in own]
            raise ValueError(
                f"{opt(dest)} is not a setting of {opt('integrator')} {name!r} (it sets "
                f"{', '.join(owners)}); {name!r} takes {', '.join(takes)}"
            )
    if args.record_every is not None:
        count(opt("record_every"), args.record_every)
    if args.periods is not None:
        number(opt("periods"), args.periods, 0.0, lo_open=True)
    if args.steps is not None:
        refine = max(getattr(args, "refine", 1), 1) if isinstance(getattr(args, "refine", 1), int) else 1
        if isinstance(args.steps, int) and args.steps * refine > MAX_LOAD_STEPS:
            raise ValueError(
                f"{opt('steps')} = {args.steps} with {opt('refine')} {refine} is {args.steps * refine:,} load steps, "
                f"more than {MAX_LOAD_STEPS:,} (a bound on the run's size)"
            )
        count(opt("steps"), args.steps)
    if args.rtol is not None:
        # below 1e-12 the residual's own round-off (float64 sums over thousands of struts)
        # is of its order: such a tolerance is never met, the run only iterates
        number(opt("rtol"), args.rtol, 1e-12, 1.0, hi_open=True)


def lattice_test(args, opt=None) -> None:
    """The options of one lattice run (the ``lattice run`` command's, a ``LatticeTest``'s
    fields; ``opt`` names them)."""
    opt = opt or option_name
    seed(opt("seed"), args.seed)
    rate(opt("rate"), args.rate, signed=True)  # with --mode a magnitude, its sign ignored
    if args.max_strain is not None:
        number(opt("max_strain"), args.max_strain, 0.0, MAX_STRAIN, lo_open=True)
    number(opt("particles_scale"), args.particles_scale, 1e-3, 1e3)
    number(opt("ramp_fraction"), args.ramp_fraction, 0.0, 1.0)
    if args.stop_fraction is not None:
        number(opt("stop_fraction"), args.stop_fraction, 0.0, 1.0, lo_open=True, hi_open=True)
    integrator_options(args, opt)
    count(opt("snapshots"), args.snapshots, 0, maximum=MAX_SNAPSHOTS)
    if args.control == "opening":
        if args.specimen != "notched":
            raise ValueError(
                f"{opt('control')} opening needs {opt('specimen')} notched (the opening across its notches), not "
                f"{args.specimen!r}"
            )
        if args.integrator in ("explicit", "dynamic-relaxation"):
            raise ValueError(
                f"{opt('control')} opening needs a load-stepping integrator (quasistatic, stepped-relaxation, "
                f"newton), not {args.integrator!r}: a dynamic run drives its platen at a set velocity"
            )


def shipped_sets() -> tuple[str, ...]:
    """The names of the parameter sets in materials/data, found without importing materials (JAX)."""
    import importlib.util

    spec = importlib.util.find_spec("materials")
    folder = Path(spec.origin).parent / "data"
    return tuple(sorted(p.stem for p in folder.glob("*.toml")))


def _fmt(v) -> str:
    return f"{v:g}" if isinstance(v, float) else repr(v)


def number(option: str, value, lo=-math.inf, hi=math.inf, *, lo_open=False, hi_open=False, unit: str = ""):
    """``ValueError`` unless ``value`` is finite and within the bounds."""
    is_number = isinstance(value, (int, float)) and not isinstance(value, bool)
    ok = is_number and math.isfinite(value)
    ok = ok and (value > lo if lo_open else value >= lo) and (value < hi if hi_open else value <= hi)
    if not ok:
        left, right = ("(" if lo_open else "["), (")" if hi_open else "]")
        bounds = f"{left}{_fmt(lo)}, {_fmt(hi)}{right}".replace("inf]", "inf)").replace("[-inf", "(-inf")
        what = "lie in" if is_number else "be a number in"  # '0.001' (a string) or True would read as in range
        raise ValueError(f"{option} = {_fmt(value)} must {what} {bounds}{(' ' + unit) if unit else ''}")


def count(option: str, value, minimum: int = 1, maximum: int | None = None, why: str = "a bound on the run's size"):
    """An integer option in [minimum, maximum]; ``maximum`` bounds what the run would hold
    (steps, rows, files, processes) before it starts, ``why`` says so in its message."""
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        within = f">= {minimum}" if maximum is None else f"in [{minimum}, {maximum}]"
        raise ValueError(f"{option} = {value!r} must be an integer {within}")
    if maximum is not None and value > maximum:
        raise ValueError(f"{option} = {value} must be at most {maximum:,} ({why})")


def seed(option: str, value) -> None:
    """A placement seed: an integer in [0, ``MAX_SEED``]."""
    count(option, value, 0, MAX_SEED, why=SEED_WHY)


def rate(option: str, value, *, signed: bool):
    """A strain rate, 1/s: finite, non-zero, |rate| <= MAX_RATE_PER_S; positive unless ``signed``."""
    if signed:
        ok = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
        if not (ok and value != 0 and abs(value) <= MAX_RATE_PER_S):
            raise ValueError(
                f"{option} = {_fmt(value)} must be a non-zero number with |rate| <= {MAX_RATE_PER_S:g} 1/s "
                "(negative = compression)"
            )
    else:
        number(option, value, 0.0, MAX_RATE_PER_S, lo_open=True, unit="1/s (the direction sets the sign)")


def overrides(items) -> dict:
    """``["csl.sigma_t=5", ...]`` as ``{"csl.sigma_t": 5.0}``; a clear error otherwise."""
    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        try:
            number = float(value)
        except ValueError:
            number = None
        if not sep or not key or number is None:
            raise ValueError(f"--set {item!r} must be KEY=NUMBER, e.g. csl.long_strut_margin=0.99")
        if key.strip() in out:  # which one was meant: the command line cannot say
            raise ValueError(f"--set {item!r}: {key.strip()} is set twice; give each parameter once")
        out[key.strip()] = number
    return out


def _not_a_file(value) -> str:
    """Why ``value`` is not a file the user can give."""
    p = Path(value)
    if p.is_dir():
        return "is a folder, not a file"
    try:
        exists = p.exists()
    except OSError:  # a loop of links
        exists = False
    return "is not a regular file (a device, a pipe or a socket)" if exists else "no such file"


def existing_file(option: str, value):
    """The file exists and is a file (its encoding is checked where it is read,
    ``materials.files.read_text``)."""
    if value is not None and not Path(value).is_file():
        raise ValueError(f"{option} = {str(value)!r}: {_not_a_file(value)}")
    if value is not None and str(value).endswith(("/", os.sep)):  # pathlib drops the slash
        raise ValueError(f"{option} = {str(value)!r} ends with '/', but it is a file, not a folder")


def spec_document(text: str, where: str = "spec") -> dict:
    """A spec file's TOML ``text`` read into its tables, ``[test]`` of a kind in ``SPEC_KINDS``
    and ``[parameters]`` (``ValueError`` starting with ``where``, which names the file).  The
    fields' values are the spec class's to check (``spec.files.spec_from_text``)."""
    import tomllib

    try:  # materials.files.parse_toml's reading, here without its package's JAX
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ValueError(f"{where} is not valid TOML: {err}") from None
    except RecursionError:
        raise ValueError(f"{where} nests arrays or tables too deeply to be read") from None
    unknown = sorted(set(doc) - {"test", "parameters"})
    if unknown or "test" not in doc or "parameters" not in doc:
        raise ValueError(f"{where} must hold the tables [test] and [parameters] only (found {sorted(doc)})")
    for name in ("test", "parameters"):
        if not isinstance(doc[name], dict):
            raise ValueError(f"{where}: {name} = {doc[name]!r} must be the table [{name}]")
    for name, table in doc["parameters"].items():
        if name not in ("source", "E_c_source") and not isinstance(table, dict):
            raise ValueError(f"{where}: [parameters] {name} = {table!r} must be the table [parameters.{name}]")
    kind = doc["test"].get("kind")
    if kind is None:
        raise ValueError(f"{where}: [test] has no kind; give kind = one of {sorted(SPEC_KINDS)}")
    if kind not in SPEC_KINDS:
        raise ValueError(f"{where}: [test] kind = {kind!r} must be one of {sorted(SPEC_KINDS)}")
    return doc


def lattice_spec_fields(doc: dict, where: str) -> None:
    """A lattice spec's ``[test]`` fields through ``lattice_test``, the checks its class makes
    of them (``spec.lattice.LatticeTest``), and its specimen, integrator and law against the
    registered names, here before JAX loads; the fields left out take the class's defaults.
    Other kinds are the spec class's to check."""
    from types import SimpleNamespace

    from . import registry
    from .spec.options import LATTICE, LATTICE_FIELDS

    test = doc["test"]
    if test.get("kind") != "lattice":
        return
    extra = sorted(set(test) - {"kind", *LATTICE_FIELDS})
    if extra:  # before the checks below, which would read a misspelt field's default
        raise ValueError(
            f"{where}: [test] has unknown field(s) {extra}; the lattice test's fields: {sorted(LATTICE_FIELDS)}"
        )
    for name in ("specimen", "integrator", "law", "control", "platen", "end"):
        if not isinstance(test.get(name, ""), str):  # the class's words, before the names are read
            raise ValueError(f"{where}: {name} = {test[name]!r} must be a name (a string)")
    fields = {name: opt.default for name, opt in LATTICE.items()} | {"refine": 1}
    fields |= {k: v for k, v in test.items() if k != "kind"}
    try:
        registry.specimens.check(fields["specimen"], "specimen")  # by the entry points' names, nothing imported
        registry.laws.check(fields["law"], "law")
        integrator, offered = (
            registry.integrators.canonical(fields["integrator"]),
            registry.offered_lattice_integrators(),
        )
        if integrator not in offered:
            what = "an integrator of a lattice" if integrator in registry.integrators.names() else "registered"
            raise ValueError(f"integrator = {integrator!r} is not {what}; choose one of {offered}")
        lattice_test(SimpleNamespace(**fields), opt=str)
        count("refine", fields["refine"], maximum=MAX_REFINE, why=REFINE_WHY)
    except ValueError as err:
        raise ValueError(f"{where}: {err}") from None


OPTION_NAMES = {"overrides": "--set", "stop_fraction": "--stop-post-peak"}
"""The arguments whose first option is not named after them."""


def option_name(field: str) -> str:
    """The command-line option of an argument: ``max_strain`` -> ``--max-strain``."""
    return OPTION_NAMES.get(field, "--" + field.replace("_", "-"))


def direction(value: str, opt=option_name):
    if value in DIRECTIONS:
        return
    try:
        degrees = float(value)
    except (TypeError, ValueError):
        raise ValueError(
            f"{opt('direction')} = {value!r} must be one of {sorted(DIRECTIONS)} or degrees in [-90, 90]"
        ) from None
    number(opt("direction"), degrees, -90.0, 90.0, unit="degrees")


def strut_path(args, opt=option_name):
    """The end strain and strain step of a strut run (``args.max_strain``, ``args.strain_step``;
    ``opt`` names them: the options, or a spec's fields)."""
    top, step = opt("max_strain"), opt("strain_step")
    number(top, args.max_strain, 0.0, MAX_STRAIN, lo_open=True)
    number(step, args.strain_step, 0.0, math.inf, lo_open=True)
    if args.strain_step > args.max_strain:
        raise ValueError(
            f"{step} = {args.strain_step:g} is larger than the run ({top} = "
            f"{args.max_strain:g}): the path would be one step"
        )
    refine = getattr(args, "refine", 1)
    steps = args.max_strain / args.strain_step * refine
    if steps > MAX_STRUT_STEPS:
        refined = f" with {opt('refine')}" if refine > 1 else ""
        raise ValueError(
            f"{step} = {args.strain_step:g} makes {steps:.3g} steps to {top} = {args.max_strain:g}"
            f"{refined}, more than {MAX_STRUT_STEPS:.3g} "
            f"(a row each): at least {args.max_strain * refine / MAX_STRUT_STEPS:.3g}"
        )


def strut_geometry(args, opt=option_name):
    d1, d2 = args.diameters
    number(f"{opt('diameters')} D1", d1, 0.0, lo_open=True, unit="mm")
    number(f"{opt('diameters')} D2", d2, 0.0, lo_open=True, unit="mm")
    number(
        opt("strut_length"),
        args.strut_length,
        0.5 * (d1 + d2),
        lo_open=True,
        unit=f"mm (longer than (D1 + D2)/2 = {0.5 * (d1 + d2):g} mm, or the particles overlap)",
    )


def control(text: str, opt=option_name):
    parts = tuple(c.strip() for c in str(text).split(","))
    if len(parts) != 3 or any(c not in ("strain", "stress") for c in parts):
        raise ValueError(
            f"{opt('control')} = {text!r} must be three of strain|stress for N,M,L, e.g. strain,stress,stress"
        )
    if all(c == "stress" for c in parts):
        raise ValueError(
            f"{opt('control')} = {text!r}: with every component stress-controlled (held at zero) nothing "
            "drives the strut; control at least one by strain"
        )


def strut_test(args, opt=option_name) -> None:
    """The options of one strut test (the ``strut`` command's, a ``StrutTest``'s fields)."""
    strut_geometry(args, opt)
    count(opt("steps_per_segment"), args.steps_per_segment)
    if args.history:
        existing_file(opt("history"), args.history)
        if args.direction or args.rate:
            raise ValueError(
                f"{opt('history')}: give either {opt('history')} or {opt('direction')}/{opt('rate')}, not both"
            )
        return
    if args.direction is None or not args.rate:
        raise ValueError(f"{opt('direction')} and {opt('rate')} are required unless {opt('history')} is given")
    direction(args.direction, opt)
    for r in args.rate:
        rate(opt("rate"), r, signed=False)
    strut_path(args, opt)
    control(args.control, opt)


def law_list(laws, opt=option_name) -> tuple[str, ...]:
    """``laws`` (comma-separated, or a sequence of names) as a tuple of names, each once."""
    given = laws
    if not isinstance(laws, (str, list, tuple)):
        raise ValueError(f"{opt('laws')} = {given!r} must be law names (comma-separated, or a list)")
    names = [n.strip() for n in laws.split(",")] if isinstance(laws, str) else list(laws)
    odd = [n for n in names if not isinstance(n, str)]
    if odd:
        raise ValueError(f"{opt('laws')} = {given!r}: {odd[0]!r} is not a law name (a string)")
    names = [n for n in names if n]
    if not names:
        raise ValueError(f"{opt('laws')} = {given!r} names no law; give comma-separated names, e.g. csl-rate,maxwell")
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:  # two identical curves and summary rows that no reader can tell apart
        raise ValueError(f"{opt('laws')} = {given!r} names {', '.join(twice)} more than once; name each law once")
    return tuple(names)


MAX_SEEDS = 64
"""Lattices a seed ensemble may have (each evaluation runs every one)."""


def seeds(option: str, value) -> tuple[int, ...]:
    """A seed ensemble: ``value`` (comma-separated, or a sequence) as a tuple of distinct
    integers >= 0, at least one and at most ``MAX_SEEDS``."""
    given = value
    if isinstance(value, str):
        parts = [p.strip() for p in value.split(",")]
        if not any(parts):
            parts = []  # names no seed: said below
        # "0,,1" and "-0,1" are typos, not 0,1
        if not all(re.fullmatch(r"[0-9]+", p, re.ASCII) for p in parts):
            raise ValueError(f"{option} = {given!r} must be comma-separated integers >= 0, e.g. 0,1,2,3")
        value = [int(p) for p in parts]
    if not isinstance(value, (list, tuple)) or any(isinstance(v, bool) or not isinstance(v, int) for v in value):
        raise ValueError(f"{option} = {given!r} must be a list of integers >= 0, e.g. [0, 1, 2, 3]")
    if not value:
        raise ValueError(f"{option} = {given!r} names no seed; give at least one, e.g. 0,1,2,3")
    if any(not 0 <= v <= MAX_SEED for v in value):
        raise ValueError(f"{option} = {given!r}: a seed must be an integer in [0, {MAX_SEED}] ({SEED_WHY})")
    if len(set(value)) != len(value):
        twice = sorted({v for v in value if value.count(v) > 1})
        raise ValueError(f"{option} = {given!r} repeats seed {twice[0]}: each lattice once (a repeat is no new sample)")
    if len(value) > MAX_SEEDS:
        raise ValueError(f"{option} = {given!r} has {len(value)} seeds, more than {MAX_SEEDS}")
    return tuple(value)


def compare_test(args, opt=option_name) -> None:
    """The options of a comparison (the ``compare`` command's, a ``CompareTest``'s fields)."""
    law_list(args.laws, opt)
    strut_geometry(args, opt)
    direction(args.direction, opt)
    rate(opt("rate"), args.rate, signed=False)
    strut_path(args, opt)


def check(args) -> None:
    """Every option of the parsed command against its range (``ValueError``)."""
    cmd = args.command
    if hasattr(args, "refine"):
        count("--refine", args.refine, maximum=MAX_REFINE, why=REFINE_WHY)
        if getattr(args, "convergence", False) and 2 * args.refine > MAX_REFINE:
            raise ValueError(
                f"--refine = {args.refine} with --convergence runs at {2 * args.refine}: it must be at most "
                f"{MAX_REFINE // 2:,} ({REFINE_WHY})"
            )
    if hasattr(args, "overrides"):
        overrides(args.overrides)
    if hasattr(args, "params") and args.params is not None and args.params not in shipped_sets():
        if not Path(args.params).is_file():
            raise ValueError(
                f"--params = {args.params!r}: {_not_a_file(args.params)}, and not a shipped set {list(shipped_sets())}"
            )
    if cmd == "run":
        existing_file("SPEC", args.spec)
        where = f"SPEC = {str(args.spec)!r}"
        try:
            text = Path(args.spec).read_text(encoding="utf-8-sig")
        except UnicodeDecodeError as err:  # as materials.files.read_text says it, here before JAX
            raise ValueError(
                f"{where} is not UTF-8 text (byte {err.start}: {err.reason}); save the test spec as UTF-8"
            ) from None
        except OSError:
            text = None  # the spec's reader says why, in the words of every file the bench reads
        if text is not None:
            lattice_spec_fields(spec_document(text, where), where)
        if Path(args.spec).resolve().parent == Path(args.out).resolve():
            # --overwrite would clear the spec before it is read, and the run writes its own spec.toml
            raise ValueError(f"--out {args.out} is the folder of SPEC {args.spec}: give another folder for the run")
    elif cmd == "strut":
        strut_test(args)
    elif cmd == "compare":
        compare_test(args)
    elif cmd == "creep":
        if not (math.isfinite(args.stress_MPa) and args.stress_MPa != 0):
            raise ValueError(
                f"--stress-MPa = {_fmt(args.stress_MPa)} must be finite and non-zero (negative = compression)"
            )
        number("--age-days", args.age_days, 0.0, lo_open=True, unit="days")
        # held beyond its first recorded time
        number("--duration-days", args.duration_days, CREEP_FIRST_HELD_DAYS, 1e6, lo_open=True, unit="days")
        count("--per-decade", args.per_decade, maximum=MAX_PER_DECADE)
        number("--l-a", args.l_a, 0.0, lo_open=True, unit="mm")
        number("--l-c", args.l_c, 0.0, lo_open=True, unit="mm")
    elif cmd == "lattice":
        geometry_options(args)
        if args.lattice_command == "import":
            existing_file("--mix", args.mix)
        elif args.lattice_command in ("build", "elastic", "export"):
            seed("--seed", args.seed)
            existing_file("--mix", args.mix)
            if args.lattice_command == "elastic" and args.alpha is not None:
                number("--alpha", args.alpha, 0.0, 1.0, lo_open=True)
            if args.lattice_command == "export":
                number("--particles-scale", args.particles_scale, 1e-3, 1e3)
                if args.name is not None and (args.name in ("", ".", "..") or Path(args.name).name != args.name):
                    raise ValueError(f"--name = {args.name!r} must be a file name prefix, without a folder")
        else:
            lattice_test(args)
    elif cmd == "calibrate":
        existing_file("--targets", args.targets)
        number("--particles-scale", args.particles_scale, 1e-3, 1e3)
        if args.seed is not None:
            seed("--seed", args.seed)
        if args.seeds is not None:
            seeds("--seeds", args.seeds)
            if args.seed is not None:
                raise ValueError(f"--seed {args.seed} and --seeds {args.seeds}: give one (--seeds is the ensemble)")
        count("--max-iter", args.max_iter, maximum=MAX_FIT_ITERATIONS)
        if args.workers is not None:
            count("--workers", args.workers, maximum=MAX_WORKERS, why=WORKERS_WHY)
        if args.jacobian != "auto" and args.method != "gradient":
            raise ValueError(f"--jacobian {args.jacobian} applies to --method gradient only, not {args.method!r}")
        from .spec.free import check_free_syntax

        try:  # the names' syntax here; which ones the laws declare once they are loaded (calibrate)
            check_free_syntax(args.free)
        except ValueError as err:
            text = str(err)
            raise ValueError(f"--free {text[7:]}" if text.startswith("free = ") else f"--free: {text}") from None
    elif cmd == "study":
        count("--workers", args.workers, maximum=MAX_WORKERS, why=WORKERS_WHY)
        if args.study_command == "dif":
            if args.params is not None and args.overrides:
                raise ValueError("--params and --set: give one (a study's cache key is the set or the overrides)")
            count("--rates", args.rates, 2, maximum=MAX_STUDY_RUNS)
            count("--seeds", args.seeds, maximum=MAX_STUDY_RUNS // args.rates)
        elif args.study_command == "creep":
            number("--stress-fraction", args.stress_fraction, 0.0, 1.0, lo_open=True, hi_open=True)
            number("--duration-days", args.duration_days, 0.0, 1e6, lo_open=True, unit="days")
            number("--age-days", args.age_days, 0.0, lo_open=True, unit="days")
            count("--per-decade", args.per_decade, maximum=MAX_PER_DECADE)
            seed("--seed", args.seed)
        from .scheduler import check_scheduler  # Dask loads only where something answers

        if args.scheduler is not None and args.workers != 1:  # the scheduler's own workers run the study
            raise ValueError(
                f"--workers {args.workers} starts a local cluster's workers; with --scheduler the scheduler's "
                "own workers run the study: give one of them"
            )
        check_scheduler(args.scheduler)  # at once, not after the first runs
