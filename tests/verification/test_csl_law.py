"""The CSL strut laws: bounds, unloading, fracture energy, rate scaling, c1 = 0 identity."""

import math

import equinox as eqx
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import char_lengths, rate_factor, run_strut, series_modulus, trapezoid
from hypothesis import assume, given
from hypothesis import strategies as st
from strategies import csl_parameters

import materials
from cslbench import protocols
from integrators.strut_control import as_traced

GEOM = dict(length=10.0, d1=6.0, d2=6.0)


def _geometry(l=10.0, d=6.0):
    return materials.StrutGeometry.from_diameters(l, d, d)


@st.composite
def strain_paths(draw, steps=40):
    """Random (steps, 3) strain paths with random positive time steps."""
    scale = draw(st.sampled_from([2e-5, 1e-4, 5e-4]))
    inc = draw(st.lists(st.tuples(*[st.floats(-1.0, 1.0)] * 3), min_size=steps, max_size=steps))
    dts = draw(st.lists(st.floats(1e-4, 10.0), min_size=steps, max_size=steps))
    return np.cumsum(np.array(inc) * scale, axis=0), np.array(dts)


@eqx.filter_jit
def _update(law, state, eps, t, dt, struts):
    return law.update(state, eps, t, dt, struts)


def _replay(law, path, dts, struts):
    """The law stepped along ``path`` (compiled once: its parameters traced, not static)."""
    law = as_traced(law)
    state = law.init_state(struts)
    out, t = [], 0.0
    for eps, dt in zip(path, dts):
        t += dt
        old = state
        stress, state = _update(law, state, jnp.asarray(eps)[None, :], jnp.asarray(t), jnp.asarray(dt), struts)
        out.append((old, stress, state, dt))
    return out


@given(csl_parameters(), strain_paths())
def test_effective_stress_stays_in_bounds(p, path_dt):
    path, dts = path_dt
    struts = _geometry()
    law = materials.RateCSL(p)
    E0 = series_modulus(10.0, 6.0, 6.0, p.E_a, p.E_c)
    assume(10.0 < 0.95 * min(char_lengths(E0, p)))
    for (old, stress, state, dt), strain in zip(_replay(law, path, dts, struts), path):
        strain = jnp.asarray(strain)[None, :]
        eps, s, c, omega = materials.effective.effective_strain(strain, p.alpha)
        # the state keeps the step's effective strain (compiled there, eager here: the last bit may differ)
        assert float(state.eps[0]) == pytest.approx(float(eps[0]), rel=4e-16, abs=1e-300)
        F = 1.0 + p.c1 * np.arcsinh(10.0 * abs(float(eps[0] - old.eps[0])) / dt / p.c0)
        K_t, K_s = materials.softening_moduli(E0, 10.0, p)
        K = materials.strength_slope(omega, K_t, K_s, p.K_c, p.alpha)
        s0 = materials.strength.strength_limit_sc(s, c, p)
        sb = float(materials.boundary(eps, F, s0, K, E0)[0])
        sigma = float(materials.effective.effective_stress(stress, p.alpha)[0])
        assert 0.0 <= sigma <= sb * (1 + 1e-12) + 1e-300
        assert sigma == pytest.approx(float(state.sigma[0]), rel=1e-12, abs=1e-300)
        # stress components are parallel to (ε_N, α ε_M, α ε_L) with the sign of ε_N
        assert np.sign(float(stress[0, 0])) in (0.0, np.sign(float(strain[0, 0])))


@pytest.mark.parametrize(
    "direction, comp, factor", [("tension", 0, 1.0), ("compression", 0, 1.0), ("shear", 1, "alpha")]
)
def test_unloading_slope_is_E0(paper, direction, comp, factor):
    p = paper.csl
    E0 = series_modulus(10.0, 6.0, 6.0, p.E_a, p.E_c)
    pr = protocols.cyclic(direction, 1e-3, [4e-4, 8e-4], unload_to=3.5e-4, alpha=p.alpha, strain_step=1e-6)
    df = run_strut(materials.CSL(p), pr)
    strain = df[f"strain_{'NML'[comp]}"].to_numpy()
    stress = df[f"stress_{'NML'[comp]}_MPa"].to_numpy()
    k = int(np.argmax(df["effective_strain"].to_numpy() >= 4e-4 - 1e-12))  # first peak
    assert df["effective_stress_MPa"].iloc[k] > 0
    # the first unloading step from the inelastic state
    slope = (stress[k + 1] - stress[k]) / (strain[k + 1] - strain[k])
    expected = E0 * (p.alpha if factor == "alpha" else 1.0)
    assert slope == pytest.approx(expected, rel=1e-9)
    # and the reloading branch is the same line until it meets the boundary again
    j = int(np.argmin(df["effective_strain"].to_numpy()[k:])) + k
    slope_re = (stress[j + 3] - stress[j + 1]) / (strain[j + 3] - strain[j + 1])
    assert slope_re == pytest.approx(expected, rel=1e-9)


def _fracture_energy_case(p, mode, l, d):
    E0 = series_modulus(l, d, d, p.E_a, p.E_c)
    l_t, l_s = char_lengths(E0, p)
    if mode == "tension":
        s0, K = p.sigma_t, 2 * E0 / (l_t / l - 1)
    else:
        s0, K = p.sigma_s / math.sqrt(p.alpha), (2 * p.alpha * E0 / (l_s / l - 1)) / p.alpha
    # far enough that the neglected tail, s0²/K e^{-K(ε-ε0)/s0}, is < 1e-7 relative
    end = s0 / E0 + 17.0 * s0 / K
    return end, end / 20000


def _snapback_length(p, d):
    """The strut length l* = min(l_t, l_s)(E0(l*)) between two particles of diameter d (mm),
    from below; E0 depends on l only through l_a/l, so the bound is found by bisection."""
    lo, hi = d * 1.001, 1e4
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if mid < min(char_lengths(series_modulus(mid, d, d, p.E_a, p.E_c), p)) else (lo, mid)
    return lo


@given(csl_parameters(), st.floats(0.05, 0.95), st.floats(2.0, 16.0), st.sampled_from(["tension", "shear"]))
def test_fracture_energy_identity(p, frac, d, mode):
    """l ∫σ dε over complete softening = G_t in pure tension (G_s in pure shear), for
    any strut length below the snap-back length."""
    # draw l as a fraction of the admissible range (d, min(l_t, l_s))
    lo = _snapback_length(p, d)
    assume(lo > d * 1.05)
    l = d * 1.001 + frac * (lo - d * 1.001)
    end, step = _fracture_energy_case(p, mode, l, d)
    pr = protocols.monotonic(mode, 1e-3, max_strain=end, alpha=p.alpha, strain_step=step)
    df = run_strut(materials.CSL(p), pr, length=l, d1=d, d2=d)
    if mode == "tension":
        energy = l * trapezoid(df["stress_N_MPa"], df["strain_N"])
        assert energy == pytest.approx(p.G_t, rel=1e-3)
    else:
        energy = l * trapezoid(df["stress_M_MPa"], df["strain_M"])
        assert energy == pytest.approx(p.G_s, rel=1e-3)


def test_fracture_energy_paper_tension(paper):
    p = paper.csl
    end, step = _fracture_energy_case(p, "tension", 10.0, 6.0)
    df = run_strut(
        materials.CSL(p), protocols.monotonic("tension", 1e-3, max_strain=end, alpha=p.alpha, strain_step=step)
    )
    assert 10.0 * trapezoid(df["stress_N_MPa"], df["strain_N"]) == pytest.approx(0.04, rel=1e-3)


@given(csl_parameters(), st.floats(-6.0, 1.0), st.sampled_from(["tension", "shear"]))
def test_peak_scales_by_F(p, log_rate, mode):
    rate = 10.0**log_rate
    E0 = series_modulus(10.0, 6.0, 6.0, p.E_a, p.E_c)
    assume(10.0 < 0.95 * min(char_lengths(E0, p)))
    F = rate_factor(rate, 10.0, p)
    s0 = p.sigma_t if mode == "tension" else p.sigma_s / math.sqrt(p.alpha)
    e_peak = F * s0 / E0
    h = e_peak / 400
    pr = protocols.monotonic(mode, rate, max_strain=3 * e_peak, alpha=p.alpha, strain_step=h)
    df = run_strut(materials.RateCSL(p), pr)
    k = int(np.argmax(df["effective_stress_MPa"].to_numpy()))
    peak = float(df["effective_stress_MPa"].iloc[k])
    assert F * s0 * (1 - 1.01 * E0 * h / (F * s0)) <= peak <= F * s0 * (1 + 1e-12)
    assert abs(float(df["effective_strain"].iloc[k]) - e_peak) <= 1.01 * h


@given(csl_parameters(c1=0.0), strain_paths())
def test_c1_zero_is_rate_independent_bit_for_bit(p, path_dt):
    path, dts = path_dt
    struts = _geometry()
    E0 = series_modulus(10.0, 6.0, 6.0, p.E_a, p.E_c)
    assume(10.0 < 0.95 * min(char_lengths(E0, p)))
    a = _replay(materials.CSL(p), path, dts, struts)
    b = _replay(materials.RateCSL(p), path, dts, struts)
    for (_, sa, sta, _), (_, sb, stb, _) in zip(a, b):
        assert np.array_equal(np.asarray(sa), np.asarray(sb))
        assert np.array_equal(np.asarray(sta.sigma), np.asarray(stb.sigma))


def test_c1_zero_bit_for_bit_through_the_integrator(paper):
    p = paper.csl
    p0 = materials.CSLParameters(**{**materials.parameters.module_to_dict(p), "c1": 0.0})
    pr = protocols.cyclic("tension-shear", 0.2, [2e-4, 6e-4], unload_to=1e-4, alpha=p.alpha)
    a = run_strut(materials.CSL(p0), pr)
    b = run_strut(materials.RateCSL(p0), pr)
    assert np.array_equal(
        a[["stress_N_MPa", "stress_M_MPa"]].to_numpy(), b[["stress_N_MPa", "stress_M_MPa"]].to_numpy()
    )


def test_rate_jump_reverses_softening(paper):
    """A 1000x rate increase on the descending branch raises the stress again (F jumps)."""
    p = paper.csl
    pr = protocols.rate_jump("tension", 1e-5, 1000.0, 1.5e-4, max_strain=6e-4, alpha=p.alpha, strain_step=1e-6)
    df = run_strut(materials.RateCSL(p), pr)
    eps = df["effective_strain"].to_numpy()
    sig = df["effective_stress_MPa"].to_numpy()
    k = int(np.argmax(eps >= 1.5e-4 - 1e-15))
    assert sig[k] < sig[k - 10]  # softening before the jump
    assert sig[k + 1] > sig[k]  # hardening after it...
    assert sig[k:].max() > 1.1 * sig[k]  # ...to a second peak
    E0 = series_modulus(10.0, 6.0, 6.0, p.E_a, p.E_c)
    F_fast = rate_factor(1e-2, 10.0, p)
    assert sig[k + 1] == pytest.approx(sig[k] + E0 * (eps[k + 1] - eps[k]), rel=1e-9)  # elastic reload
    assert sig.max() <= F_fast * p.sigma_t


def test_rate_raised_stress_is_lost_in_a_step_at_rest(paper):
    """F depends on the step's rate alone (Eq 10, no memory): a strut on its rate-raised
    boundary that does not move for one step (Δε = 0) falls onto the rate-independent
    boundary at once.  This is why ringing (rates passing through zero) lowers the rate
    law's lattice peaks (README "Known limit")."""
    p = paper.csl
    g = _geometry(l=10.0)
    dt, eps = 1.25e-5, 0.2 * 1.25e-5 * np.arange(1, 61)  # 0.2/s to 1.5e-4, past σ_t/E0
    fast, slow = materials.RateCSL(p), materials.CSL(p)
    s_fast, s_slow = fast.init_state(g), slow.init_state(g)
    for e in eps:
        strain = jnp.array([[e, 0.0, 0.0]])
        raised, s_fast = fast.update(s_fast, strain, 0.0, dt, g)
        static, s_slow = slow.update(s_slow, strain, 0.0, dt, g)
    assert float(raised[0, 0]) > 1.2 * float(static[0, 0])  # on the rate-raised boundary
    rest, _ = fast.update(s_fast, strain, 0.0, dt, g)
    # F = 1 at zero rate: the stress of the monotone rate-independent path at this strain
    assert float(rest[0, 0]) == pytest.approx(float(static[0, 0]), rel=1e-12)


def test_snapback_strut_is_refused(paper):
    p = paper.csl
    law = materials.CSL(p)
    E0 = series_modulus(40.0, 6.0, 6.0, p.E_a, p.E_c)
    l_s = char_lengths(E0, p)[1]
    assert l_s < 40.0
    with pytest.raises(ValueError, match="l_s"):
        law.init_state(_geometry(l=40.0))


def test_elastic_law(paper):
    p = paper.csl
    E0 = series_modulus(10.0, 6.0, 6.0, p.E_a, p.E_c)
    law = materials.Elastic(p)
    stress, _ = law.update((), jnp.array([[1e-4, 2e-4, -3e-4]]), 0.0, 1.0, _geometry())
    np.testing.assert_allclose(
        np.asarray(stress[0]), [E0 * 1e-4, p.alpha * E0 * 2e-4, -p.alpha * E0 * 3e-4], rtol=1e-13
    )


def test_crack_opening_carries_the_fracture_energy(paper):
    """w = l(ε_N - σ_N/E0) in pure tension; the cohesive law σ(w) encloses G_t:
    ∫σ dw = l∫σ dε - l∫σ dσ/E0 = G_t, since σ returns to zero."""
    p = paper.csl
    end, step = _fracture_energy_case(p, "tension", 10.0, 6.0)
    law = materials.CSL(p)
    df = run_strut(law, protocols.monotonic("tension", 1e-3, max_strain=end, alpha=p.alpha, strain_step=step))
    struts = _geometry()
    k = np.asarray(law.elastic_stiffness(struts))
    strain = df[["strain_N", "strain_M", "strain_L"]].to_numpy()
    stress = df[["stress_N_MPa", "stress_M_MPa", "stress_L_MPa"]].to_numpy()
    w = np.asarray(materials.crack_opening(strain, stress, k, 10.0))
    assert np.max(w[df["effective_strain"] <= p.sigma_t / k[0, 0]]) < 1e-12  # no opening before the peak
    assert np.all(np.diff(w) >= -1e-15)  # monotone opening
    assert trapezoid(df["stress_N_MPa"], w) == pytest.approx(p.G_t, rel=1e-3)


def _with_margin(p, m):
    return materials.CSLParameters(**{**materials.parameters.module_to_dict(p), "long_strut_margin": m})


def _reduction(E0, l, p, m):
    """r = min(1, √(m l_t/l), √(m l_s/l)) in plain floats (docs/equations.md, Rate-independent CSL, LDPM)."""
    l_t, l_s = char_lengths(E0, p)
    return min(1.0, math.sqrt(m * l_t / l), math.sqrt(m * l_s / l))


@given(csl_parameters(), st.floats(1.01, 4.0), st.floats(0.3, 0.99), st.sampled_from(["tension", "shear"]))
def test_long_strut_with_reduced_strength_keeps_the_fracture_energy(p, over, m, mode):
    """A strut 1.01-4 times its snap-back length, with long_strut_margin m: the peak is r σ_t
    (r σ_s/√α in shear, effective stress) and l ∫σ dε still equals G_t (G_s), since the
    reduction lengthens l_t, l_s by 1/r² to at least l/m."""
    d = 6.0
    lo = _snapback_length(p, d)
    assume(lo < 2e3)
    l = over * lo
    E0 = series_modulus(l, d, d, p.E_a, p.E_c)
    r = _reduction(E0, l, p, m)
    assert r < 1.0
    l_t, l_s = char_lengths(E0, p)
    if mode == "tension":
        s0, K, G = r * p.sigma_t, 2 * E0 / (l_t / (r * r * l) - 1), p.G_t
    else:
        s0, K, G = r * p.sigma_s / math.sqrt(p.alpha), 2 * E0 / (l_s / (r * r * l) - 1), p.G_s
    end = s0 / E0 + 17.0 * s0 / K
    step = end / 20000
    pr = protocols.monotonic(mode, 1e-3, max_strain=end, alpha=p.alpha, strain_step=step)
    law = materials.CSL(_with_margin(p, m))
    df = run_strut(law, pr, length=l, d1=d, d2=d)
    peak = float(df["effective_stress_MPa"].max())
    assert s0 * (1 - 1.01 * E0 * step / s0) <= peak <= s0 * (1 + 1e-12)
    comp = "N" if mode == "tension" else "M"
    assert l * trapezoid(df[f"stress_{comp}_MPa"], df[f"strain_{comp}"]) == pytest.approx(G, rel=1e-3)
    with pytest.raises(ValueError, match="long_strut_margin"):  # without the margin: refused
        materials.CSL(p).init_state(_geometry(l=l, d=d))


@given(csl_parameters(), strain_paths())
def test_margin_leaves_short_struts_bit_for_bit(p, path_dt):
    """r = 1 exactly for struts shorter than m·min(l_t, l_s): the same stresses as without."""
    path, dts = path_dt
    E0 = series_modulus(10.0, 6.0, 6.0, p.E_a, p.E_c)
    assume(10.0 < 0.95 * 0.99 * min(char_lengths(E0, p)))
    for law in (materials.CSL, materials.RateCSL):
        a = _replay(law(p), path, dts, _geometry())
        b = _replay(law(_with_margin(p, 0.99)), path, dts, _geometry())
        for (_, sa, sta, _), (_, sb, stb, _) in zip(a, b):
            assert np.array_equal(np.asarray(sa), np.asarray(sb))
            assert np.array_equal(np.asarray(sta.sigma), np.asarray(stb.sigma))


def test_creep_laws_reduce_long_struts_too(paper):
    """Maxwell and MS refuse a 40 mm strut without the margin; with m = 0.99, fast tension
    peaks at F r σ_t (r from each law's own modulus; creep over 1.3e-4 s is negligible)."""
    from materials.ms import MS

    m, l, rate, end = 0.99, 40.0, 3.0, 4e-4
    ps = materials.parameter_set({"csl.long_strut_margin": m})
    pr = protocols.constant_rate("tension", end / rate, end, alpha=paper.csl.alpha, strain_step=end / 2000)

    def laws(s):
        return materials.Maxwell.from_ms(s, end / rate), MS.from_parameters(s, (end / rate / 100, end / rate))

    for refusing in laws(paper):
        with pytest.raises(ValueError, match="l_s"):
            refusing.init_state(_geometry(l=l))
    maxwell, ms = laws(ps)
    for law, E_c in ((maxwell, maxwell.E_star), (ms, 1.0 / paper.ms.q1c)):
        E = series_modulus(l, 6.0, 6.0, paper.csl.E_a, E_c)
        r = _reduction(E, l, paper.csl, m)
        assert r < 0.9
        df = run_strut(law, pr, length=l)
        peak = float(df["effective_stress_MPa"].max())
        assert peak == pytest.approx(rate_factor(rate, l, paper.csl) * r * paper.csl.sigma_t, rel=1e-2)
