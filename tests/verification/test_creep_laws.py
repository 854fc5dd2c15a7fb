"""Creep laws (Maxwell, MS) against B3, superposition, relaxation, and their limits."""

import math

import numpy as np
import pytest
from helpers import run_strut
from scipy import integrate

import materials
from cslbench import protocols
from materials.ms import MS

DAY = 86400.0
L, D = 10.0, 6.0  # default strut: l = 10 mm, l_a = 6 mm, l_c = 4 mm
LA, LC = D, L - D


def q_reference(t, t0, ms):
    """Q(t, t0) by scipy quad in the log of the time since loading, v = ln(τ - t0), where
    the integrand is smooth; below τ - t0 = δ the aging factor is constant to O(δ/t0) and
    that part is ln(1 + δ^n)(λ0/t0)^m (independent of materials.compliance)."""
    lam, n, m = ms.lambda0_days, ms.n, ms.m
    delta = 1e-12 * lam

    def f(v):
        d = math.exp(v) / lam
        return (lam / (t0 + lam * d)) ** m * n * d**n / (1.0 + d**n)

    body = integrate.quad(f, math.log(delta), math.log(t - t0), epsabs=0, epsrel=1e-12, limit=400)[0]
    return body + (lam / t0) ** m * math.log1p((delta / lam) ** n)


def b3_strut(t_after, t0, ps, scale=1.0):
    """ε/σ of a strut under constant stress from age t0 (docs/equations.md, Microprestress–Solidification creep), 1/MPa."""
    ms, c = ps.ms, ps.csl
    q = np.array([q_reference(t0 + t, t0, ms) for t in t_after])
    creep = ms.q2 * q + ms.q3 * np.log1p((t_after / ms.lambda0_days) ** ms.n) + ms.q4 * np.log((t0 + t_after) / t0)
    return scale * ((LA / c.E_a + LC * ms.q1c) / L + LC / L * creep)


def _creep(ps, t0, solver, duration_d=1e4, per_decade=20, stress=2.0, component="N"):
    pr = protocols.creep(stress, duration_d * DAY, per_decade=per_decade, component=component)
    law = MS.from_parameters(
        ps, (protocols.DEFAULT_CREEP_START_S, duration_d * DAY), solver=solver, age_at_loading_days=t0
    )
    df = run_strut(law, pr)
    return df.iloc[2:], law


@pytest.mark.parametrize(
    "t0, solver, per_decade",
    [
        (7.0, "exponential", 20),
        (28.0, "exponential", 20),
        (365.0, "exponential", 20),
        # the diffrax reference against B3 over 10^4 days: slow; by default it is held to the
        # exponential solver over 100 days (test_solvers_agree)
        pytest.param(7.0, "diffrax", 6, marks=pytest.mark.slow),
        pytest.param(28.0, "diffrax", 6, marks=pytest.mark.slow),
        pytest.param(365.0, "diffrax", 6, marks=pytest.mark.slow),
    ],
)
def test_creep_matches_b3(paper, t0, solver, per_decade):
    df, law = _creep(paper, t0, solver, per_decade=per_decade)
    t = df["time_s"].to_numpy() / DAY
    assert t[0] == pytest.approx(1e-6) and t[-1] == pytest.approx(1e4)
    ratio = df["strain_N"].to_numpy() / 2.0 / b3_strut(t, t0, paper)
    assert np.max(np.abs(ratio - 1)) < 0.01, np.max(np.abs(ratio - 1))
    np.testing.assert_allclose(df["stress_N_MPa"], 2.0, rtol=1e-9)


def test_solvers_agree(paper):
    a, _ = _creep(paper, 28.0, "exponential", duration_d=100.0, per_decade=6)
    b, _ = _creep(paper, 28.0, "diffrax", duration_d=100.0, per_decade=6)
    rel = np.max(np.abs(a["strain_N"].to_numpy() / b["strain_N"].to_numpy() - 1))
    assert rel < 1e-3


def test_shear_creep_is_scaled_by_one_over_alpha(paper):
    df, _ = _creep(paper, 28.0, "exponential", duration_d=1e3, per_decade=10, component="M")
    t = df["time_s"].to_numpy() / DAY
    ratio = df["strain_M"].to_numpy() / 2.0 / b3_strut(t, 28.0, paper, scale=1 / paper.csl.alpha)
    assert np.max(np.abs(ratio - 1)) < 0.01


def test_younger_concrete_creeps_more(paper):
    finals = [
        _creep(paper, t0, "exponential", duration_d=1e3, per_decade=5)[0]["strain_N"].iloc[-1]
        for t0 in (7.0, 28.0, 365.0)
    ]
    assert finals[0] > finals[1] > finals[2]


def test_linear_superposition(paper):
    """σ1 from loading, + σ2 from 10 days later: strain = sum of the two single runs."""
    t_step, end = 10.0 * DAY, 1e3 * DAY
    times = np.concatenate(
        [
            [0.0, 1e-4],
            np.logspace(np.log10(0.0864), np.log10(t_step), 30)[:-1],
            [t_step, t_step + 1e-4],
            t_step + np.logspace(np.log10(0.0864), np.log10(end - t_step), 30),
        ]
    )

    def hist(s1, s2):
        v = np.zeros((times.size, 3))
        v[1:, 0] = s1
        v[times > t_step, 0] += s2
        v[times > t_step + 5e-5, 0] = s1 + s2
        return protocols.history(times, v, ("stress", "strain", "strain"), steps_per_segment=1)

    law = MS.from_parameters(paper, (1e-4, end))
    both = run_strut(law, hist(1.5, 2.5))["strain_N"].to_numpy()
    one = run_strut(law, hist(1.5, 0.0))["strain_N"].to_numpy()
    two = run_strut(law, hist(0.0, 2.5))["strain_N"].to_numpy()
    np.testing.assert_allclose(both, one + two, rtol=1e-9, atol=1e-15)
    assert two[-1] > 0 and np.all(two[times <= t_step] == 0)


def test_ms_relaxation_is_monotone(paper):
    pr = protocols.relaxation(1e-5, 1e3 * DAY, per_decade=10)
    law = MS.from_parameters(paper, (protocols.DEFAULT_CREEP_START_S, 1e3 * DAY))
    s = run_strut(law, pr)["stress_N_MPa"].to_numpy()[1:]
    assert np.all(np.diff(s) < 0) and s[-1] > 0
    # at the end of the ramp the response is (almost) instantaneous: 1/q1 ε
    E1 = L / (LA / paper.csl.E_a + LC * paper.ms.q1c)
    assert s[0] == pytest.approx(E1 * 1e-5, rel=0.05)


def test_maxwell_relaxation_is_exact_exponential(paper):
    law = materials.Maxwell.from_ms(paper, 1.8)
    struts = materials.StrutGeometry.from_diameters(L, D, D)
    E, tau = (float(np.asarray(a)[0]) for a in law.modulus_and_time(struts))
    pr = protocols.relaxation(2e-5, 20 * tau, start_s=1e-3 * tau, ramp_s=1e-9 * tau, per_decade=10)
    df = run_strut(law, pr)
    t = df["time_s"].to_numpy()[2:] - pr.time[1]
    # after the (elastic-in-the-limit) ramp: σ = σ_ramp e^{-t/τ}
    s_ramp = float(df["stress_N_MPa"].iloc[1])
    assert s_ramp == pytest.approx(E * 2e-5, rel=1e-8)
    np.testing.assert_allclose(df["stress_N_MPa"].to_numpy()[2:], s_ramp * np.exp(-t / tau), rtol=1e-9)


def test_maxwell_with_infinite_tau_is_rate_csl(paper):
    p = paper.csl
    law = materials.Maxwell(p, p.E_c, 1e300)
    pr = protocols.cyclic("tension-shear", 3.3e-3, [2e-4, 6e-4], unload_to=5e-5, alpha=p.alpha)
    a = run_strut(law, pr)[["stress_N_MPa", "stress_M_MPa"]].to_numpy()
    b = run_strut(materials.RateCSL(p), pr)[["stress_N_MPa", "stress_M_MPa"]].to_numpy()
    np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12)


def test_ms_fast_loading_approaches_instantaneous_compliance(paper):
    """The faster the load, the closer the secant modulus to 1/q1; the remaining creep
    share matches the B3 ramp estimate (q2, q3 terms at the ramp's mean time)."""
    E1 = L / (LA / paper.csl.E_a + LC * paper.ms.q1c)
    gaps = []
    for t_load in (1e-1, 1e-3, 1e-5):
        pr = protocols.constant_rate("tension", t_load, 3e-5, alpha=paper.csl.alpha, strain_step=1e-6)
        law = MS.from_parameters(paper, (t_load / 30, t_load))
        df = run_strut(law, pr)
        secant = df["stress_N_MPa"].iloc[-1] / df["strain_N"].iloc[-1]
        gaps.append(1 - secant / E1)
    assert all(g > 0 for g in gaps) and gaps[0] > gaps[1] > gaps[2]
    assert gaps[2] < 0.03


def maxwell_vs_ms(paper, t_load):
    """Relative difference of the effective stress, Maxwell (tangent to the MS compliance
    at t_load/2) against the full MS law, on constant-rate compression lasting t_load."""
    pr = protocols.constant_rate("compression", t_load, 1.2e-3, alpha=paper.csl.alpha, strain_step=1e-5)
    ms = run_strut(MS.from_parameters(paper, (t_load / 200, t_load)), pr)["effective_stress_MPa"].to_numpy()[1:]
    mx = run_strut(materials.Maxwell.from_ms(paper, t_load), pr)["effective_stress_MPa"].to_numpy()[1:]
    return np.abs(mx - ms) / ms, mx.max() / ms.max() - 1


def test_maxwell_close_to_ms_for_dilger_durations(paper):
    """Measured (README): max difference 3.4/2.4/1.8 % for 180/1.8/0.03 s (at the first
    steps, where a tangent Maxwell compliance is worst), mean 0.6/0.5/0.3 %, at the end
    0.03-0.05 %; and the approximation improves as the event gets shorter."""
    means = []
    for t_load in (180.0, 1.8, 0.03):
        rel, peak = maxwell_vs_ms(paper, t_load)
        assert rel[-1] < 2e-3 and abs(peak) < 2e-3
        assert rel.mean() < 1e-2 and rel.max() < 5e-2
        means.append(rel.mean())
    assert means[0] > means[1] > means[2]


def test_bad_creep_inputs(paper):
    with pytest.raises(ValueError, match="age_at_loading_days"):
        MS.from_parameters(paper, age_at_loading_days=0.0)
    with pytest.raises(ValueError, match="solver"):
        MS.from_parameters(paper, solver="euler")
    law = MS.from_parameters(paper, (1.0, 10.0 * DAY))
    with pytest.raises(ValueError, match="chain covers times up to"):
        run_strut(law, protocols.creep(1.0, 100.0 * DAY))
    with pytest.raises(ValueError, match="T_K"):
        materials.Environment(np.array([0.0, 1.0]), np.array([293.0, 500.0]), np.array([1.0, 1.0]))
    with pytest.raises(ValueError, match="h = "):
        materials.Environment(np.array([0.0, 1.0]), np.array([293.0, 293.0]), np.array([1.0, 1.2]))
    with pytest.raises(ValueError, match="stress_MPa"):
        protocols.creep(0.0, DAY)
    with pytest.raises(ValueError, match="duration_s"):
        protocols.relaxation(1e-4, -1.0)
    with pytest.raises(ValueError, match="E_star"):
        materials.Maxwell(paper.csl, -1.0, 1.0)


def test_environment_source_by_hand():
    env = materials.Environment(np.array([0.0, 10.0, 20.0]), np.array([293.0, 303.0, 303.0]), np.array([1.0, 0.8, 0.8]))
    t = 5.0
    T, h, T_dot, h_dot = 298.0, 0.9, 1.0, -0.02
    assert float(env.source(t)) == pytest.approx(abs(T_dot * math.log(h) + T * h_dot / h), rel=1e-12)
    assert float(env.source(15.0)) == 0.0 and float(env.source(25.0)) == 0.0


def test_drying_raises_microprestress_and_flow():
    """A humidity drop after loading feeds the microprestress (Eq 20), so the strut creeps
    more than at constant h = 1 (the Pickett effect of MS theory); k1 = 0.5 MPa/K makes it
    large.  The exponential algorithm (source frozen per step) follows the diffrax one."""
    ps = materials.load_parameters(**{"ms.k1": 0.5})
    dry = materials.Environment(np.array([28.0, 38.0]), np.array([293.15, 293.15]), np.array([1.0, 0.6]))
    pr = protocols.creep(2.0, 100.0 * DAY, per_decade=6)
    final = {}
    for solver in ("exponential", "diffrax"):
        build = lambda env: MS.from_parameters(
            ps, (protocols.DEFAULT_CREEP_START_S, 100 * DAY), solver=solver, environment=env
        )
        wet = run_strut(build(None), pr)["strain_N"].to_numpy()[1:]
        drying = run_strut(build(dry), pr)["strain_N"].to_numpy()[1:]
        assert drying[-1] > wet[-1] * 1.01
        early = pr.time[1:] < 0.1 * DAY  # before any drying has acted the two agree
        np.testing.assert_allclose(drying[early], wet[early], rtol=1e-6)
        final[solver] = drying[-1]
    assert final["exponential"] == pytest.approx(final["diffrax"], rel=2e-3)
