"""A targets file: every problem refused with the file, the target and the field named."""

import dataclasses

import numpy as np
import pytest

from cslbench.calibration import check_free
from cslbench.calibration.targets import load_targets


def _write(tmp_path, text):
    p = tmp_path / "targets.toml"
    p.write_text(text)
    return p


GOOD = '[[target]]\nquantity = "strength"\nvalue = 22.0\ntolerance = 0.03\n'


def test_a_good_file_loads_with_its_defaults(tmp_path):
    (t,), bounds = load_targets(_write(tmp_path, GOOD + '[bounds]\n"csl.G_s" = [0.05, 2.0]\n'))
    assert (t.quantity, t.value, t.tolerance, t.weight, t.mode, t.rate_per_s) == (
        "strength", 22.0, 0.03, 1.0, "compression", 3.3e-5
    )  # fmt: skip
    assert bounds == {"csl.G_s": (0.05, 2.0)}
    assert t.runs()[0]["integrator"] == "quasistatic"


def test_notched_targets_default_to_the_papers_slow_rate(tmp_path):
    (t,), _ = load_targets(_write(tmp_path, '[[target]]\nquantity = "work_of_fracture_N_per_m"\nvalue = 47.5\n'))
    assert t.runs()[0]["specimen"] == "notched" and t.runs()[0]["mode"] == "tension"
    assert t.rate_per_s == pytest.approx(1e-4 / 100.0)
    assert t.runs()[0]["stop_fraction"] == 0.01  # the complete separation
    assert t.runs()[0]["control"] == "opening"


def test_dif_has_two_runs(tmp_path):
    text = '[[target]]\nquantity = "dif"\nvalue = 1.4\nrate_per_s = 10.0\nreference_rate_per_s = 1e-5\n'
    (t,), _ = load_targets(_write(tmp_path, text))
    assert [r["rate"] for r in t.runs()] == [10.0, 1e-5]


@pytest.mark.parametrize(
    "text, message",
    [
        ('[[target]]\nquantity = "toughness"\nvalue = 1.0\n', r"quantity = 'toughness' must be one of"),
        ('[[target]]\nquantity = "strength"\n', r"target 1: missing field 'value'"),
        (GOOD + 'colour = "red"\n', r"unknown field\(s\) \['colour'\]"),
        ('[[target]]\nquantity = "strength"\nvalue = -3.0\n', r"value = -3.0 must lie in \[0.1, 300\]"),
        # goals outside the quantity's physical range: a typo or a unit slip
        ('[[target]]\nquantity = "strength"\nmode = "tension"\nvalue = 1e6\n', r"value = 1000000.0 must lie in"),
        ('[[target]]\nquantity = "poisson"\nvalue = 0.7\n', r"value = 0.7 must lie in \[0, 0.5\]"),
        (
            '[[target]]\nquantity = "work_of_fracture_N_per_m"\nvalue = 0.047\n',
            r"value = 0.047 must lie in \[1, 1000\]",
        ),
        ('[[target]]\nquantity = "modulus"\nvalue = true\n', r"value = True must be a finite number"),
        ('[[target]]\nquantity = "dif"\nvalue = 1.4\n', r"the DIF is 1 by construction"),  # both rates default
        # two targets a report could not tell apart
        (GOOD + GOOD, r"targets 1 and 2 measure the same strength on the same runs"),
        (
            GOOD + 'name = "a"\n' + GOOD.replace("strength", "modulus").replace("22.0", "3e4") + 'name = "a"\n',
            r"two targets are named 'a'",
        ),
        ('[[target]]\nquantity = "strength"\nvalue = 22.0\ntolerance = 1.5\n', r"tolerance = 1.5 must lie in"),
        ('[[target]]\nquantity = "strength"\nvalue = 22.0\nweight = 0\n', r"weight = 0 must lie in"),
        ('[[target]]\nquantity = "strength"\nvalue = 22.0\nmode = "shear"\n', r"mode = 'shear' must be"),
        ('[[target]]\nquantity = "strength"\nvalue = 22.0\nrate_per_s = 1e9\n', r"rate_per_s = 1000000000.0 must"),
        (GOOD + "reference_rate_per_s = 1e-5\n", r"reference_rate_per_s belongs to quantity 'dif' only"),
        (GOOD + 'integrator = "strut-control"\n', r"integrator = 'strut-control' must be one of"),
        (GOOD + 'law = "nope"\n', r"law"),
        ('[[target]]\nquantity = "notched_peak_load_N"\nvalue = 5000.0\nmode = "compression"\n', r"in tension"),
        (GOOD + '[bounds]\n"csl.G_s" = [2.0, 1.0]\n', r"\[bounds\] csl.G_s = \[2.0, 1.0\] must be"),
        ("[target]\n", r"no \[\[target\]\] table"),
        (GOOD + "[extra]\n", r"unknown table\(s\) \['extra'\]"),
        ("[[target\n", r"is not valid TOML"),
        (GOOD + 'control = "opening"\n', r"control belongs to the notched quantities only"),
        (GOOD + "seeds = [0, 2, 0]\n", r"target 1 \(strength\): seeds = \[0, 2, 0\] repeats seed 0"),
        (GOOD + "seeds = []\n", r"seeds = \[\] names no seed"),
        (GOOD + 'seeds = "0,1"\n', r"seeds = '0,1' must be a list of integers"),
        ('[[target]]\nquantity = "work_of_fracture_N_per_m"\nvalue = 47.5\ncontrol = "crack"\n', r"control = 'crack'"),
        (
            '[[target]]\nquantity = "work_of_fracture_N_per_m"\nvalue = 47.5\nintegrator = "dynamic-relaxation"\n',
            r"control = 'opening' \(the notched targets' default\) needs a load-stepping integrator",
        ),
    ],
)
def test_bad_targets_are_refused_before_any_run(tmp_path, text, message):
    with pytest.raises(ValueError, match=message):
        load_targets(_write(tmp_path, text))


def test_missing_file_is_named(tmp_path):
    with pytest.raises(ValueError, match=r"no such file"):
        load_targets(tmp_path / "nope.toml")


@pytest.mark.parametrize(
    "names, message",
    [
        ("G_s", r"'G_s' is not a free-able parameter \(did you mean 'csl.G_s'\?\)"),
        ("csl.long_strut_margin", r"static: it picks a code path"),
        ("ms.q9", r"the free-able fields of \[ms\]: \['ms.q1c', 'ms.q2'"),
        ("steel.E", r"no law declares a table \[steel\]; the tables: \['csl', 'ms'\]"),
        ("csl.G_s,csl.G_s", r"names a parameter twice"),
        ("", r"names no parameter"),
    ],
)
def test_bad_free_names_are_refused(names, message):
    with pytest.raises(ValueError, match=message):
        check_free(names)


def test_freeable_names_are_every_declared_leaf():
    """Every field of [csl] and [ms] is declared exactly once (no field without a declaration,
    no declaration without a field), and every one that is a pytree leaf can be freed."""
    import dataclasses

    import materials
    from cslbench.calibration import FREEABLE
    from materials.parameters import CSL_PARAMETERS, MS_PARAMETERS

    for cls, declared, section in (
        (materials.CSLParameters, CSL_PARAMETERS, "csl"),
        (materials.MSParameters, MS_PARAMETERS, "ms"),
    ):
        fields = dataclasses.fields(cls)
        assert [f.name for f in fields] == list(declared)
        leaves = [f"{section}.{f.name}" for f in fields if not f.metadata.get("static", False)]
        assert [n for n in FREEABLE if n.startswith(f"{section}.")] == leaves
        assert all(p.unit and p.description for p in declared.values())
    assert "csl.long_strut_margin" not in FREEABLE and CSL_PARAMETERS["long_strut_margin"].static


def test_any_section_can_be_set_and_read_back():
    import materials
    from cslbench.calibration import values, with_values

    ps = materials.load_parameters()
    names = ["ms.q2", "csl.G_s", "ms.q4"]
    new = with_values(ps, names, [3e-5, 0.3, 4e-6])
    np.testing.assert_array_equal(values(new, names), [3e-5, 0.3, 4e-6])
    assert new.ms.q3 == ps.ms.q3 and new.csl.sigma_t == ps.csl.sigma_t
    with pytest.raises(ValueError, match=r"n = 1.5 is outside the valid range \(0, 1\)"):
        with_values(ps, ["ms.n"], [1.5])
    plugin = dataclasses.replace(ps, extra={"linear_softening": {"sigma_peak": 4.0, "eps_final": 2e-3}})
    moved = with_values(plugin, ["linear_softening.sigma_peak"], [5.0])
    assert moved.extra["linear_softening"] == {"sigma_peak": 5.0, "eps_final": 2e-3}
    assert plugin.extra["linear_softening"]["sigma_peak"] == 4.0  # the set it came from is unchanged


def test_with_values_takes_one_value_per_name():
    import materials
    from cslbench.calibration import values, with_values

    ps = materials.load_parameters()
    with pytest.raises(ValueError, match="one value per name, each name once"):
        with_values(ps, ["csl.G_s", "csl.c0"], [1.0])
    with pytest.raises(ValueError, match="one value per name, each name once"):
        with_values(ps, ["csl.G_s", "csl.G_s"], [1.0, 2.0])
    with pytest.raises(TypeError, match="not a string"):
        values(ps, "csl.G_s,ms.q1c")
