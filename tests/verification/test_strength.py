"""σ0(ω), K(ω), σ_b and F: corner values, continuity, and the stress-space shapes."""

import math
import sys

import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from strategies import csl_parameters

import materials
from materials.strength import strength_slope

HALF_PI = math.pi / 2


@given(csl_parameters())
def test_corner_values(p):
    s0 = np.asarray(materials.strength_limit(jnp.array([HALF_PI, 0.0, -HALF_PI]), p))
    np.testing.assert_allclose(s0, [p.sigma_t, p.sigma_s / math.sqrt(p.alpha), p.sigma_c], rtol=1e-12)


def test_paper_corners(paper):
    p = paper.csl
    s0 = np.asarray(materials.strength_limit(jnp.array([HALF_PI, 0.0, -HALF_PI]), p))
    np.testing.assert_allclose(s0, [6.0, 36.0, 78.0], rtol=1e-12)


def _special_angles(p):
    """Where a branch changes: ω = 0, the zero of the hyperbola's denominator on both
    sides (tan²ω = α/μ²), and the hyperbola/cut-off intersection."""
    w = math.atan(math.sqrt(p.alpha) / p.mu)
    grid = np.linspace(-HALF_PI, 0, 20001)
    diff = np.asarray(materials.strength.strength_limit_sc(np.sin(grid), np.cos(grid), p)) - np.asarray(
        materials.strength._cutoff(np.sin(grid), np.cos(grid), p)
    )
    return [0.0, w, -w, float(grid[np.argmax(diff < 0)])]


@given(csl_parameters(), st.floats(-HALF_PI + 1e-6, HALF_PI - 1e-6))
def test_sigma0_and_K_continuous(p, omega):
    h = 1e-8
    for w in [omega, *_special_angles(p)]:
        s = np.asarray(materials.strength_limit(jnp.array([w - h, w + h]), p))
        assert abs(s[1] - s[0]) <= 1e-5 * s.max(), (w, s)
        k = np.asarray(strength_slope(jnp.array([w - h, w + h]), 1.0e4, 2.0e4, 500.0, p.alpha))
        assert abs(k[1] - k[0]) <= 1e-5 * np.abs(k).max()


@given(csl_parameters(), st.floats(-HALF_PI, HALF_PI))
def test_domain_is_hyperbola_intersect_cutoff(p, omega):
    """In the (σ_N, σ_T) plane with σ_N = σ0 sin ω, σ_T = √α σ0 cos ω, the boundary lies
    on the hyperbola σ_T² = μ²[(σ_N - σ_t - σ_a)² - σ_a²] (Eq 5 rewritten) or on the
    cut-off ellipse σ_N² + σ_T²/β = σ_c² (Eq 6), and inside the other."""
    s0 = float(materials.strength_limit(omega, p))
    sn, stt = s0 * math.sin(omega), math.sqrt(p.alpha) * s0 * math.cos(omega)
    sa = 0.5 * p.sigma_t * ((p.sigma_s / (p.mu * p.sigma_t)) ** 2 - 1)
    hyper = stt**2 - p.mu**2 * ((sn - p.sigma_t - sa) ** 2 - sa**2)  # < 0 inside
    ellipse = sn**2 + stt**2 / p.beta - p.sigma_c**2  # < 0 inside
    scale = p.sigma_c**2
    on_h, on_e = abs(hyper) <= 1e-9 * scale, abs(ellipse) <= 1e-9 * scale
    assert on_h or on_e
    if omega >= 0:
        assert on_h
    else:
        assert hyper <= 1e-9 * scale and ellipse <= 1e-9 * scale


def test_slope_corners():
    k = np.asarray(strength_slope(jnp.array([HALF_PI, 0.0, -HALF_PI]), 3.0, 5.0, 7.0, 0.25))
    np.testing.assert_allclose(k, [-3.0, -20.0, 7.0])


def test_rate_factor_and_boundary():
    assert float(materials.rate_factor(0.0, 10.0, 1e-5, 0.05)) == 1.0
    np.testing.assert_allclose(
        float(materials.rate_factor(-2.0, 10.0, 1e-5, 0.05)), 1 + 0.05 * math.asinh(10 * 2 / 1e-5), rtol=1e-14
    )
    # peak F σ0 at ε = F ε0, slope F K just after it
    F, s0, K, E0 = 1.3, 6.0, -9000.0, 1e5
    e_peak = F * s0 / E0
    assert float(materials.boundary(e_peak, F, s0, K, E0)) == pytest.approx(F * s0, rel=1e-14)
    assert float(materials.boundary(0.5 * e_peak, F, s0, K, E0)) == pytest.approx(F * s0, rel=1e-14)
    h = 1e-10
    slope = (float(materials.boundary(e_peak + h, F, s0, K, E0)) - F * s0) / h
    assert slope == pytest.approx(F * K, rel=1e-4)


def test_softening_moduli_regularisation():
    p = materials.load_parameters().csl
    E0, l = 1.0e5, 10.0
    K_t, K_s = materials.softening_moduli(E0, l, p)
    l_t = 2 * E0 * p.G_t / p.sigma_t**2
    l_s = 2 * p.alpha * E0 * p.G_s / p.sigma_s**2
    assert float(K_t) == pytest.approx(2 * E0 / (l_t / l - 1))
    assert float(K_s) == pytest.approx(2 * p.alpha * E0 / (l_s / l - 1))


def test_asinh_nonneg_against_math():
    """The log form of asinh used by F: absolute error of a few ulp below 1, relative above,
    no overflow up to the clip (z² would overflow past 1.3e154)."""
    from materials.strength import ASINH_CLIP, asinh_nonneg

    z = np.concatenate([[0.0], np.logspace(-300, 200, 2001)])
    got = np.asarray(asinh_nonneg(jnp.asarray(z)))
    want = np.array([math.asinh(min(v, ASINH_CLIP)) for v in z])
    assert np.all(np.isfinite(got))
    np.testing.assert_array_less(np.abs(got - want), 4e-16 * np.maximum(want, 1.0))
    assert got[0] == 0.0


@given(st.floats(-1e3, 1e3), st.floats(0.0, 1e3))
def test_coupling_angle_is_atan2(e_n, sa_et):
    from materials.effective import coupling_angle

    for scale in (1.0, 1e-6, 1e-150):
        y, x = e_n * scale, sa_et * scale
        r = math.hypot(y, x)
        if r > 0.0 and r * r < sys.float_info.min:
            continue  # outside atan_from_hypot's range (r² not normal): ε itself is inexact there
        if any(0.0 < abs(v) < sys.float_info.min for v in (y, x)):
            continue  # XLA's CPU backend flushes subnormal arguments to zero
        got = float(coupling_angle(jnp.asarray(y), jnp.asarray(x), jnp.asarray(r)))
        want = math.atan2(y, x)
        # within 4 ulp (elementary.atan_from_hypot)
        assert abs(got - want) <= 4 * math.ulp(want) or got == want
