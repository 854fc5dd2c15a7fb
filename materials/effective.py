"""Effective strain and stress of the CSL family (paper Eq 1), shared by every law."""

from __future__ import annotations

import jax.numpy as jnp

from .elementary import atan_from_hypot


def effective_strain(strain, alpha):
    """Effective strain and coupling angle of ``(n, 3)`` strains (N, M, L).

    Returns ``(eps, s, c, omega)``: ε = √(ε_N² + α ε_T²), s = sin ω = ε_N/ε,
    c = cos ω = √α ε_T/ε, ω = atan2(ε_N, √α ε_T).  At ε = 0 the direction is taken
    as pure shear (s = 0, c = 1, ω = 0); the square roots are guarded so that derivatives
    stay finite there (Newton on mixed control differentiates through this).  ε is
    computed from its square, so below ε ~ 1e-154 (where ε² leaves the normal range) ε and
    ω lose accuracy: such strains are ~150 orders of magnitude below any strength.
    """
    e_n = strain[..., 0]
    e_t2 = strain[..., 1] ** 2 + strain[..., 2] ** 2
    sq = e_n**2 + alpha * e_t2
    pos = sq > 0.0
    eps = jnp.where(pos, jnp.sqrt(jnp.where(pos, sq, 1.0)), 0.0)
    safe = jnp.where(pos, eps, 1.0)
    sa_et = jnp.sqrt(alpha * jnp.where(e_t2 > 0.0, e_t2, 1.0)) * (e_t2 > 0.0)
    s = jnp.where(pos, e_n / safe, 0.0)
    c = jnp.where(pos, sa_et / safe, 1.0)
    omega = coupling_angle(e_n, sa_et, eps)
    return eps, s, c, omega


def coupling_angle(e_n, sa_et, eps):
    """ω = atan2(ε_N, √α ε_T) for √α ε_T >= 0, in [-π/2, π/2] (±π/2 where the shear strain
    is zero, 0 at ε = 0), from the effective strain ε = √(ε_N² + α ε_T²), by
    ``elementary.atan_from_hypot``: not ``jnp.arctan``, which jaxlib 0.10.2 computes wrongly
    on the CPU on some machines (see ``materials.elementary``)."""
    return atan_from_hypot(e_n, sa_et, eps)


def stress_components(sigma, strain, eps, alpha):
    """(n, 3) stresses from effective stress σ: σ_N = σ ε_N/ε, σ_{M,L} = α σ ε_{M,L}/ε."""
    ratio = sigma / jnp.where(eps > 0.0, eps, 1.0)
    weights = jnp.array([1.0, alpha, alpha])
    return (ratio * (eps > 0.0))[..., None] * weights * strain


def effective_stress(stress, alpha):
    """σ = √(σ_N² + σ_T²/α), MPa, of ``(n, 3)`` stresses."""
    return jnp.sqrt(stress[..., 0] ** 2 + (stress[..., 1] ** 2 + stress[..., 2] ** 2) / alpha)


def step_rate(d_eps, dt):
    """Δε/Δt over a step (1/s); zero for Δt = 0."""
    return jnp.where(dt > 0.0, d_eps / jnp.where(dt > 0.0, dt, 1.0), 0.0)


def crack_opening(strain, stress, stiffness, l):
    """Crack opening w (mm) of struts: l·√((ε_N - σ_N/E_N)² + (ε_T - σ_T/E_T)²)
    (docs/equations.md, Crack opening), with (E_N, E_T, E_T) = ``stiffness`` (n, 3), the law's elastic
    (unloading) stiffness, and ε_T, σ_T the shear resultants."""
    inelastic = strain - stress / stiffness
    return l * jnp.sqrt(inelastic[..., 0] ** 2 + inelastic[..., 1] ** 2 + inelastic[..., 2] ** 2)
