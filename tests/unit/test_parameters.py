"""The parameter loader: the paper's values, derived E_c, and a clear error per bad field."""

import math

import numpy as np
import pytest

import materials
from materials.parameters import CSL_PARAMETERS, MS_PARAMETERS, load_parameters

PAPER_CSL = dict(
    alpha=0.25,
    E_a=300000.0,
    sigma_t=6.0,
    G_t=0.04,
    sigma_s=18.0,
    sigma_c=78.0,
    mu=0.6,
    c0=1e-5,
    c1=5e-2,
    kc_over_ec=0.01,
)
PAPER_MS = dict(q1c=1.7e-5, q2=3.2e-5, q3=0.9e-6, q4=3.5e-6, n=0.1, m=0.5, lambda0_days=1.0, age_at_loading_days=28.0)


def test_paper_values(paper):
    for k, v in PAPER_CSL.items():
        assert getattr(paper.csl, k) == v, k
    for k, v in PAPER_MS.items():
        assert getattr(paper.ms, k) == v, k
    assert paper.csl.sigma_s == 3 * paper.csl.sigma_t and paper.csl.sigma_c == 13 * paper.csl.sigma_t


def test_derived_mortar_modulus_matches_tangent_construction(paper):
    """E_c = 1/(J - t_ch dJ/dt) at t_ch = 90 s after loading at 28 days, with dJ/dt taken
    by a central difference of J (independent of the analytic rate)."""
    ms = paper.ms
    t0, tch = 28.0, 90.0 / 86400.0
    h = tch * 1e-4
    jdot = (materials.b3_compliance(t0 + tch + h, t0, ms) - materials.b3_compliance(t0 + tch - h, t0, ms)) / (2 * h)
    expected = 1.0 / (materials.b3_compliance(t0 + tch, t0, ms) - tch * jdot)
    assert paper.csl.E_c == pytest.approx(float(expected), rel=1e-6)
    assert 1 / paper.ms.q1c > paper.csl.E_c > 1 / (paper.ms.q1c + 10 * paper.ms.q2)
    e_star, eta = materials.maxwell_equivalent(180.0, ms)
    assert e_star == paper.csl.E_c
    assert eta == pytest.approx(86400.0 / float(jdot), rel=1e-6)


@pytest.mark.parametrize("t0", [7.0, 28.0, 365.0])
@pytest.mark.parametrize("dt", [1e-3, 1.0, 100.0, 1e4])
def test_q_quadrature_against_bazant_approximation(paper, t0, dt):
    """Bažant's approximate Q (B3, 1995) is stated to be within about 1 % of the integral."""
    q = float(materials.q_integral(t0 + dt, t0, paper.ms))
    assert float(materials.q_approx(t0 + dt, t0)) == pytest.approx(q, rel=1e-2)


def test_q_short_time_limit(paper):
    """For t - t0 << t0 the aging factor is constant: Q -> (λ0/t0)^m ln(1 + (t - t0)^n)."""
    t0, dt = 28.0, 1e-9
    q = float(materials.q_integral(t0 + dt, t0, paper.ms))
    assert q == pytest.approx(t0**-0.5 * math.log1p(dt**0.1), rel=1e-7)


def test_compliance_rate_is_derivative(paper):
    t0, t = 28.0, 40.0
    h = 1e-4
    fd = (materials.b3_compliance(t + h, t0, paper.ms) - materials.b3_compliance(t - h, t0, paper.ms)) / (2 * h)
    assert float(materials.b3_compliance_rate(t, t0, paper.ms)) == pytest.approx(float(fd), rel=1e-6)


def _write(tmp_path, csl, ms):
    lines = ["[csl]"] + [f"{k} = {v!r}" for k, v in csl.items()] + ["[ms]"] + [f"{k} = {v!r}" for k, v in ms.items()]
    f = tmp_path / "p.toml"
    f.write_text("\n".join(lines).replace("'", '"') + "\n")
    return f


def _tables(paper):
    csl = materials.parameters.module_to_dict(paper.csl)
    ms = materials.parameters.module_to_dict(paper.ms)
    return csl, ms


def test_roundtrip_file(paper, tmp_path):
    csl, ms = _tables(paper)
    ps = materials.load_parameters(_write(tmp_path, csl, ms))
    assert ps.csl == paper.csl and ps.E_c_source == "file"


@pytest.mark.parametrize("field", sorted(CSL_PARAMETERS) + sorted(MS_PARAMETERS))
@pytest.mark.parametrize("bad", [-1.0, float("nan"), "six"])
def test_bad_value_names_the_field(paper, tmp_path, field, bad):
    csl, ms = _tables(paper)
    table = csl if field in csl else ms
    if bad == -1.0 and field in ("c1", "kc_over_ec", "q2", "q3", "q4"):
        bad = -1e-3
    table[field] = bad
    f = _write(tmp_path, csl, ms)
    with pytest.raises(ValueError, match=field):
        materials.load_parameters(f)


@pytest.mark.parametrize("field, value", [("alpha", 1.5), ("n", 1.0), ("m", 1.2), ("long_strut_margin", 1.0)])
def test_upper_bounds(paper, tmp_path, field, value):
    csl, ms = _tables(paper)
    (csl if field in csl else ms)[field] = value
    with pytest.raises(ValueError, match=rf"{field} = .* outside the valid range"):
        materials.load_parameters(_write(tmp_path, csl, ms))


def test_structural_errors(paper, tmp_path):
    csl, ms = _tables(paper)
    with pytest.raises(ValueError, match="unknown field.*sigma_x"):
        materials.load_parameters(_write(tmp_path, {**csl, "sigma_x": 1.0}, ms))
    short = dict(csl)
    del short["G_t"]
    with pytest.raises(ValueError, match="missing.*G_t"):
        materials.load_parameters(_write(tmp_path, short, ms))
    with pytest.raises(ValueError, match="sigma_s"):
        materials.load_parameters(_write(tmp_path, {**csl, "sigma_s": 1.0}, ms))  # < mu sigma_t
    with pytest.raises(ValueError, match="beta"):
        materials.load_parameters(_write(tmp_path, {**csl, "beta": 0.01}, ms))
    with pytest.raises(ValueError, match="either E_c or E_c_from_ms_duration_s"):
        materials.load_parameters(_write(tmp_path, {**csl, "E_c_from_ms_duration_s": 180.0}, ms))
    with pytest.raises(ValueError, match="E_c_from_ms_duration_s"):
        no_ec = {k: v for k, v in csl.items() if k != "E_c"}
        materials.load_parameters(_write(tmp_path, {**no_ec, "E_c_from_ms_duration_s": -5.0}, ms))
    with pytest.raises(ValueError, match="params = .*: no such file"):
        materials.load_parameters(tmp_path / "missing.toml")
    (tmp_path / "broken.toml").write_text("[csl\nalpha = ")
    with pytest.raises(ValueError, match="not valid TOML"):
        materials.load_parameters(tmp_path / "broken.toml")


def test_overrides(paper):
    ps = materials.load_parameters(**{"csl.c1": 0.0, "E_c": 40000.0})
    assert ps.csl.c1 == 0.0 and ps.csl.E_c == 40000.0 and ps.E_c_source == "file"
    with pytest.raises(ValueError, match="alpha"):
        materials.load_parameters(alpha=0.0)
    # optional field: absent from the paper's file (refuse long struts), settable like any other
    assert materials.load_parameters().csl.long_strut_margin == 0.0
    ps = materials.parameter_set({"csl.long_strut_margin": 0.99})
    assert ps.csl.long_strut_margin == 0.99 and ps.to_dict()["csl"]["long_strut_margin"] == 0.99


def test_direct_construction_validates():
    good = materials.parameters.module_to_dict(materials.load_parameters().csl)
    with pytest.raises(ValueError, match="G_t = -0.5"):
        materials.CSLParameters(**{**good, "G_t": -0.5})


def test_strut_geometry_validation():
    with pytest.raises(ValueError, match="overlap"):
        materials.StrutGeometry.from_diameters(5.0, 6.0, 6.0)
    with pytest.raises(ValueError, match="d1"):
        materials.StrutGeometry.from_diameters(5.0, -1.0, 6.0)
    with pytest.raises(ValueError, match="area"):
        materials.StrutGeometry.from_diameters(10.0, 6.0, 6.0, area=0.0)
    g = materials.StrutGeometry.from_diameters(np.array([10.0, 12.0]), 6.0, np.array([6.0, 2.0]))
    np.testing.assert_allclose(np.asarray(g.l1), [5.0, 9.0])
    np.testing.assert_allclose(np.asarray(g.l_c), [4.0, 8.0])


def test_shipped_sets_by_name(tmp_path):
    """``cusatis2011`` is the default (as printed); ``cusatis2011-si`` differs in E_a and c0, and in
    the long-strut margin this reading needs (l_s shorter than the longest struts)."""
    import math

    from cslbench.cli import main

    printed = load_parameters()
    assert load_parameters("cusatis2011").to_dict()["csl"] == printed.to_dict()["csl"]
    si = load_parameters("cusatis2011-si")
    assert si.csl.E_a == 30000.0 and si.csl.c0 == 1e-2
    a, b = printed.to_dict(), si.to_dict()
    assert {k for k in a["csl"] if a["csl"][k] != b["csl"][k]} == {"E_a", "c0", "long_strut_margin"}
    assert a["ms"] == b["ms"]
    # through the command line: the rate factor of Eq 10 with c0 = 1e-2 mm/s, F = 1 + c1 asinh(l rate / c0)
    out = tmp_path / "si"
    assert (
        main(
            [
                "strut",
                "--law",
                "csl-rate",
                "--direction",
                "tension",
                "--rate",
                "1e-3",
                "--max-strain",
                "1e-3",
                "--strain-step",
                "1e-7",
                "--params",
                "cusatis2011-si",
                "--no-figure",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    import pandas as pd

    peak = pd.read_csv(out / "results.csv")["stress_N_MPa"].max()
    F = 1 + si.csl.c1 * math.asinh(10.0 * 1e-3 / si.csl.c0)
    assert peak == pytest.approx(F * si.csl.sigma_t, rel=2e-3)
