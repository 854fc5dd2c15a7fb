"""The simplified creep law for short events: an effective-stress Maxwell element with the
rate-dependent CSL boundary (paper §5, Eq 21)."""

from __future__ import annotations

import jax.numpy as jnp

from .base import AbstractMaterial, StrutGeometry, check_type, diagonal_stiffness, elastic_modulus
from .compliance import maxwell_equivalent
from .csl import CSLState, check_no_snapback, vertical_return
from .effective import effective_strain, step_rate, stress_components
from .parameters import CSLParameters, Parameter, check_range
from .strength import rate_factor


def relaxation_factors(x):
    """(e^{-x}, (1 - e^{-x})/x) for x = Δt/τ >= 0, exact at x = 0 and for x -> inf."""
    decay = jnp.exp(-x)
    safe = jnp.where(x > 0.0, x, 1.0)
    return decay, jnp.where(x > 0.0, -jnp.expm1(-safe) / safe, 1.0)


class Maxwell(AbstractMaterial):
    """(σ̇ + σ/τ) = E ε̇ with 0 <= σ <= σ_b(ε, ε̇, ω), in effective quantities (Eq 21).

    E = l/(l_a/E_a + l_c/E*_c), η = l η*_c/l_c, τ = η/E; E replaces E0 in ε0, K_t,
    K_s, and K_c = kc_over_ec·E*_c.  Over a step at constant ε̇ the update is exact:
    σ = σ_old e^{-Δt/τ} + E Δε (1 - e^{-Δt/τ})/(Δt/τ), then the vertical return.
    A strut with l_c = 0 (touching particles) does not creep (τ = ∞).
    State: ``CSLState``.

    Arguments:
        params: ``CSLParameters`` (``E_c`` is not used: ``E_star`` replaces it).
        E_star: incremental mortar modulus E*_c, MPa.
        eta_star: mortar viscosity η*_c, MPa·s.
    """

    params: CSLParameters
    E_star: float
    eta_star: float

    def __check_init__(self):
        check_type("params", self.params, CSLParameters)
        check_range("E_star", self.E_star, Parameter("MPa", "Maxwell modulus E*_c"))
        check_range("eta_star", self.eta_star, Parameter("MPa s", "Maxwell viscosity eta*_c"))

    @classmethod
    def from_ms(cls, parameter_set, t_load_s: float, age_at_loading_days: float | None = None) -> Maxwell:
        """E*_c, η*_c tangent to the MS compliance at t_load/2 after loading (paper §5)."""
        e_star, eta_star = maxwell_equivalent(t_load_s, parameter_set.ms, age_at_loading_days)
        return cls(parameter_set.csl, e_star, eta_star)

    @classmethod
    def build(cls, parameter_set, span=None, **options) -> Maxwell:
        """E*_c, η*_c from the loading's duration (paper §5); 180 s without a span."""
        return cls.from_ms(parameter_set, 180.0 if span is None else span.duration_s)

    def modulus_and_time(self, struts: StrutGeometry):
        """(E (MPa), τ (s)) of each strut."""
        E = elastic_modulus(struts, self.params.E_a, self.E_star)
        eta = struts.l * self.eta_star / jnp.where(struts.l_c > 0.0, struts.l_c, 1.0)
        return E, jnp.where(struts.l_c > 0.0, eta / E, jnp.inf)

    @property
    def alpha(self):
        return self.params.alpha

    def elastic_stiffness(self, struts):
        return diagonal_stiffness(self.modulus_and_time(struts)[0], self.params.alpha)

    def init_state(self, struts):
        check_no_snapback(self.modulus_and_time(struts)[0], struts, self.params)
        return CSLState.virgin(struts.n)

    def update(self, state, strain, t, dt, struts):
        p = self.params
        E, tau = self.modulus_and_time(struts)
        eps, s, c, omega = effective_strain(strain, p.alpha)
        d_eps = eps - state.eps
        decay, phi = relaxation_factors(dt / tau)
        trial = state.sigma * decay + E * d_eps * phi
        F = rate_factor(step_rate(d_eps, dt), struts.l, p.c0, p.c1)
        sigma = vertical_return(trial, eps, s, c, omega, F, E, p.kc_over_ec * self.E_star, struts, p)
        return stress_components(sigma, strain, eps, p.alpha), CSLState(eps=eps, sigma=sigma)
