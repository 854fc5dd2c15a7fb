"""Bad input, as a user would type it: every case exits with its code (2 bad input, 3 the
physics refuses), prints one line on stderr that names the option, leaves no file behind and
shows no traceback.  In process, through ``cslbench.cli.main``."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

from cslbench.cli import main

ROOT = Path(__file__).resolve().parents[2]

S = ["strut", "--law", "csl", "--direction", "tension", "--rate", "1e-3"]
C = ["compare", "--laws", "csl,elastic"]
K = ["creep", "--law", "maxwell"]
R = ["lattice", "run", "--specimen", "prism", "--mode", "tension", "--rate", "1e-3", "--integrator", "newton"]
D = ["study", "dif", "--mode", "tension"]
CR = ["study", "creep"]
CAL = ["calibrate", "--targets", str(Path(__file__).resolve().parent / "targets_strength.toml")]

# (argv without --out, expected exit code, text the one-line message must contain)
CASES = [
    # strut
    (["strut", "--law", "csl", "--direction", "tension", "--rate", "abc"], 2, "--rate"),
    (["strut", "--law", "csl", "--direction", "tension", "--rate", "0"], 2, "--rate"),
    (["strut", "--law", "csl", "--direction", "tension", "--rate", "-1e-3"], 2, "--rate"),
    (["strut", "--law", "csl", "--direction", "tension", "--rate", "1e300"], 2, "--rate"),
    (["strut", "--law", "csl", "--direction", "tension", "--rate", "nan"], 2, "--rate"),
    (["strut", "--law", "csl", "--direction", "tension", "--rate", "inf"], 2, "--rate"),
    ([*S, "--max-strain", "0"], 2, "--max-strain"),
    ([*S, "--max-strain", "-1e-3"], 2, "--max-strain"),
    ([*S, "--max-strain", "1e3"], 2, "--max-strain"),
    ([*S, "--strain-step", "0"], 2, "--strain-step"),
    ([*S, "--strain-step", "-1e-6"], 2, "--strain-step"),
    ([*S, "--max-strain", "5e-4", "--strain-step", "1e-2"], 2, "--strain-step"),
    (["strut", "--law", "csl", "--direction", "diagonal", "--rate", "1e-3"], 2, "--direction"),
    (["strut", "--law", "csl", "--direction", "95", "--rate", "1e-3"], 2, "--direction"),
    ([*S, "--control", "stress,stress,stress"], 2, "--control"),
    ([*S, "--control", "strain,foo,strain"], 2, "--control"),
    ([*S, "--control", "strain,strain"], 2, "--control"),
    (["strut", "--law", "nope", "--direction", "tension", "--rate", "1e-3"], 2, "--law"),
    ([*S, "--strut-length", "0"], 2, "--strut-length"),
    ([*S, "--strut-length", "5"], 2, "--strut-length"),
    ([*S, "--diameters", "0", "6"], 2, "--diameters"),
    ([*S, "--diameters", "6"], 2, "--diameters"),
    (["strut", "--law", "csl", "--history", "no_such.csv"], 2, "--history"),
    (["strut", "--law", "csl"], 2, "--direction"),
    ([*S, "--steps-per-segment", "0"], 2, "--steps-per-segment"),
    ([*S, "--params", "no_such.toml"], 2, "--params"),
    ([*S, "--set", "foo"], 2, "--set"),
    ([*S, "--set", "csl.sigma_t=abc"], 2, "--set"),
    ([*S, "--solver", "euler"], 2, "--solver"),
    (["strut", "--direction", "tension", "--rate", "1e-3"], 2, "--law"),
    ([*S, "--refine", "0"], 2, "--refine"),
    ([*S, "--refine", "-2"], 2, "--refine"),
    ([*S, "--refine", "1.5"], 2, "--refine"),
    # compare
    ([*C, "--refine", "0"], 2, "--refine"),
    ([*C, "--laws", ""], 2, "--laws"),
    (["compare", "--laws", "csl,bogus"], 2, "--laws"),
    ([*C, "--rate", "0"], 2, "--rate"),
    ([*C, "--rate", "-5e-2"], 2, "--rate"),
    ([*C, "--max-strain", "-1"], 2, "--max-strain"),
    ([*C, "--strain-step", "0"], 2, "--strain-step"),
    ([*C, "--direction", "up"], 2, "--direction"),
    # creep
    ([*K, "--stress-MPa", "0"], 2, "--stress-MPa"),
    ([*K, "--stress-MPa=-500"], 3, "--stress-MPa"),
    ([*K, "--stress-MPa", "100"], 3, "beyond the strut's tensile strength"),
    ([*K, "--age-days", "0"], 2, "--age-days"),
    ([*K, "--age-days", "-1"], 2, "--age-days"),
    ([*K, "--duration-days", "0"], 2, "--duration-days"),
    ([*K, "--duration-days", "-1e2"], 2, "--duration-days"),
    ([*K, "--per-decade", "0"], 2, "--per-decade"),
    ([*K, "--l-a", "0"], 2, "--l-a"),
    ([*K, "--l-c", "-1"], 2, "--l-c"),
    (["creep", "--law", "bogus"], 2, "--law"),
    # lattice build / elastic
    (["lattice", "build", "--seed", "-1"], 2, "--seed"),
    (["lattice", "build", "--specimen", "cube"], 2, "--specimen"),
    (["lattice", "build", "--mix", "no_such.toml"], 2, "--mix"),
    (["lattice", "elastic", "--alpha", "0"], 2, "--alpha"),
    (["lattice", "elastic", "--alpha", "2"], 2, "--alpha"),
    (["lattice", "elastic", "--seed", "x"], 2, "--seed"),
    # lattice export / import, --geometry
    (["lattice", "export", "--name", "a/b"], 2, "--name"),
    (["lattice", "export", "--particles-scale", "0"], 2, "--particles-scale"),
    (["lattice", "export", "--format", "gmsh"], 2, "--format"),
    (["lattice", "import", "no_such"], 2, "no_such-data-nodes.dat: no such file"),
    (["lattice", "import", "somewhere/"], 2, "PREFIX = 'somewhere/' must be a path prefix"),
    (["lattice", "elastic", "--geometry", "no_such"], 2, "no_such-data-nodes.dat: no such file"),
    ([*R, "--geometry", "g", "--particles-scale", "0.5"], 2, "--particles-scale 0.5 does not apply"),
    # lattice run
    ([*R, "--rate", "0"], 2, "--rate"),
    ([*R, "--rate", "1e300"], 2, "--rate"),
    ([*R, "--max-strain", "0"], 2, "--max-strain"),
    ([*R, "--particles-scale", "0"], 2, "--particles-scale"),
    ([*R, "--particles-scale", "1e6"], 2, "--particles-scale"),
    ([*R, "--ramp-fraction", "2"], 2, "--ramp-fraction"),
    ([*R, "--stop-post-peak", "1.5"], 2, "--stop-post-peak"),
    ([*R, "--stop-post-peak", "-0.5"], 2, "--stop-post-peak"),
    ([*R, "--record-every", "0"], 2, "--record-every"),
    ([*R, "--periods", "0"], 2, "--periods"),
    ([*R, "--steps", "0"], 2, "--steps"),
    ([*R, "--rtol", "0"], 2, "--rtol"),
    ([*R, "--rtol", "1e-20"], 2, "--rtol = 1e-20 must lie in [1e-12, 1)"),
    ([*R, "--snapshots", "-1"], 2, "--snapshots"),
    ([*R, "--seed", "-1"], 2, "--seed"),
    ([*R, "--integrator", "strut-control"], 2, "--integrator"),
    ([*R, "--mode", "shear"], 2, "--mode"),
    ([*R, "--end", "glued"], 2, "--end"),
    # studies
    ([*D, "--rates", "1"], 2, "--rates"),
    ([*D, "--refine", "0"], 2, "--refine"),
    ([*D, "--seeds", "0"], 2, "--seeds"),
    ([*D, "--workers", "0"], 2, "--workers"),
    ([*D, "--workers", "100000"], 2, "--workers = 100000 must be at most 256"),
    ([*D, "--static", "newton"], 2, "--static"),
    ([*CR, "--duration-days", "-1"], 2, "--duration-days"),
    ([*CR, "--stress-fraction", "1.5"], 2, "--stress-fraction"),
    ([*CR, "--per-decade", "0"], 2, "--per-decade"),
    (["study", "notched", "--size", "huge"], 2, "--size"),
    (["study", "paper", "--size", "huge"], 2, "--size"),
    (["study", "paper", "--convergence", "--refine", "501"], 2, "--refine = 501 with --convergence runs at 1002"),
    ([*D, "--params", "cusatis2011-si", "--set", "csl.c1=0"], 2, "--params and --set"),
    (["study", "notched", "--params", "nope"], 2, "--params"),
    ([*R, "--control", "opening"], 2, "--control"),  # a prism has no notches
    (["lattice", "run", "--specimen", "notched", "--integrator", "explicit", "--control", "opening"], 2, "--control"),
    ([*R, "--control", "crack"], 2, "--control"),
    ([*R, "--refine", "0"], 2, "--refine"),
    ([*R, "--refine", "two"], 2, "--refine"),
    ([*R, "--platen", "tilted"], 2, "--platen"),
    # calibrate
    (["calibrate", "--targets", "nope.toml", "--free", "csl.G_s"], 2, "--targets"),
    ([*CAL, "--free", " , "], 2, "--free"),
    ([*CAL, "--free", "csl.G_s", "--max-iter", "0"], 2, "--max-iter"),
    ([*CAL, "--free", "csl.G_s", "--seeds", ","], 2, "--seeds = ',' names no seed"),
    ([*CAL, "--free", "csl.G_s", "--seeds", "0,1,0"], 2, "--seeds = '0,1,0' repeats seed 0"),
    ([*CAL, "--free", "csl.G_s", "--seeds", "0,one"], 2, "--seeds = '0,one' must be comma-separated integers"),
    ([*CAL, "--free", "csl.G_s", "--seeds", "1_0"], 2, "--seeds = '1_0' must be comma-separated integers"),
    ([*CAL, "--free", "csl.G_s", "--seeds", "0,1", "--seed", "3"], 2, "--seed 3 and --seeds 0,1: give one"),
    ([*CAL, "--free", "csl.G_s", "--particles-scale", "0"], 2, "--particles-scale"),
    ([*CAL, "--free", "ms.q1c"], 2, "--free 'ms.q1c' is read by none of the targets' laws"),
    ([*CAL, "--free", "ms.q9"], 2, "the free-able fields of [ms]"),
    ([*CAL, "--free", "csl.G_s", "--method", "newton"], 2, "--method"),
    ([*CAL, "--free", "csl.G_s", "--jacobian", "secant"], 2, "--jacobian"),
    ([*CAL, "--free", "csl.G_s", "--workers", "0"], 2, "--workers = 0 must be an integer in [1, 256]"),
    ([*CAL, "--free", "csl.G_s", "--workers", "300"], 2, "--workers = 300 must be at most 256"),
    (
        [*CAL, "--free", "csl.G_s", "--jacobian", "broyden", "--method", "nelder-mead"],
        2,
        "--jacobian broyden applies to",
    ),
    ([*CAL, "--free", "csl.nope"], 2, "csl.nope"),
    ([*CAL, "--free", "G_s"], 2, "did you mean 'csl.G_s'"),
    ([*CAL, "--free", "csl.G_s", "--params", "nope"], 2, "--params"),
    # files the user gives (BAD_FILES, written into the case's folder): kind, encoding, format
    ([*S, "--params", "latin1.toml"], 2, "--params"),
    ([*S, "--params", "a_folder"], 2, "--params"),
    (["strut", "--law", "csl", "--history", "latin1.toml"], 2, "--history"),
    (["strut", "--law", "csl", "--history", "ragged.csv"], 2, "ragged.csv': Expected 2 fields in line 3, saw 3"),
    (["strut", "--law", "csl", "--history", "a_folder"], 2, "--history"),
    (["calibrate", "--targets", "latin1.toml", "--free", "csl.G_s"], 2, "--targets"),
    (["calibrate", "--targets", "a_folder", "--free", "csl.G_s"], 2, "--targets"),
    (["lattice", "build", "--mix", "latin1.toml"], 2, "--mix"),
    (["run", "/dev/null"], 2, "SPEC = '/dev/null': is not a regular file"),
    # nested deeper than tomllib recurses (it was a RecursionError traceback)
    (["calibrate", "--targets", "deep.toml", "--free", "csl.G_s"], 2, "nests arrays or tables too deeply"),
    ([*S, "--params", "deep.toml"], 2, "--params 'deep.toml' nests arrays or tables too deeply"),
    (["lattice", "build", "--mix", "deep.toml"], 2, "nests arrays or tables too deeply"),
    # sizes bounded before the run: steps, rows
    ([*S, "--strain-step", "1e-12"], 2, "--strain-step"),
    ([*S, "--strain-step", "1e-9", "--refine", "3"], 2, "--strain-step"),
    ([*C, "--strain-step", "1e-12"], 2, "--strain-step"),
    ([*R, "--integrator", "explicit", "--particles-scale", "0.1", "--record-every", "1000000000"], 2, "--record-every"),
    (
        [*R, "--integrator", "explicit", "--particles-scale", "0.1", "--rate", "1e-9"],
        2,
        "--rate 1e-09 1/s up to --max-strain",
    ),
    (
        [*R, "--integrator", "dynamic-relaxation", "--particles-scale", "0.1", "--periods", "1e9"],
        2,
        "--periods 1e+09 (with --refine 1)",
    ),
    # an option of another integrator is refused, not ignored
    (
        [*R, "--integrator", "quasistatic", "--periods", "5"],
        2,
        "--periods is not a setting of --integrator 'quasistatic'",
    ),
    ([*R, "--integrator", "explicit", "--steps", "10"], 2, "'explicit' takes --record-every"),
    ([*R, "--integrator", "explicit", "--rtol", "1e-4"], 2, "--rtol is not a setting"),
    ([*R, "--integrator", "newton", "--record-every", "3"], 2, "'newton' takes --steps, --rtol"),
    ([*R, "--integrator", "quasistatic", "--steps", "100000000"], 2, "--steps"),
    ([*R, "--snapshots", "100000000"], 2, "--snapshots"),
    ([*K, "--per-decade", "100000000"], 2, "--per-decade"),
    (["demo", "--refine", "99999999999999999999"], 2, "--refine = 99999999999999999999 must be at most 1,000"),
    ([*K, "--refine", "1001"], 2, "--refine = 1001 must be at most 1,000 (it multiplies the run's steps)"),
    # an integer option given a non-integer: the range is named, as for an integer out of it
    ([*R, "--refine", "1.5"], 2, "--refine = '1.5' must be an integer in [1, 1000]"),
    ([*R, "--integrator", "quasistatic", "--steps", "x"], 2, "--steps = 'x' must be an integer >= 1"),
    ([*R, "--snapshots", "2.0"], 2, "--snapshots = '2.0' must be an integer in [0, 1000]"),
    ([*R, "--seed", "-1.5"], 2, "--seed = '-1.5' must be an integer in [0, 9223372036854775807]"),
    ([*R, "--integrator", "explicit", "--record-every", "1e3"], 2, "--record-every = '1e3' must be an integer >= 1"),
    (["lattice", "build", "--seed", "x"], 2, "--seed = 'x' must be an integer in [0, 9223372036854775807]"),
    ([*S, "--steps-per-segment", "2.5"], 2, "--steps-per-segment = '2.5' must be an integer >= 1"),
    ([*K, "--per-decade", "x"], 2, "--per-decade = 'x' must be an integer in [1, 10000]"),
    ([*D, "--rates", "2.5"], 2, "--rates = '2.5' must be an integer in [2, 1000]"),
    ([*D, "--seeds", "x"], 2, "--seeds = 'x' must be an integer in [1, 200]"),
    ([*CR, "--seed", "0.5"], 2, "--seed = '0.5' must be an integer in [0, 9223372036854775807]"),
    # int() reads "1_000" and other scripts' digits; an option does not
    ([*R, "--snapshots", "1_0"], 2, "--snapshots = '1_0' must be an integer in [0, 1000]"),
    ([*R, "--snapshots", "\uff11"], 2, "--snapshots = '\uff11' must be an integer in [0, 1000]"),
    ([*D, "--seeds", "1_0"], 2, "--seeds = '1_0' must be an integer in [1, 200]"),
    ([*CAL, "--free", "csl.G_s", "--seeds", "0,,1"], 2, "--seeds = '0,,1' must be comma-separated integers"),
    # a list starting with a minus sign is the option's value, not an option (argparse's reading)
    ([*CAL, "--free", "csl.G_s", "--seeds", "-0,1"], 2, "--seeds = '-0,1' must be comma-separated integers >= 0"),
    ([*CAL, "--free", "csl.G_s", "--seeds", "-1,2"], 2, "--seeds = '-1,2' must be comma-separated integers >= 0"),
    ([*CAL, "--free", "csl.G_s", "--seeds", "-0x1"], 2, "--seeds = '-0x1' must be comma-separated integers >= 0"),
    # a seed is written into spec.toml, whose integers are 64-bit
    ([*R, "--seed", str(2**63)], 2, "--seed = 9223372036854775808 must be at most 9,223,372,036,854,775,807"),
    ([*CAL, "--free", "csl.G_s", "--seeds", f"0,{2**63}"], 2, "a seed must be an integer in [0, 9223372036854775807]"),
    ([*CAL, "--free", "csl.G_s", "--max-iter", "1.5"], 2, "--max-iter = '1.5' must be an integer in [1, 1000]"),
    ([*CAL, "--free", "csl.G_s", "--workers", "two"], 2, "--workers = 'two' must be an integer in [1, 256]"),
    # unknown keys, wrong types
    (["lattice", "build", "--mix", "bool_mix.toml"], 2, "--mix 'bool_mix.toml': cement_content_kg_m3 = True"),
    (["lattice", "build", "--mix", "sieve_key.toml"], 2, "[sieve] has unknown field(s) ['colour']"),
    ([*S, "--set", "csl.sigmaT=4"], 2, "--set 'csl.sigmaT': [csl] has no field 'sigmaT'"),
    ([*S, "--set", "ms.alpha=0.3"], 2, "--set 'ms.alpha': [ms] has no field 'alpha'"),
    ([*S, "--set", "sigmaT=4"], 2, "no field 'sigmaT' in [csl] or [ms]"),
    (["strut", "--law", "csl", "--history", "extra_column.csv"], 2, "unknown column(s) ['foo']"),
    (["strut", "--law", "csl", "--history", "one_row.csv"], 2, "one_row.csv' has 1 row(s)"),
    (["strut", "--law", "csl", "--history", "huge_strain.csv"], 2, "line 3: a strain beyond 1 (100 %)"),
    # numbers as numbers, the cause named
    ([*S, "--strut-length", "1e6"], 2, "l = 1e+06 mm must be < l_t"),
    ([*K, "--l-a", "1e9"], 2, "mm must be < l_t"),
    ([*R, "--particles-scale", "0.02"], 2, "--particles-scale 0.02 is too small"),
    # a mix that cannot be packed at the scale: refused before the first evaluation
    ([*CAL, "--free", "csl.sigma_t", "--particles-scale", "0.05"], 2, "--particles-scale 0.05 is too small"),
    # studies: the parameter set built before any run; their sizes bounded
    (["study", "notched", "--params", "bool_params.toml"], 2, "--params 'bool_params.toml': [csl] mu = True"),
    (["study", "paper", "--params", "bool_params.toml"], 2, "--params 'bool_params.toml'"),
    (["study", "dif", "--mode", "tension", "--set", "csl.zzz=1"], 2, "--set 'csl.zzz': [csl] has no field"),
    (["study", "dif", "--mode", "tension", "--rates", "100000"], 2, "--rates"),
    (["study", "dif", "--mode", "tension", "--rates", "10", "--seeds", "1000"], 2, "--seeds"),
    ([*CAL, "--free", "csl.G_s", "--max-iter", "100000000"], 2, "--max-iter"),
    # a scheduler address of the wrong form, refused before anything connects
    (["study", "notched", "--scheduler", " tcp://127.0.0.1:1"], 2, "must be an address such as tcp://host:8786"),
    (["study", "notched", "--scheduler", ""], 2, "tcp://host:8786, or be left out for a local cluster"),
    (["study", "notched", "--scheduler", "TCP://127.0.0.1:1"], 2, "its protocol must be one of ['tcp', 'tls'"),
    (["study", "notched", "--scheduler", "tcp://127.0.0.1:1/x"], 2, "without a path, query or user"),
    (["study", "notched", "--scheduler", "tcp://me@127.0.0.1:1"], 2, "without a path, query or user"),
    (["study", "notched", "--scheduler", "tcp://127.0.0.1:1", "--workers", "2"], 2, "--workers 2 starts a local"),
    # files named by their option, a file's own fields by theirs
    ([*S, "--params", "extra_table.toml"], 2, "--params 'extra_table.toml' has unknown table(s) ['extra']"),
    (["lattice", "build", "--mix", "unknown_mix.toml"], 2, "--mix 'unknown_mix.toml' has unknown field(s) ['bogus']"),
    (["strut", "--law", "csl", "--history", "twice.csv"], 2, "has the column(s) ['time_s'] more than once"),
    ([*CAL, "--free", ","], 2, "--free ',' names no parameter"),
    (["calibrate", "--targets", "bounds_not_free.toml", "--free", "csl.G_s"], 2, "--targets 'bounds_not_free.toml'"),
    # repeated, contradictory or too short
    ([*C, "--laws", "csl,csl"], 2, "--laws = 'csl,csl' names csl more than once"),
    ([*S, "--set", "csl.mu=0.5", "--set", "csl.mu=0.6"], 2, "csl.mu is set twice"),
    (["strut", "--law", "csl", "--history", "twice.csv/"], 2, "ends with '/', but it is a file"),
    ([*K, "--duration-days", "1e-7"], 2, "--duration-days = 1e-07 must lie in (1e-06"),
    ([*K, "--stress-MPa", "1000"], 3, "run stopped: --stress-MPa 1000 MPa is beyond"),
]

MIX = (Path(__file__).resolve().parents[2] / "cslbench" / "data" / "dilger_mix.toml").read_text()
PAPER = (Path(__file__).resolve().parents[2] / "materials" / "data" / "cusatis2011.toml").read_text()
BAD_FILES = {
    "latin1.toml": "[csl]\nname = 'b\xe9ton'\n".encode("latin-1"),  # not UTF-8
    "ragged.csv": b"time_s,strain_N\n0,0\n1,2,3\n",  # a row with a field too many
    "extra_column.csv": b"time_s,strain_N,strain_M,strain_L,foo\n0,0,0,0,1\n1,1e-4,0,0,2\n",
    "one_row.csv": b"time_s,strain_N,strain_M,strain_L\n0,0,0,0\n",
    "huge_strain.csv": b"time_s,strain_N,strain_M,strain_L\n0,0,0,0\n1,1e300,0,0\n",
    "bool_mix.toml": re.sub(r"cement_content_kg_m3 = [0-9.]+", "cement_content_kg_m3 = true", MIX).encode(),
    "sieve_key.toml": MIX.replace("[sieve]", "[sieve]\ncolour = 1").encode(),
    "unknown_mix.toml": (MIX.replace("[sieve]", "bogus = 1\n[sieve]")).encode(),
    "bool_params.toml": PAPER.replace("mu = ", "mu = true # ", 1).encode(),
    "extra_table.toml": (PAPER + "\n[extra]\nx = 1\n").encode(),
    "twice.csv": b"time_s,strain_N,time_s\n0,0,0\n1,1e-4,1\n",
    "deep.toml": b"x = " + b"[" * 1000 + b"]" * 1000 + b"\n",
    "bounds_not_free.toml": (Path(CAL[2]).read_text() + '\n[bounds]\n"csl.sigma_t" = [1.0, 10.0]\n').encode(),
}


@pytest.mark.parametrize("argv, code, option", CASES, ids=[" ".join(c[0])[:70] for c in CASES])
def test_bad_input(tmp_path, capsys, monkeypatch, argv, code, option):
    monkeypatch.chdir(tmp_path)  # any relative path a case names is tmp_path's
    for name, content in BAD_FILES.items():
        (tmp_path / name).write_bytes(content)
    (tmp_path / "a_folder").mkdir()
    out = tmp_path / "out"
    try:
        rc = main([*argv, "--out", str(out)])
    except SystemExit as exc:  # argparse: a bad choice or type
        rc = exc.code
    err = capsys.readouterr().err
    # the status lines of a job that got as far as building its lattice aside
    lines = [line for line in err.splitlines() if line.strip() and not _is_status(line)]
    assert rc == code, err
    assert len(lines) == 1, err
    assert option in lines[0], lines[0]
    assert "Traceback" not in err and "np.float64" not in err
    assert not out.exists(), sorted(p.name for p in out.rglob("*"))


def test_a_misspelt_integrator_is_offered_the_current_names_only(capsys):
    """The former name ``equilibrium`` is still read (``test_spec``), but a misspelt name is
    offered the integrators a lattice runs, not the alias nor ``strut-control``."""
    with pytest.raises(SystemExit) as exc:
        main([*R, "--integrator", "equilbrium", "--out", "unused"])
    err = capsys.readouterr().err
    assert exc.value.code == 2
    offered = re.search(r"choose from (.*)\)", err).group(1)
    assert "'quasistatic'" in offered and "'newton'" in offered
    assert "equilibrium" not in offered and "strut-control" not in offered, err


@pytest.mark.parametrize(
    "argv, option",
    [
        ([*R, "--integrator", "quasistatic", "--steps", "100000000"], "--steps"),
        ([*R, "--integrator", "quasistatic", "--steps", "5000", "--refine", "1000"], "--steps"),
        ([*R, "--integrator", "newton", "--rtol", "0"], "rtol"),
    ],
)
def test_integrator_settings_are_refused_before_the_lattice_is_built(tmp_path, capsys, argv, option):
    """An integrator's own bounds are checked before the lattice is built (seconds to minutes):
    no status line of a build precedes the one error line."""
    rc = main([*argv, "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert rc == 2 and option in err, err
    assert "building" not in err, err


def _is_status(line: str) -> bool:
    return line.startswith("cslbench: ") and not line.startswith("cslbench: error")


@pytest.mark.parametrize(
    "text, option",
    [
        ('[[target]]\nquantity = "toughness"\nvalue = 1.0\n', "quantity = 'toughness'"),
        ('[[target]]\nquantity = "strength"\nvalue = 22.0\ntolerance = 2.0\n', "tolerance = 2.0"),
    ],
)
def test_bad_targets_file(tmp_path, capsys, text, option):
    targets = tmp_path / "targets.toml"
    targets.write_text(text)
    out = tmp_path / "out"
    rc = main(["calibrate", "--targets", str(targets), "--free", "csl.G_s", "--out", str(out)])
    lines = [line for line in capsys.readouterr().err.splitlines() if line.strip() and "loading JAX" not in line]
    assert rc == 2 and len(lines) == 1 and option in lines[0], lines
    assert not out.exists()


def test_there_are_at_least_sixty_cases():
    assert len(CASES) >= 60


@pytest.mark.parametrize(
    "argv",
    [
        ["lattice", "run", "--rate", "1e300", "--out", "x"],
        # the free names' syntax (spec.free) is checked before the laws load
        ["calibrate", "--targets", "pyproject.toml", "--free", "csl.G_s,csl.G_s", "--out", "x"],
        # a study's scheduler address: Dask and the jobs load only where something answers
        ["study", "dif", "--mode", "tension", "--scheduler", "nonsense", "--out", "x"],
        # a spec file that is not TOML, or of no known kind
        ["run", "pyproject.toml", "--out", "x"],
        ["run", "README.md", "--out", "x"],
    ],
    ids=["lattice-run", "calibrate-free", "scheduler", "spec-kind", "spec-toml"],
)
def test_bad_input_is_refused_before_jax_is_imported(argv):
    """The command line checks its options before any heavy import, so a bad option fails at once."""
    code = f"import sys; from cslbench.cli import main; rc = main({argv!r}); print(rc, 'jax' in sys.modules)"
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert proc.stdout.split() == ["2", "False"], proc.stdout + proc.stderr


def test_negative_rate_in_scientific_notation_is_a_number(tmp_path):
    """`--rate -1e-3` (compression) reaches the lattice run as a number."""
    import argparse

    from cslbench.cli import _parser

    args = _parser().parse_args(["lattice", "run", "--rate", "-1e-3", "--max-strain", "-2E-4", "--out", "x"])
    assert isinstance(args, argparse.Namespace) and args.rate == -1e-3 and args.max_strain == -2e-4


def test_api_type_errors_name_the_argument():
    import cslbench
    import materials
    from cslbench import protocols
    from integrators import StrutControl

    ps = materials.load_parameters()
    law = materials.RateCSL(ps.csl)
    pr = protocols.monotonic("tension", 1e-3, alpha=ps.csl.alpha, max_strain=1e-4)
    with pytest.raises(TypeError, match="specimen"):
        cslbench.run(law, law, StrutControl(), pr)
    with pytest.raises(TypeError, match="params"):
        materials.Elastic("params")
    wrong = protocols.monotonic("tension", 1e-3, alpha=0.9, max_strain=1e-4)
    with pytest.raises(ValueError, match="alpha"):
        cslbench.run(cslbench.SingleStrut(), law, StrutControl(), wrong)


def test_sigma_c_below_sigma_t_is_refused_naming_sigma_c():
    import materials

    with pytest.raises(ValueError, match="sigma_c"):
        materials.load_parameters(**{"csl.sigma_c": 5.0, "csl.beta": 100.0})


def test_params_file_problems_are_reported_at_once(tmp_path):
    import materials

    empty = tmp_path / "empty.toml"
    empty.write_text("")
    with pytest.raises(ValueError) as info:
        materials.load_parameters(empty)
    assert "[csl]" in str(info.value) and "[ms]" in str(info.value)


def test_no_traceback_for_bad_input_from_the_console_script(tmp_path):
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "cslbench",
            "strut",
            "--law",
            "csl",
            "--direction",
            "tension",
            "--rate",
            "-1e-3",
            "--out",
            str(tmp_path / "o"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2 and "Traceback" not in proc.stderr and "--rate" in proc.stderr
    assert Path(tmp_path / "o").exists() is False


def test_unreachable_scheduler_is_a_clear_error_at_once(tmp_path, capsys, monkeypatch):
    """Refused by the option checks, before any study run or cluster starts (the connection
    attempt itself is bounded by SCHEDULER_TIMEOUT_S = 10 s)."""
    import socket

    import cslbench.jobs.sweep as sweep

    def no_run(*args, **kwargs):
        raise AssertionError("a sweep started for an unreachable scheduler")

    monkeypatch.setattr(sweep, "run_sweep", no_run)
    with socket.socket() as s:  # a port nothing listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    rc = main(["study", "notched", "--scheduler", f"tcp://127.0.0.1:{port}", "--out", str(tmp_path / "o")])
    line = capsys.readouterr().err.strip()
    assert rc == 2 and "--scheduler" in line and "no Dask scheduler" in line and "\n" not in line
    assert sweep.SCHEDULER_TIMEOUT_S <= 10.0
    assert not (tmp_path / "o").exists()


def test_a_scheduler_address_where_something_else_answers_is_refused(tmp_path, capsys):
    """A server that is not Dask (here one that answers every connection with HTTP) is
    refused at once, before any folder is made; Dask's client reads its reply as a frame
    exabytes long, which ended in a MemoryError traceback."""
    import socket
    import threading

    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen()

    def answer():
        while True:
            conn, _ = server.accept()
            conn.sendall(b"HTTP/1.1 200 OK\r\n\r\nnot dask" * 100)

    threading.Thread(target=answer, daemon=True).start()
    address = f"tcp://127.0.0.1:{server.getsockname()[1]}"
    rc = main(["study", "dif", "--mode", "tension", "--scheduler", address, "--out", str(tmp_path / "o")])
    line = capsys.readouterr().err.strip()
    assert rc == 2 and "--scheduler" in line and "not a Dask scheduler" in line and "\n" not in line
    assert not (tmp_path / "o").exists()


def test_a_server_that_never_replies_is_refused_within_the_timeout(tmp_path, capsys, monkeypatch):
    """A server that accepts and waits to be spoken to (a web server, here a bare socket) is
    refused once the timeout has passed (the message says which bound fired); Dask's client
    waited on it without end, and the study with it, silent. The timeout is shortened to keep
    the test fast: the bound is the same code."""
    import socket

    import cslbench.scheduler as scheduler

    monkeypatch.setattr(scheduler, "SCHEDULER_TIMEOUT_S", 0.5)
    with socket.socket() as server:
        server.bind(("127.0.0.1", 0))
        server.listen()
        address = f"tcp://127.0.0.1:{server.getsockname()[1]}"
        rc = main(["study", "notched", "--scheduler", address, "--out", str(tmp_path / "o")])
    line = capsys.readouterr().err.strip()
    assert rc == 2 and "not a Dask scheduler (it sent no handshake within 0.5 s)" in line and "\n" not in line
    assert not (tmp_path / "o").exists()


def test_a_scheduler_without_workers_is_refused(tmp_path, capsys):
    """A running scheduler with no worker would leave the study's runs waiting for ever."""
    from dask.distributed import LocalCluster

    with LocalCluster(n_workers=0, processes=True, dashboard_address=":0") as cluster:
        address = cluster.scheduler_address
        rc = main(["study", "dif", "--mode", "tension", "--scheduler", address, "--out", str(tmp_path / "o")])
    line = capsys.readouterr().err.strip()
    assert rc == 2 and f"--scheduler = {address!r}: the scheduler has no workers" in line, line
    assert not (tmp_path / "o").exists()


def test_history_file_errors_name_the_file_and_line(tmp_path, capsys):
    f = tmp_path / "h.csv"
    f.write_text("time_s,strain_N,strain_M,strain_L\n0,0,0,0\n1,1e-4,0,0\n0.5,2e-4,0,0\n")
    assert main(["strut", "--law", "csl", "--history", str(f), "--out", str(tmp_path / "o")]) == 2
    line = capsys.readouterr().err.strip()
    assert "h.csv" in line and "line 4" in line and "\n" not in line


def test_the_integrator_options_table_is_the_integrators_own_fields():
    """``cli_checks.INTEGRATOR_OPTIONS`` (checked before JAX loads) names, for each built-in
    integrator, exactly the settings its class has; and ``lattice_run`` refuses the same
    option in Python, naming the argument."""
    import dataclasses

    from cslbench import registry
    from cslbench.cli_checks import INTEGRATOR_OPTIONS
    from cslbench.jobs import lattice_run

    for name in registry.lattice_integrator_names():
        fields = {f.name for f in dataclasses.fields(registry.integrators.get(name))}
        for option, (dest, owners) in INTEGRATOR_OPTIONS.items():
            assert (dest in fields) == (name in owners), (option, name)
    with pytest.raises(ValueError, match="periods = 5 is not a setting of integrator = 'newton'"):
        lattice_run(mode="tension", integrator="newton", periods=5, particles_scale=0.1)


def test_an_empty_out_is_refused(tmp_path, capsys, monkeypatch):
    """``--out ""`` is the working folder to pathlib; with --overwrite it would be written into."""
    monkeypatch.chdir(tmp_path)
    assert main(["strut", "--law", "csl", "--direction", "tension", "--rate", "1e-3", "--out", "", "--overwrite"]) == 2
    line = capsys.readouterr().err.strip()
    assert "--out = '' is empty" in line and "\n" not in line
    assert list(tmp_path.iterdir()) == []


def test_python_jobs_refuse_what_the_command_line_refuses(tmp_path):
    """``jobs.demo`` checks its folder before the runs as ``Result.save`` does (a user's own
    results.csv is kept); ``jobs.creep_test`` takes no boolean for a number, and bounds its steps."""
    from cslbench import jobs

    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "results.csv").write_text("precious\n")
    with pytest.raises(ValueError, match="files cslbench did not write"):
        jobs.demo(out=mine, figure=False)
    assert (mine / "results.csv").read_text() == "precious\n" and sorted(p.name for p in tmp_path.iterdir()) == ["mine"]
    with pytest.raises(ValueError, match="stress_MPa = True"):
        jobs.creep_test(stress_MPa=True, duration_days=1e-3)
    with pytest.raises(ValueError, match="per_decade = 10000000 must be at most"):
        jobs.creep_test(per_decade=10**7)
    with pytest.raises(ValueError, match="duration_days = 1e-07 must be > 1e-06 days"):
        jobs.creep_test(duration_days=1e-7)
