"""Test specs: a lattice run writes ``spec.toml``; ``cslbench run`` of it gives the same
``results.csv`` byte for byte; an edited spec runs as edited; a bad spec is refused naming the
file and the field."""

import re
import tomllib

import numpy as np
import pytest

import materials
from cslbench.cli import main
from cslbench.spec import LatticeTest, StrutTest, load_spec, spec_text

# an elastic-branch run on the 0.1-scale prism (3e-5 in tension: half the strain at its tensile peak,
# so no strut cracks and no step is cut): three load steps, seconds
RUN = [
    "lattice", "run", "--specimen", "prism", "--mode", "tension", "--rate", "1e-3", "--max-strain", "3e-5",
    "--integrator", "quasistatic", "--steps", "3", "--particles-scale", "0.1", "--snapshots", "0",
]  # fmt: skip


def test_a_spec_reads_back_to_the_same_test(tmp_path):
    test = LatticeTest.create(
        specimen="notched",
        mode="tension",
        rate=2e-3,
        integrator="quasistatic",
        control="opening",
        jump=(0.9, 1000.0),
        stop_fraction=0.01,
        params="dilger-calibrated",
        differentiate=("csl.G_t",),
        particles_scale=0.3,
    )
    assert test.rate == 2e-3 and test.max_strain == 1e-3  # the mode's sign and default end strain, resolved
    text = spec_text(test)
    (tmp_path / "spec.toml").write_text(text)
    back = load_spec(tmp_path / "spec.toml")
    assert back.fields() == test.fields()
    # every parameter bit for bit (repr of a float round-trips), E_c as the number it was
    assert materials.parameter_tables(back.parameters) == materials.parameter_tables(test.parameters)
    assert spec_text(back) == text


def test_compression_is_the_default_sign_and_end_strain():
    t = LatticeTest.create(rate=0.2, mode="compression")
    assert t.rate == -0.2 and t.max_strain == 5e-3


def test_build_gives_the_four_objects_run_takes():
    """``cslbench.run(*test.build())`` runs the test: the built protocol lasts max_strain/|rate|,
    the integrator has the test's settings, and on the elastic branch the rows are linear (the
    stress over the nominal strain the same at every row; no strut cracks at 3e-5)."""
    import cslbench
    from cslbench.specimens import LatticeSpecimen
    from integrators.stepped_relaxation import Equilibrium

    test = LatticeTest.create(
        mode="tension", rate=1e-3, max_strain=3e-5, integrator="quasistatic", steps=3, particles_scale=0.1
    )
    built = test.build()
    specimen, material, integrator, protocol = built
    assert isinstance(specimen, LatticeSpecimen) and specimen.struts.n == built.data.struts().n
    assert isinstance(integrator, Equilibrium) and integrator.steps == 3
    assert float(protocol.duration) == pytest.approx(3e-5 / 1e-3, rel=1e-12)
    assert built.gauge_mm == built.shape.gauge_mm and built.shape.size_mm[2] > built.gauge_mm
    rows = cslbench.run(*built, progress=False).data.iloc[1:]
    secant = rows["sigma_A_MPa"] / rows["nominal_strain"]
    # every row an equilibrium to the integrator's rtol (1e-5 of the reaction)
    assert secant.max() == pytest.approx(secant.min(), rel=1e-4) and secant.min() > 1e4  # MPa


def test_a_strut_test_builds_one_run_per_rate():
    """One ``Built`` per rate, in order, each with the strut of the test's length; the
    elastic law's run gives sigma = E0 eps along the normal (its modulus, Eq 2)."""
    import cslbench

    test = StrutTest.create(law="elastic", direction="tension", rate=(1e-3, 1.0), max_strain=1e-4, strain_step=1e-5)
    runs = test.build()
    assert [b.rate for b in runs] == [1e-3, 1.0]
    assert all(float(b.specimen.struts.l[0]) == pytest.approx(test.strut_length) for b in runs)
    rows = cslbench.run(*runs[1], progress=False).data
    E0 = float(np.asarray(runs[1].material.elastic_stiffness(runs[1].specimen.struts))[0, 0])
    np.testing.assert_allclose(rows["stress_N_MPa"], E0 * rows["strain_N"], rtol=1e-12, atol=1e-12)


def test_a_run_again_from_its_spec_gives_the_same_rows_byte_for_byte(tmp_path):
    assert main([*RUN, "--out", str(tmp_path / "a")]) == 0
    spec = tmp_path / "a" / "spec.toml"
    assert tomllib.loads(spec.read_text())["test"]["steps"] == 3
    assert main(["run", str(spec), "--out", str(tmp_path / "b")]) == 0
    assert (tmp_path / "a" / "results.csv").read_bytes() == (tmp_path / "b" / "results.csv").read_bytes()
    # the replay's spec is the spec, and its meta.json names the set as the run did
    assert (tmp_path / "b" / "spec.toml").read_text() == spec.read_text()
    import json

    meta = [json.loads((tmp_path / n / "meta.json").read_text())["parameters"] for n in "ab"]
    assert meta[0] == meta[1] and meta[0]["E_c_source"].startswith("Maxwell-equivalent")
    # an edited spec runs as edited: twice the end strain, the same three steps
    edited = tmp_path / "edited.toml"
    edited.write_text(spec.read_text().replace("max_strain = 3e-05", "max_strain = 6e-05"))
    assert main(["run", str(edited), "--out", str(tmp_path / "c")]) == 0
    import pandas as pd

    a, c = (pd.read_csv(tmp_path / n / "results.csv") for n in ("a", "c"))
    assert c["nominal_strain"].iloc[-1] == pytest.approx(2 * a["nominal_strain"].iloc[-1], rel=1e-9)


@pytest.mark.parametrize(
    "edit, names",
    [
        (lambda s: s.replace('kind = "lattice"', 'kind = "bridge"'), "kind = 'bridge'"),
        (lambda s: s.replace("steps = 3", "steps = 0"), "steps"),
        (lambda s: s.replace("rate = 0.001", "rate = 0.0"), "rate"),
        (lambda s: s.replace("steps = 3", "steps = 3\nspeed = 2"), "speed"),
        (lambda s: s.replace("[parameters]", "[params]"), "[test] and [parameters]"),
        (lambda s: s.replace("sigma_t = 6.0", "sigma_t = -6.0"), "sigma_t"),
        (lambda s: s.replace("steps = 3", "periods = 20"), "periods"),
        (lambda s: s + "\n[[", "not valid TOML"),
    ],
    ids=["kind", "steps", "rate", "unknown field", "tables", "parameter", "other integrator's", "toml"],
)
def test_a_bad_spec_is_refused_naming_the_file_and_the_field(tmp_path, capsys, edit, names):
    text = spec_text(LatticeTest.create(mode="tension", rate=1e-3, integrator="newton", steps=3))
    bad = tmp_path / "bad.toml"
    bad.write_text(edit(text))
    assert main(["run", str(bad), "--out", str(tmp_path / "out")]) == 2
    err = [line for line in capsys.readouterr().err.splitlines() if "loading JAX" not in line]
    assert len(err) == 1 and "SPEC = " in err[0] and "bad.toml" in err[0] and names in err[0], err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    "text, names",
    [
        ("[test]\n" + "x = " + "[" * 1000 + "]" * 1000 + "\n[parameters]\n", "nests arrays or tables too deeply"),
        ("[test]\nseed = 0\n[parameters]\n", "[test] has no kind; give kind = one of"),
        # a lattice spec's fields, through the checks its class makes (cli_checks.lattice_test)
        (
            '[test]\nkind = "lattice"\nintegrator = "quasistatic"\nsteps = 0\n[parameters]\n',
            "SPEC = 's.toml': steps = 0 must be an integer >= 1",
        ),
        ('[test]\nkind = "lattice"\nseed = -1\n[parameters]\n', "seed = -1 must be an integer in [0, "),
        ('[test]\nkind = "lattice"\nsnapshots = 5000\n[parameters]\n', "snapshots = 5000 must be at most 1,000"),
        ('[test]\nkind = "lattice"\nrefine = 1.5\n[parameters]\n', "refine = 1.5 must be an integer in [1, 1000]"),
        ('[test]\nkind = "lattice"\nrate = 0.0\n[parameters]\n', "rate = 0 must be a non-zero number"),
        ('[test]\nkind = "lattice"\ncontrol = "opening"\n[parameters]\n', "control opening needs specimen notched"),
        ("[test]\nkind = 'b\xe9ton'\n[parameters]\n", "is not UTF-8 text (byte 16: invalid continuation byte)"),
        # a misspelt field is named, not read as its default (integrator: explicit, which has no steps)
        (
            '[test]\nkind = "lattice"\nintegrater = "quasistatic"\nsteps = 20\n[parameters]\n',
            "[test] has unknown field(s) ['integrater']; the lattice test's fields:",
        ),
        # a string that reads as in range is not a number
        ('[test]\nkind = "lattice"\nmax_strain = "0.001"\n[parameters]\n', "max_strain = '0.001' must be a number in"),
        # registered names, by the entry points (before the [parameters] tables are read)
        ('[test]\nkind = "lattice"\nlaw = "csl-rat"\n[parameters]\n', "law = 'csl-rat' is not a registered law"),
        ('[test]\nkind = "lattice"\nspecimen = "cube"\n[parameters]\n', "specimen = 'cube' is not a registered"),
        (
            '[test]\nkind = "lattice"\nintegrator = "strut-control"\n[parameters]\n',
            "integrator = 'strut-control' is not an integrator of a lattice; choose one of ['dynamic-relaxation',",
        ),
        # a name of another type is named first, not skipped with every name check after it
        ('[test]\nkind = "lattice"\ncontrol = 1\nintegrator = "nwton"\n[parameters]\n', "control = 1 must be a name"),
    ],
    ids=[
        "deep",
        "no kind",
        "steps",
        "seed",
        "snapshots",
        "refine",
        "rate",
        "control",
        "latin-1",
        "misspelt",
        "string number",
        "law",
        "specimen",
        "strut integrator",
        "name type",
    ],  # fmt: skip
)
def test_a_spec_the_reader_cannot_take_is_refused_before_jax(tmp_path, text, names):
    """Refused by the option checks (``cli_checks.spec_document``), one line, exit 2, without
    JAX: tomllib recursed into a RecursionError traceback on a deep nesting."""
    import subprocess
    import sys

    (tmp_path / "s.toml").write_bytes(text.encode("latin-1"))
    code = "import sys; from cslbench.cli import main; rc = main(['run', 's.toml', '--out', 'o']); print(rc, 'jax' in sys.modules)"
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert proc.stdout.split() == ["2", "False"] and names in proc.stderr, proc.stdout + proc.stderr
    assert "Traceback" not in proc.stderr


def test_a_spec_with_a_byte_order_mark_and_whole_numbers_reads_as_written(tmp_path):
    """What an editor may write: a UTF-8 byte-order mark first, ``rate = 1`` for 1.0. The test
    reads back equal to the one written, every float field a float (the cache key is its text)."""
    test = LatticeTest.create(mode="tension", rate=1.0, integrator="newton", steps=3)
    text = spec_text(test).replace("rate = 1.0\n", "rate = 1\n")
    assert "rate = 1\n" in text
    spec = tmp_path / "s.toml"
    spec.write_bytes(b"\xef\xbb\xbf" + text.encode())
    back = load_spec(spec)
    assert back == test and isinstance(back.rate, float) and spec_text(back) == spec_text(test)


def test_a_bad_differentiate_is_named_as_such():
    with pytest.raises(ValueError, match=r"differentiate = 'nope' is not a free-able parameter"):
        LatticeTest.create(mode="tension", rate=1e-3, integrator="quasistatic", differentiate=("nope",))
    # a number among the names was an AttributeError traceback
    with pytest.raises(ValueError, match=r"differentiate = \(1,\): 1 is not a parameter's name"):
        LatticeTest.create(mode="tension", rate=1e-3, integrator="quasistatic", differentiate=[1])
    with pytest.raises(ValueError, match=r"differentiate = 5 must be parameter names"):
        LatticeTest.create(mode="tension", rate=1e-3, integrator="quasistatic", differentiate=5)


def test_a_spec_names_its_own_field_and_tables_before_its_parameters():
    """An unknown [test] field is named whatever [parameters] holds, and a missing parameter
    table is named as the spec holds it ([parameters.csl]), not as a parameter file would."""
    from cslbench.spec import spec_from_text

    with pytest.raises(ValueError, match=r"\[test\] has unknown field\(s\) \['speed'\]"):
        spec_from_text('[test]\nkind = "strut"\nspeed = 2\n[parameters]\n')
    with pytest.raises(ValueError, match=r"\[parameters\]: there is no \[parameters.csl\] table"):
        spec_from_text('[test]\nkind = "strut"\n[parameters]\nsource = "cusatis2011"\n')


def test_the_kinds_the_option_checks_know_are_the_specs():
    """``cli_checks.spec_document`` reads a spec's kind before JAX loads, from
    ``constants.SPEC_KINDS``: the kinds ``spec.files.KINDS`` maps to their classes."""
    from cslbench.constants import SPEC_KINDS
    from cslbench.spec.files import KINDS

    assert sorted(KINDS) == sorted(SPEC_KINDS)


def test_the_lattice_fields_the_option_checks_know_are_the_specs():
    """``cli_checks.lattice_spec_fields`` names a misspelt field before JAX loads from
    ``spec.options.LATTICE_FIELDS``: the fields ``LatticeTest`` has."""
    from cslbench.spec.options import LATTICE_FIELDS

    assert sorted(LATTICE_FIELDS) == sorted(LatticeTest.option_names())


def test_a_missing_spec_is_refused_before_jax(tmp_path, capsys):
    assert main(["run", str(tmp_path / "none.toml"), "--out", str(tmp_path / "out")]) == 2
    assert "SPEC = " in capsys.readouterr().err


def test_an_unknown_option_of_lattice_run_is_named():
    with pytest.raises(TypeError, match=r"unknown option\(s\) \['speed'\]"):
        LatticeTest.create(speed=2)


def test_a_strut_run_again_from_its_spec_gives_the_same_rows_byte_for_byte(tmp_path):
    argv = ["strut", "--law", "csl-rate", "--direction", "30", "--rate", "1e-3", "1e-1", "--max-strain", "2e-4"]
    assert main([*argv, "--no-figure", "--out", str(tmp_path / "a")]) == 0
    spec = tmp_path / "a" / "spec.toml"
    fields = tomllib.loads(spec.read_text())["test"]
    assert fields["kind"] == "strut" and fields["rate"] == [1e-3, 1e-1] and fields["direction"] == "30"
    assert main(["run", str(spec), "--out", str(tmp_path / "b")]) == 0
    assert (tmp_path / "a" / "results.csv").read_bytes() == (tmp_path / "b" / "results.csv").read_bytes()


def test_a_strut_history_spec_names_the_file_absolutely(tmp_path, monkeypatch):
    (tmp_path / "h.csv").write_text("time_s,strain_N\n0,0\n1,1e-4\n")
    monkeypatch.chdir(tmp_path)
    test = StrutTest.create(law="csl", history="h.csv", steps_per_segment=5)
    assert test.history == str(tmp_path / "h.csv")
    assert load_spec(_spec(tmp_path, spec_text(test))).history == test.history


def _spec(tmp_path, text):
    path = tmp_path / "spec.toml"
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    "options, names",
    [
        (dict(direction="tension", rate=(1e-3,), control="strain,strain"), "control = 'strain,strain'"),
        (dict(direction="sideways", rate=(1e-3,)), "direction = 'sideways'"),
        (dict(direction="tension", rate=(0.0,)), "rate = 0"),
        (dict(direction="tension"), "direction and rate are required"),
        (dict(direction="tension", rate=(1e-3,), strain_step=1e-2), "strain_step = 0.01 is larger"),
        (dict(direction="tension", rate=(1e-3,), diameters=(6.0, 6.0), strut_length=2.0), "strut_length = 2"),
        (dict(direction="tension", rate=(1e-3,), solver="euler"), "solver = 'euler'"),
        (dict(direction="tension", rate=(1e-3,), refine=0), "refine = 0"),
    ],
    ids=["control", "direction", "rate", "no path", "step", "overlap", "solver", "refine"],
)
def test_a_bad_strut_test_names_its_field(options, names):
    with pytest.raises(ValueError) as err:
        StrutTest.create(law="csl", **options)
    assert names in str(err.value)


def test_a_differentiated_lattice_run_carries_its_tangents():
    """On the elastic branch the stress is homogeneous of degree one in the two moduli, so
    d σ/d log E_a + d σ/d log E_c = σ on every row (Euler's theorem), whatever the lattice."""
    from cslbench.jobs.lattice import lattice_run

    res = lattice_run(
        specimen="prism", mode="tension", rate=1e-3, max_strain=1e-5, integrator="quasistatic", steps=3,
        particles_scale=0.1, snapshots=0, differentiate=("csl.E_a", "csl.E_c"),
    )  # fmt: skip
    sigma = res.data["sigma_A_MPa"].to_numpy()
    d = res.tangents["sigma_A_MPa"]
    assert sigma[-1] > 0 and d.shape == (sigma.size, 2)
    np.testing.assert_allclose(d.sum(axis=1), sigma, rtol=1e-6, atol=1e-9 * sigma.max())


def test_a_former_integrator_name_is_read_as_its_name(capsys):
    """One name per integrator: ``equilibrium``, once a second name of ``quasistatic``, is
    accepted with a warning and recorded as ``quasistatic`` (the spec, the cache keys)."""
    from cslbench import registry

    registry._said.clear()
    assert "equilibrium" not in registry.integrators.names()
    test = LatticeTest.create(integrator="equilibrium", mode="tension", rate=1e-3)
    assert test.integrator == "quasistatic" and 'integrator = "quasistatic"' in spec_text(test)
    assert "former name of 'quasistatic'" in capsys.readouterr().err


@pytest.mark.parametrize(
    "options, names",
    [
        (dict(seed=-1), "seed = -1 must be an integer in [0, 9223372036854775807]"),
        # spec.toml could not hold it: TOML's integers are signed 64-bit
        (dict(seed=2**63), "seed = 9223372036854775808 must be at most 9,223,372,036,854,775,807"),
        # the bounds the command line names, named by the spec as well
        (dict(snapshots=1.5), "snapshots = 1.5 must be an integer in [0, 1000]"),
        (dict(snapshots=1001), "snapshots = 1001 must be at most 1,000"),
        (dict(refine=1001), "refine = 1001 must be at most 1,000 (it multiplies the run's steps)"),
        (dict(end="glued"), "end = 'glued' must be one of"),
        (dict(platen="floppy"), "platen = 'floppy' must be one of"),
        (dict(control="force"), "control = 'force' must be one of"),
        (dict(jump=(1, 2, 3, 4)), "jump = (1, 2, 3, 4) must be (fraction, factor)"),
        (dict(jump=(0.9, -2.0)), "jump = (0.9, -2.0) must be"),
        (dict(ramp_fraction="x"), "ramp_fraction = 'x' must be a number"),
        (dict(specimen=["prism"]), "specimen = ['prism'] must be a name"),
        # a Workbench geometry's files, there when the test is made (not once the run reads them)
        (dict(geometry="/nonexistent/geo"), "geometry = '/nonexistent/geo': /nonexistent/geo-data-nodes.dat: no such"),
    ],
    ids=[
        "seed",
        "seed above 2**63",
        "snapshots 1.5",
        "snapshots 1001",
        "refine 1001",
        "end",
        "platen",
        "control",
        "jump length",
        "jump factor",
        "ramp",
        "specimen",
        "geometry",
    ],  # fmt: skip
)
def test_a_bad_lattice_test_names_its_field_before_the_build(options, names):
    with pytest.raises(ValueError) as err:
        LatticeTest.create(mode="tension", rate=1e-3, **options)
    assert names in str(err.value)


@pytest.mark.parametrize(
    "text, names",
    [
        ("test = 5\n[parameters]\n", "test = 5 must be the table [test]"),
        ("[test]\n[parameters]\ncsl = 5\n", "[parameters] csl = 5"),
    ],
    ids=["test", "parameters.csl"],
)
def test_a_spec_whose_tables_are_not_tables_is_refused(tmp_path, text, names):
    with pytest.raises(ValueError, match=re.escape(names)):
        load_spec(_spec(tmp_path, text))


def test_the_spec_folder_is_refused_as_the_runs_folder(tmp_path, capsys):
    """--overwrite into the spec's own folder would clear the spec before it is read."""
    assert main(["strut", "--law", "csl", "--direction", "tension", "--rate", "1e-3", "--max-strain", "2e-5",
                 "--no-figure", "--out", str(tmp_path / "a")]) == 0  # fmt: skip
    spec = tmp_path / "a" / "spec.toml"
    assert main(["run", str(spec), "--out", str(tmp_path / "a"), "--overwrite"]) == 2
    assert "is the folder of SPEC" in capsys.readouterr().err and spec.is_file()


def test_a_creep_run_again_from_its_spec_gives_the_same_rows_byte_for_byte(tmp_path):
    argv = [
        "creep",
        "--law",
        "ms",
        "--stress-MPa",
        "2",
        "--age-days",
        "90",
        "--duration-days",
        "10",
        "--per-decade",
        "4",
    ]
    assert main([*argv, "--no-figure", "--out", str(tmp_path / "a")]) == 0
    spec = tmp_path / "a" / "spec.toml"
    doc = tomllib.loads(spec.read_text())
    assert doc["test"]["kind"] == "creep" and doc["test"]["age_days"] == 90.0
    assert doc["parameters"]["ms"]["age_at_loading_days"] == 90.0  # the set as run: its age is the test's
    assert main(["run", str(spec), "--out", str(tmp_path / "b")]) == 0
    assert (tmp_path / "a" / "results.csv").read_bytes() == (tmp_path / "b" / "results.csv").read_bytes()


def test_a_bad_creep_test_names_its_field():
    from cslbench.spec import CreepTest

    for options, names in (
        (dict(duration_days=1e-7), "duration_days = 1e-07 must be >"),
        (dict(per_decade=0), "per_decade = 0"),
        (dict(l_a=-1.0), "l_a = -1.0 must be a finite number > 0"),
        (dict(solver="euler"), "solver = 'euler'"),
    ):
        with pytest.raises(ValueError) as err:
            CreepTest.create(**options)
        assert names in str(err.value)


def test_a_lattice_creep_test_reads_back_and_names_a_bad_field(tmp_path):
    from cslbench.spec import LatticeCreepTest, load_spec

    test = LatticeCreepTest.create(particles_scale=0.2, duration_days=10.0, uniform=True, params={"ms.q2": 2e-4})
    (tmp_path / "spec.toml").write_text(test.toml())
    assert load_spec(tmp_path / "spec.toml") == test
    for options, names in (
        (dict(stress_MPa=0.0), "stress_MPa = 0.0 must be a finite non-zero number"),
        (dict(duration_days=1e-4), "duration_days = 0.0001 must exceed"),
        (dict(uniform="yes"), "uniform = 'yes' must be true or false"),
        (dict(particles_scale=1e4), "particles_scale = 10000.0 must lie in [1e-3, 1e3]"),
        (dict(per_decade=0), "per_decade = 0"),
        (dict(law="nope"), "law = 'nope' is not a registered law"),
    ):
        with pytest.raises(ValueError) as err:
            LatticeCreepTest.create(**options)
        assert names in str(err.value)


def test_the_commands_options_are_the_specs_fields():
    """``lattice run``, ``creep``, ``strut`` and ``compare`` with no option (but those a strut
    requires) build the spec's default test, and each declared field is an option whose default
    is the field's (None where create resolves it)."""
    import dataclasses

    from cslbench.cli import _parser
    from cslbench.spec import CreepTest
    from cslbench.spec.options import CREEP, LATTICE

    args = _parser().parse_args(["lattice", "run", "--out", "x"])
    given = {name: getattr(args, name) for name in LATTICE}
    assert LatticeTest.create(**given, mode=args.mode) == LatticeTest.create()
    fields = {f.name: f for f in dataclasses.fields(LatticeTest)}
    for name, opt in LATTICE.items():
        assert fields[name].default == opt.default
        assert given[name] == (None if opt.resolved else opt.default)
    args = _parser().parse_args(["creep", "--out", "x"])
    assert CreepTest.create(**{name: getattr(args, name) for name in CREEP}) == CreepTest.create()
    # strut (whose --law is required) and compare: the same, from their own tables
    from cslbench.spec import CompareTest
    from cslbench.spec.options import COMPARE, STRUT

    for command, cls, table in (
        (["strut", "--law", "csl", "--direction", "shear", "--rate", "1e-3", "2e-3"], StrutTest, STRUT),
        (["compare"], CompareTest, COMPARE),
    ):
        args = _parser().parse_args([*command, "--out", "x"])
        options = {name: getattr(args, name) for name in table}
        assert set(table) == set(cls.option_names()) - {"refine"}
        fields = {f.name: f for f in dataclasses.fields(cls)}
        for name, opt in table.items():
            assert fields[name].default == opt.default
        if cls is StrutTest:
            assert options["rate"] == [1e-3, 2e-3] and options["law"] == "csl"
            assert StrutTest.create(**options) == StrutTest.create(law="csl", direction="shear", rate=(1e-3, 2e-3))
        else:
            assert CompareTest.create(**options) == CompareTest.create()


def test_a_comparison_run_again_from_its_spec_gives_the_same_rows_byte_for_byte(tmp_path):
    from cslbench.spec import CompareTest

    argv = ["compare", "--laws", "csl,csl-rate", "--max-strain", "5e-4", "--strain-step", "5e-5", "--no-figure"]
    assert main([*argv, "--out", str(tmp_path / "a")]) == 0
    test = load_spec(tmp_path / "a" / "spec.toml")
    assert isinstance(test, CompareTest) and test.laws == ("csl", "csl-rate")
    assert main(["run", str(tmp_path / "a" / "spec.toml"), "--out", str(tmp_path / "b")]) == 0
    for name in ("results.csv", "summary.csv"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()


def test_a_bad_comparison_names_its_field():
    from cslbench.spec import CompareTest

    for options, names in (
        (dict(laws=""), "laws = '' names no law"),
        (dict(laws=("csl", "csl")), "names csl more than once"),
        (dict(laws="csl,nope"), "laws = ['csl', 'nope'] names 'nope', which is not a registered law"),
        (dict(laws=["csl", 3]), "laws = ['csl', 3]: 3 is not a law name"),
        (dict(rate=-1.0), "rate"),
        (dict(diameters=(6.0,)), "diameters = (6.0,) must be two particle diameters"),
        (dict(direction="sideways"), "direction"),
    ):
        with pytest.raises(ValueError) as err:
            CompareTest.create(**options)
        assert names in str(err.value)


def test_a_spec_is_checked_as_the_command_line_is(tmp_path, capsys):
    """The ranges the command line refuses a spec file refuses too (the same checks,
    ``cli_checks.lattice_test``), naming the file and the field."""
    text = spec_text(LatticeTest.create(mode="tension", rate=1e-3, integrator="quasistatic", steps=3))
    for edit, names in (
        (("rtol", "rtol = 5.0\n"), "rtol = 5 must lie in [1e-12, 1)"),
        (("rtol", "rtol = true\n"), "rtol = True must be a number in [1e-12, 1)"),
        (("steps", "steps = 1000000\n"), "more than 100,000"),
    ):
        spec = tmp_path / f"{edit[0]}.toml"
        lines = [ln for ln in text.splitlines(keepends=True) if not ln.startswith(f"{edit[0]} =")]
        at = lines.index("[test]\n") + 1
        spec.write_text("".join(lines[:at] + [edit[1]] + lines[at:]))
        assert main(["run", str(spec), "--out", str(tmp_path / "o")]) == 2
        err = capsys.readouterr().err
        assert names in err and str(spec) in err, err


def test_a_creep_test_has_one_age_at_loading(tmp_path, capsys):
    """A creep spec whose [test] age_days is edited but not the set's age (or the reverse) is
    refused: the run would read one and meta.json record the other."""
    from cslbench.spec import CreepTest, LatticeCreepTest

    for cls in (CreepTest, LatticeCreepTest):
        text = cls.create(duration_days=10.0).toml()
        assert "age_days = 28.0" in text
        spec = tmp_path / f"{cls.__name__}.toml"
        spec.write_text(text.replace("age_days = 28.0", "age_days = 0.5"))
        assert main(["run", str(spec), "--out", str(tmp_path / "o")]) == 2
        assert "age_days = 0.5 is not the set's ms.age_at_loading_days = 28" in capsys.readouterr().err
    with pytest.raises(ValueError, match="params sets ms.age_at_loading_days = 7 and age_days = 100.0"):
        CreepTest.create(age_days=100.0, params={"ms.age_at_loading_days": 7})
    assert CreepTest.create(age_days=7.0).parameters.ms.age_at_loading_days == 7.0
