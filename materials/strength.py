"""The CSL strength domain, written once and shared by every CSL-family law.

Plain functions of JAX arrays (they also accept NumPy arrays and floats):
σ0(ω) (Eqs 5-6), the boundary slope K(ω), the length-regularised softening moduli
K_t, K_s, the boundary σ_b (Eqs 4 and 9) and the rate factor F (Eq 10).

ω is the coupling angle, tan ω = ε_N/(√α ε_T), in [-π/2, π/2]; since
sin ω = ε_N/ε and cos ω = √α ε_T/ε, callers that know the strains pass (s, c)
directly and avoid the trigonometry.
"""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp

HALF_PI = 0.5 * jnp.pi


def _hyperbola(s, c, p):
    """Eq 5: σ0 where the ray at angle ω meets the hyperbola; +inf where it does not.

    With B = (σ_t + σ_a) s, C = (σ_t + 2σ_a) σ_t, D = α c²/μ² - s²,
    σ0 = (-B + √(B² + D C))/D.  For s >= 0 the rationalised form C/(B + √(B² + DC))
    is used: it has no 0/0 where D = 0 (tan²ω = α/μ²).  For s < 0 the printed form
    has no cancellation; there, D <= 0 means the ray runs parallel to or away from
    the friction asymptote and never meets the hyperbola.
    """
    sigma_a = 0.5 * p.sigma_t * ((p.sigma_s / (p.mu * p.sigma_t)) ** 2 - 1.0)
    b = (p.sigma_t + sigma_a) * s
    cc = (p.sigma_t + 2.0 * sigma_a) * p.sigma_t
    d = p.alpha * c**2 / p.mu**2 - s**2
    root = jnp.sqrt(jnp.maximum(b**2 + d * cc, 1e-300))
    tension = cc / (b + root)
    meets = d > 0.0
    compression = (root - b) / jnp.where(meets, d, 1.0)
    return jnp.where(s >= 0.0, tension, jnp.where(meets, compression, jnp.inf))


def _cutoff(s, c, p):
    """Eq 6: σ0 = σ_c/√(s² + α c²/β), the compression cut-off (an ellipse in σ_N, σ_T)."""
    return p.sigma_c / jnp.sqrt(s**2 + p.alpha * c**2 / p.beta)


def strength_limit_sc(s, c, p):
    """σ0 from s = sin ω, c = cos ω (MPa): the hyperbola for ω >= 0, and the smaller
    of hyperbola and cut-off for ω < 0 [docs/equations.md, Rate-independent CSL interpretation]."""
    hyp = _hyperbola(s, c, p)
    return jnp.where(s >= 0.0, hyp, jnp.minimum(hyp, _cutoff(s, c, p)))


def strength_limit(omega, p):
    """Effective strength limit σ0(ω), MPa (Eqs 5-6).

    σ0(π/2) = σ_t, σ0(0) = σ_s/√α, σ0(-π/2) = σ_c.
    """
    omega = jnp.asarray(omega, dtype=jnp.float64)
    return strength_limit_sc(jnp.sin(omega), jnp.cos(omega), p)


def softening_moduli(E0, l, p):
    """Length-regularised softening moduli (K_t, K_s), MPa.

    K_t = 2E0/(l_t/l - 1), l_t = 2 E0 G_t/σ_t²;  K_s = 2αE0/(l_s/l - 1), l_s = 2αE0 G_s/σ_s².
    Positive only for l < l_t and l < l_s; ``characteristic_lengths`` gives l_t, l_s so
    callers can refuse longer struts (they would snap back).
    """
    l_t, l_s = characteristic_lengths(E0, p)
    return 2.0 * E0 / (l_t / l - 1.0), 2.0 * p.alpha * E0 / (l_s / l - 1.0)


def characteristic_lengths(E0, p):
    """(l_t, l_s) in mm: the strut lengths at which softening would snap back."""
    return 2.0 * E0 * p.G_t / p.sigma_t**2, 2.0 * p.alpha * E0 * p.G_s / p.sigma_s**2


def strength_reduction(E0, l, p):
    """Per-strut factor r = min(1, √(m l_t/l), √(m l_s/l)) on σ_t and σ_s, m = ``p.long_strut_margin``.

    The LDPM reduction σ_t → σ_t √(0.99 l_t/l) [docs/equations.md, Rate-independent CSL], applied to σ_s with the
    same factor [choice: one factor keeps the shape of the strength domain, so σ_s >= μσ_t
    and Eq 5 stay valid].  Since l_t ∝ 1/σ_t², the reduced struts have l_t/r², l_s/r² >= l/m:
    finite softening moduli (K_t <= 2E0 m/(1 - m)) and unchanged fracture energies.
    """
    l_t, l_s = characteristic_lengths(E0, p)
    return jnp.minimum(1.0, jnp.sqrt(p.long_strut_margin * jnp.minimum(l_t, l_s) / l))


def strut_strengths(E0, l, p):
    """``p`` itself for m = 0 (long struts refused at set-up); else ``p`` with σ_t and σ_s
    replaced by per-strut arrays scaled by ``strength_reduction``.  Every CSL-family law
    passes its parameters through this before evaluating σ0, K_t or K_s."""
    if p.long_strut_margin == 0.0:
        return p
    r = strength_reduction(E0, l, p)
    # tree_at bypasses __check_init__: the per-strut values are traced inside jit anyway
    return eqx.tree_at(lambda q: (q.sigma_t, q.sigma_s), p, (p.sigma_t * r, p.sigma_s * r))


def strength_slope(omega, K_t, K_s, K_c, alpha):
    """Boundary slope K(ω), MPa: linear in ω through K(π/2) = -K_t, K(0) = -K_s/α,
    K(-π/2) = +K_c [docs/equations.md, Rate-independent CSL interpretation of "linear interpolation"]."""
    x = omega / HALF_PI  # in [-1, 1]
    shear = -K_s / alpha
    return jnp.where(x >= 0.0, shear + (-K_t - shear) * x, shear + (shear - K_c) * x)


ASINH_CLIP = 1e150
"""Arguments of asinh above this are clipped (z² would overflow): l|ε̇|/c0 > 1e150."""


def asinh_nonneg(z):
    """asinh(z) for z >= 0 as log(z + √(z² + 1)), z clipped at ``ASINH_CLIP``.

    Absolute error a few ulp of 1 (what F = 1 + c1 asinh needs; the relative error grows
    for z below ~1e-8, where asinh(z) < 1e-8 anyway); on XLA's CPU backend it is cheaper
    than ``jnp.arcsinh``, which XLA does not fuse with the law.
    """
    z = jnp.minimum(z, ASINH_CLIP)
    return jnp.log(z + jnp.sqrt(z * z + 1.0))


def rate_factor(rate, l, c0, c1):
    """F(ε̇) = 1 + c1 asinh(l |ε̇| / c0) (Eq 10); rate in 1/s, l in mm, c0 in mm/s."""
    return 1.0 + c1 * asinh_nonneg(l * jnp.abs(rate) / c0)


def boundary(eps, F, sigma0, K, E0):
    """σ_b = F σ0 exp(K ⟨ε - F σ0/E0⟩ / σ0), MPa (Eq 9; Eq 4 for F = 1).

    ⟨x⟩ = max(x, 0) [docs/equations.md, Rate-independent CSL: the mangled brackets read as Macaulay brackets].
    """
    return F * sigma0 * jnp.exp(K * jnp.maximum(eps - F * sigma0 / E0, 0.0) / sigma0)
