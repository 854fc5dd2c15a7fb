"""A law from another package, registered by an entry point, is used by name everywhere a
built-in law is: the plugin is a throwaway distribution (a dist-info with entry_points.txt)
put on sys.path, as pip would install it."""

import re
import sys
import textwrap
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from helpers import series_modulus

import materials
from cslbench import registry
from cslbench.cli import main

DOCS = Path(__file__).resolve().parents[2] / "docs"


def _docs_hook():
    """The docs' table hook (docs/hooks/parameter_tables.py), imported as mkdocs imports it."""
    sys.path.insert(0, str(DOCS / "hooks"))
    try:
        import parameter_tables
    finally:
        sys.path.remove(str(DOCS / "hooks"))
    return parameter_tables


def _distribution(root, name: str, entry_points: str):
    """A throwaway installed distribution ``name`` under ``root`` with these entry points, as pip
    would leave it (a dist-info with METADATA and entry_points.txt)."""
    dist = root / f"{name.replace('-', '_')}-0.1.dist-info"
    dist.mkdir(parents=True)
    (dist / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text(entry_points)


@pytest.fixture(scope="module")
def plugin(tmp_path_factory):
    root = tmp_path_factory.mktemp("site")
    (root / "mine_pkg").mkdir()
    (root / "mine_pkg" / "__init__.py").write_text(
        textwrap.dedent('''
        import materials


        class MyElastic(materials.Elastic):
            """The elastic law under another name."""


        class MyRateCSL(materials.RateCSL):
            """The rate-dependent CSL law under another name."""
    ''')
    )
    # the complete law of docs/extending.md, as a reader would copy it
    code = re.search(r"```python\n# my_package/laws.py\n(.*?)```", (DOCS / "extending.md").read_text(), re.S)
    (root / "my_package").mkdir()
    (root / "my_package" / "__init__.py").write_text("")
    (root / "my_package" / "laws.py").write_text(code.group(1))
    _distribution(
        root,
        "cslbench-test-plugin",
        "[cslbench.laws]\nmine = mine_pkg:MyElastic\nmine-rate = mine_pkg:MyRateCSL\n"
        "linear-softening = my_package.laws:LinearSoftening\n",
    )
    sys.path.insert(0, str(root))
    registry.refresh()
    yield root
    sys.path.remove(str(root))
    for name in [m for m in sys.modules if m.startswith(("mine_pkg", "my_package"))]:
        del sys.modules[name]
    registry.refresh()


def _numbers(path):
    df = pd.read_csv(path)
    return df.drop(columns=[c for c in ("law", "label") if c in df])


def test_cslbench_laws_lists_every_registered_law(plugin, capsys):
    assert main(["laws"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    names = [line.split()[0] for line in lines]
    assert names == sorted(["elastic", "csl", "csl-rate", "maxwell", "ms", "mine", "mine-rate", "linear-softening"])
    mine = next(line for line in lines if line.startswith("mine "))
    assert "mine_pkg:MyElastic" in mine and "csl.E_a" in mine


def test_plugin_strut_and_compare_equal_the_parent(plugin, tmp_path):
    common = ["--direction", "tension", "--rate", "1e-3", "--max-strain", "1e-3", "--no-figure"]
    for name in ("mine-rate", "csl-rate"):
        assert main(["strut", "--law", name, *common, "--out", str(tmp_path / name)]) == 0
    pd.testing.assert_frame_equal(
        _numbers(tmp_path / "mine-rate" / "results.csv"), _numbers(tmp_path / "csl-rate" / "results.csv")
    )
    assert (
        main(
            [
                "compare",
                "--laws",
                "mine,elastic",
                "--max-strain",
                "2e-4",
                "--strain-step",
                "1e-5",
                "--no-figure",
                "--out",
                str(tmp_path / "cmp"),
            ]
        )
        == 0
    )
    df = pd.read_csv(tmp_path / "cmp" / "results.csv")
    assert set(df["law"]) == {"mine", "elastic"}
    a, b = (df[df["law"] == n].drop(columns=["law", "label"]).reset_index(drop=True) for n in ("mine", "elastic"))
    pd.testing.assert_frame_equal(a, b)


def test_plugin_lattice_run_equals_the_parent(plugin, tmp_path):
    common = [
        "--specimen",
        "prism",
        "--mode",
        "tension",
        "--rate",
        "1e-3",
        "--max-strain",
        "1e-4",
        "--integrator",
        "newton",
        "--steps",
        "3",
        "--particles-scale",
        "0.1",
        "--snapshots",
        "0",
    ]
    for name in ("mine", "elastic"):
        assert main(["lattice", "run", "--law", name, *common, "--out", str(tmp_path / name)]) == 0
    a, b = (pd.read_csv(tmp_path / n / "results.csv") for n in ("mine", "elastic"))
    pd.testing.assert_frame_equal(a, b)
    assert a["sigma_A_MPa"].iloc[-1] > 0


def test_plugin_law_with_its_own_parameter_table(plugin, tmp_path):
    params = tmp_path / "p.toml"
    base = (Path(__file__).resolve().parents[2] / "materials" / "data" / "cusatis2011.toml").read_text()
    params.write_text(base + "\n[linear_softening]\nsigma_peak = 4.0\neps_final = 2e-3\n")
    assert (
        main(
            [
                "strut",
                "--law",
                "linear-softening",
                "--direction",
                "tension",
                "--rate",
                "1e-3",
                "--max-strain",
                "3e-3",
                "--params",
                str(params),
                "--no-figure",
                "--out",
                str(tmp_path / "ls"),
            ]
        )
        == 0
    )
    df = pd.read_csv(tmp_path / "ls" / "results.csv")
    # independent truth: the law's own definition, elastic (Eq 2) up to sigma_peak, so the
    # peak lies within one strain step (the default 2e-6) of it, and no stress beyond eps_final
    ps = materials.load_parameters()
    E0 = series_modulus(10.0, 6.0, 6.0, ps.csl.E_a, ps.csl.E_c)
    assert 4.0 - E0 * 2e-6 <= df["stress_N_MPa"].max() <= 4.0
    assert np.all(df.loc[df["strain_N"] > 2e-3 + 1e-12, "stress_N_MPa"] == 0.0)
    # its table is checked by the law, and a table no law reads is refused
    params.write_text(base + "\n[linear_softening]\nsigma_peak = -1.0\neps_final = 2e-3\n")
    assert (
        main(
            [
                "strut",
                "--law",
                "linear-softening",
                "--direction",
                "tension",
                "--rate",
                "1e-3",
                "--params",
                str(params),
                "--out",
                str(tmp_path / "bad"),
            ]
        )
        == 2
    )
    params.write_text(base + "\n[nobody]\nx = 1.0\n")
    assert (
        main(
            [
                "strut",
                "--law",
                "csl",
                "--direction",
                "tension",
                "--rate",
                "1e-3",
                "--params",
                str(params),
                "--out",
                str(tmp_path / "bad2"),
            ]
        )
        == 2
    )


def test_a_plugin_laws_declared_parameters_can_be_freed_and_are_listed(plugin, capsys):
    """The documented law declares its table's fields: they are free-able by name, listed by
    ``cslbench laws --parameters`` with their units, and in the docs' generated table."""
    from cslbench.calibration import check_free, freeable

    assert {"linear_softening.sigma_peak", "linear_softening.eps_final"} <= set(freeable())
    assert check_free("linear_softening.sigma_peak,csl.E_a") == ("linear_softening.sigma_peak", "csl.E_a")
    with pytest.raises(ValueError, match=r"the free-able fields of \[linear_softening\]"):
        check_free("linear_softening.sigma_max")
    assert main(["laws", "--parameters"]) == 0
    line = next(x for x in capsys.readouterr().out.splitlines() if x.startswith("linear_softening.sigma_peak"))
    assert "MPa" in line and "peak stress" in line
    parameter_tables = _docs_hook()
    table = parameter_tables.on_page_markdown(f"x\n{parameter_tables.MARKER}\n", None, None, None)
    assert "| `linear_softening.eps_final` | (-) |" in table and "| `csl.long_strut_margin` |" in table


def test_unregistered_law_is_a_clear_error(tmp_path, capsys):
    with pytest.raises(SystemExit):
        main(["strut", "--law", "nope", "--direction", "tension", "--rate", "1e-3", "--out", str(tmp_path)])
    assert "nope" in capsys.readouterr().err
    with pytest.raises(ValueError, match="not a registered law"):
        registry.build_law("nope", None)


def _strut(law, tmp_path, name, *extra):
    argv = ["strut", "--law", law, "--direction", "tension", "--rate", "1e-3", "--max-strain", "2e-4"]
    return main([*argv, *extra, "--no-figure", "--out", str(tmp_path / name)])


@pytest.mark.parametrize(
    "table, field",
    [
        ("sigma_peek = 4.0\neps_final = 2e-3\n", "sigma_peek"),  # misspelt: not a declared field
        ("sigma_peak = true\neps_final = 2e-3\n", "sigma_peak = True must be a number"),  # a boolean
        ('sigma_peak = "4"\neps_final = 2e-3\n', "sigma_peak = '4' must be a number"),
    ],
    ids=["misspelt", "boolean", "string"],
)
def test_a_plugin_table_is_checked_against_its_declared_fields(plugin, tmp_path, capsys, table, field):
    """The fields a plugin law declares (``parameter_names``) are the only ones its table may
    hold, each a number: the one check every table gets, before any run."""
    params = tmp_path / "p.toml"
    base = (Path(__file__).resolve().parents[2] / "materials" / "data" / "cusatis2011.toml").read_text()
    params.write_text(base + "\n[linear_softening]\n" + table)
    assert _strut("linear-softening", tmp_path, "o", "--params", str(params)) == 2
    err = capsys.readouterr().err
    assert field in err and "[linear_softening]" in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()


def test_an_override_of_an_undeclared_plugin_field_is_refused(plugin, tmp_path, capsys):
    assert _strut("csl", tmp_path, "o", "--set", "linear_softening.foo=1") == 2
    assert "foo" in capsys.readouterr().err


@pytest.fixture
def bad_plugins(tmp_path):
    """A distribution with a law whose module fails to import and one that takes the name of
    the built-in ``csl``."""
    root = tmp_path / "site"
    (root / "broken_pkg").mkdir(parents=True)
    (root / "broken_pkg" / "__init__.py").write_text("raise ImportError('a dependency is missing')\n")
    (root / "clash_pkg").mkdir()
    (root / "clash_pkg" / "__init__.py").write_text(
        "import materials\n\nclass Other(materials.Elastic):\n    pass\n\nclass NotALaw:\n    pass\n"
    )
    _distribution(
        root,
        "cslbench-bad-plugins",
        "[cslbench.laws]\nbroken = broken_pkg:Law\ncsl = clash_pkg:Other\nnot-a-law = clash_pkg:NotALaw\n",
    )
    sys.path.insert(0, str(root))
    registry.refresh()
    registry._said.clear()
    yield root
    sys.path.remove(str(root))
    for name in [m for m in sys.modules if m.startswith(("broken_pkg", "clash_pkg"))]:
        del sys.modules[name]
    registry.refresh()
    registry._said.clear()


def test_a_broken_or_clashing_plugin_leaves_the_built_ins_working(bad_plugins, tmp_path, capsys):
    """A plugin that cannot be imported, that registers a built-in's name, or whose class is not
    a law, is named in a warning; the built-in ``csl`` is still the built-in, ``cslbench laws``
    lists everything, and asking for a broken law by name is a clear error."""
    assert main(["laws"]) == 0
    out, err = capsys.readouterr()
    assert "broken_pkg:Law" in out and "cannot be loaded" in out
    assert "clash_pkg:Other ignored" in err and "a dependency is missing" in err
    assert "clash_pkg:NotALaw" in err and "subclass of materials.AbstractMaterial" in err
    assert registry.laws.get("csl") is materials.CSL
    assert _strut("csl", tmp_path, "ok") == 0
    capsys.readouterr()
    assert _strut("broken", tmp_path, "no") == 2
    lines = [line for line in capsys.readouterr().err.splitlines() if "warning" not in line]
    assert len(lines) == 1 and "'broken'" in lines[0] and "broken_pkg:Law" in lines[0], lines
    assert _strut("not-a-law", tmp_path, "no2") == 2
    assert "must be a subclass" in capsys.readouterr().err


def test_a_shape_in_the_old_group_is_still_read_with_a_warning(tmp_path, capsys):
    """The lattice shapes' group is ``cslbench.shapes``; a plugin that still registers in
    ``cslbench.specimens`` is read (a warning says where to move it), and one that takes a
    built-in's name there is ignored."""
    root = tmp_path / "site"
    _distribution(
        root,
        "cslbench-old-shapes",
        "[cslbench.specimens]\nsquat = cslbench.specimens.shapes:Prism\nprism = cslbench.specimens.shapes:Notched\n",
    )
    sys.path.insert(0, str(root))
    registry.refresh()
    registry._said.clear()
    try:
        from cslbench.specimens.shapes import Prism

        assert {"squat", "prism", "notched"} <= set(registry.shapes.names())
        assert registry.shapes.get("squat") is Prism and registry.shapes.get("prism") is Prism
        err = capsys.readouterr().err
        assert "'squat'" in err and "now cslbench.shapes" in err and "old group cslbench.specimens is ignored" in err
    finally:
        sys.path.remove(str(root))
        registry.refresh()
        registry._said.clear()


@pytest.fixture
def quantity_plugin(tmp_path):
    """The quantity of docs/calibration.md ("A quantity of your own"), as a reader would copy
    it, installed as a throwaway distribution."""
    code = re.search(r"```python\n# my_package/quantities.py\n(.*?)```", (DOCS / "calibration.md").read_text(), re.S)
    (tmp_path / "my_quantities").mkdir()
    (tmp_path / "my_quantities" / "__init__.py").write_text(code.group(1))
    _distribution(
        tmp_path,
        "cslbench-quantity-plugin",
        "[cslbench.quantities]\nsecant_modulus_at_peak = my_quantities:SecantModulusAtPeak\n",
    )
    sys.path.insert(0, str(tmp_path))
    registry.refresh()
    yield tmp_path
    sys.path.remove(str(tmp_path))
    sys.modules.pop("my_quantities", None)
    registry.refresh()


def test_a_plugin_quantity_is_a_quantity_of_any_targets_file(quantity_plugin):
    """Registered by another package, the docs' quantity is accepted by a targets file with the
    prism's run settings, measures sigma/eps at the peak row of rows with a closed form, and its
    forward-mode derivative is the quotient rule's; the docs' generated table lists it."""
    from cslbench.calibration.quantities import RunRows, measure
    from cslbench.calibration.targets import load_targets

    path = quantity_plugin / "t.toml"
    path.write_text(
        '[[target]]\nquantity = "secant_modulus_at_peak"\nvalue = 1e4\nmode = "tension"\nrate_per_s = 1e-3\n'
    )
    (target,), _ = load_targets(path)
    assert target.unit == "MPa" and target.runs()[0]["mode"] == "tension" and target.runs()[0]["rate"] == 1e-3
    eps = np.linspace(0.0, 4e-4, 41)
    sigma = 3e4 * eps * np.exp(-eps / 2e-4)  # peak at eps = 2e-4
    d_sigma, d_eps = (3.0 * sigma)[:, None], (0.5 * eps)[:, None]  # along one parameter
    zero = np.zeros_like(d_eps)
    cols = {"sigma_A_MPa": sigma, "gauge_strain": eps, "lateral_strain": 0 * eps}
    rows = RunRows(cols, {"sigma_A_MPa": d_sigma, "gauge_strain": d_eps, "lateral_strain": zero}, 1.0, 1.0)
    value, grad = measure("secant_modulus_at_peak", [rows], target)
    k = int(np.argmax(sigma))
    assert value == pytest.approx(sigma[k] / eps[k], rel=1e-12) and k == 20
    assert grad[0] == pytest.approx(value * (3.0 - 0.5), rel=1e-12)  # d(s/e) = (ds/s - de/e) s/e
    parameter_tables = _docs_hook()
    table = parameter_tables.on_page_markdown(f"x\n{parameter_tables.QUANTITIES_MARKER}\n", None, None, None)
    assert "| `secant_modulus_at_peak` | MPa | prism |" in table and "| `creep_compliance` | 1/MPa | strut |" in table
