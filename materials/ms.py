"""The full Microprestress-Solidification creep law coupled with the rate-dependent CSL
law (paper §4, Eqs 11-20)."""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .base import AbstractMaterial, StrutGeometry, check_type, diagonal_stiffness, elastic_modulus
from .chain import fit_chain
from .compliance import SECONDS_PER_DAY
from .creep_solvers import CreepSolver, DiffraxCreep, Environment, ExponentialCreep
from .csl import check_no_snapback
from .effective import effective_strain, stress_components
from .parameters import CSLParameters, MSParameters, module_to_dict
from .strength import boundary, rate_factor, softening_moduli, strength_limit_sc, strength_slope, strut_strengths

SOLVERS = {"exponential": ExponentialCreep, "diffrax": DiffraxCreep}
NEWTON_ITERATIONS = 12
"""Fixed Newton iterations of the scalar return on the boundary (static for jit)."""


class MSState(eqx.Module):
    """State of an MS strut.

    - ``strain``: total strain ε (n, 3); ``x``: the CSL ("damage") part x = ε - e (n, 3);
    - ``sigma``: effective stress (n,), MPa;
    - ``gamma``: Kelvin-unit variables γ_μ of each component (n, 3, M), 1 (strain);
    - ``S``: microprestress (scalar: it depends on time and environment only), MPa.
    """

    strain: jnp.ndarray
    x: jnp.ndarray
    sigma: jnp.ndarray
    gamma: jnp.ndarray
    S: jnp.ndarray


class MS(AbstractMaterial):
    """Rate-dependent CSL on x = ε - e with instantaneous compliance q1 (Eq 15), plus
    solidification viscoelasticity (Eqs 16-18, Kelvin chain) and microprestress flow
    (Eqs 19-20), in each component N, M, L; shear creep compliances are those of N
    divided by α, like the elastic ones.

    Strain-driven steps: the creep increment over a step is affine in the new stress,
    Δe_i = a_i + (b/w_i) σ_i (w = 1, α, α), so the new x is parallel to
    y = ε - e_old - a + (b/w) σ_old and the effective stress solves the scalar CSL
    problem σ = CSL(y_eff - b σ) — exactly when elastic, by a fixed number of Newton
    iterations on the boundary.  K_c = kc_over_ec / q1c.

    Time ``t`` (s) counts from loading; ages are ``ms.age_at_loading_days + t/86400``.

    Arguments:
        params, ms: ``CSLParameters`` (E_c unused: 1/q1c replaces it) and ``MSParameters``.
        tau_days, amplitude: the Kelvin chain of Φ/q2 (see ``materials.chain.fit_chain``).
        solver: ``ExponentialCreep()`` (fast) or ``DiffraxCreep()`` (reference).
        environment: T(t), h(t); default constant 20 °C, h = 1.
        chain_error: max relative error of the chain fit on its range (recorded, -).
    """

    params: CSLParameters
    ms: MSParameters
    tau_days: jnp.ndarray
    amplitude: jnp.ndarray
    solver: CreepSolver
    environment: Environment
    chain_range_days: tuple = eqx.field(static=True)
    chain_error: float = eqx.field(static=True)

    def __check_init__(self):
        check_type("params", self.params, CSLParameters)
        check_type("ms", self.ms, MSParameters)

    @classmethod
    def parameter_names(cls) -> tuple[str, ...]:
        from dataclasses import fields

        return super().parameter_names() + tuple(f"ms.{f.name}" for f in fields(MSParameters))

    @classmethod
    def build(cls, parameter_set, span=None, *, solver="exponential", **options) -> MS:
        """The chain fitted to the loading's range, shortest step to duration (the default
        range of ``from_parameters`` without a span); ``solver``: ``"exponential"`` or
        ``"diffrax"``."""
        if span is None:
            return cls.from_parameters(parameter_set, solver=solver)
        return cls.from_parameters(parameter_set, (span.shortest_step_s, span.duration_s), solver=solver)

    @classmethod
    def from_parameters(
        cls,
        parameter_set,
        t_range_s=(1e-3, 1e4 * SECONDS_PER_DAY),
        *,
        solver="exponential",
        units_per_decade: float = 1.0,
        environment: Environment | None = None,
        age_at_loading_days: float | None = None,
    ) -> MS:
        """Build the chain for times after loading in ``t_range_s`` (s): its retardation
        times span that range with a decade of margin each side."""
        ms = parameter_set.ms
        if age_at_loading_days is not None:
            ms = MSParameters(**{**module_to_dict(ms), "age_at_loading_days": float(age_at_loading_days)})
        lo, hi = (float(v) / SECONDS_PER_DAY for v in t_range_s)
        tau, amp, err = fit_chain(lo, hi, ms.n, ms.lambda0_days, units_per_decade)
        if isinstance(solver, str):
            if solver not in SOLVERS:
                raise ValueError(f"solver = {solver!r} must be one of {sorted(SOLVERS)}")
            solver = SOLVERS[solver]()
        return cls(
            parameter_set.csl,
            ms,
            jnp.asarray(tau),
            jnp.asarray(amp),
            solver,
            environment or Environment.constant(),
            (lo, hi),
            err,
        )

    def check_times(self, time_s) -> None:
        """Refuse a protocol that runs past the time range the chain was built for."""
        end = (float(np.max(time_s)) - float(np.min(time_s))) / SECONDS_PER_DAY
        if end > self.chain_range_days[1] * (1 + 1e-9):
            raise ValueError(
                f"the protocol lasts {end:.6g} days but the MS Kelvin chain covers times up to "
                f"{self.chain_range_days[1]:.6g} days; build the law with t_range_s reaching the protocol's end"
            )

    def instantaneous_modulus(self, struts: StrutGeometry):
        """1/q1 = l/(l_a/E_a + l_c q1c) (Eq 15), MPa."""
        return elastic_modulus(struts, self.params.E_a, 1.0 / self.ms.q1c)

    @property
    def alpha(self):
        return self.params.alpha

    def elastic_stiffness(self, struts):
        return diagonal_stiffness(self.instantaneous_modulus(struts), self.params.alpha)

    def init_state(self, struts):
        check_no_snapback(self.instantaneous_modulus(struts), struts, self.params)
        n, m = struts.n, self.tau_days.shape[0]
        S0 = 1.0 / (self.ms.k0 * self.ms.age_at_loading_days)  # S = 1/(k0 t) at constant T, h
        return MSState(jnp.zeros((n, 3)), jnp.zeros((n, 3)), jnp.zeros(n), jnp.zeros((n, 3, m)), jnp.asarray(S0))

    def update(self, state, strain, t, dt, struts):
        p, ms = self.params, self.ms
        alpha = p.alpha
        w = jnp.array([1.0, alpha, alpha])
        E = self.instantaneous_modulus(struts)
        age_old = ms.age_at_loading_days + (t - dt) / SECONDS_PER_DAY
        k = self.solver.kernels(age_old, dt / SECONDS_PER_DAY, state.S, self.tau_days, ms, self.environment)
        J = ms.q2 * self.amplitude  # (M,)
        weight = (struts.l_c / struts.l)[:, None]  # (n, 1)
        sig_old = stress_components(state.sigma, state.x, effective_strain(state.x, alpha)[0], alpha)  # (n, 3)
        free = jnp.einsum("nim,m->ni", J * sig_old[..., None] - state.gamma, k.V1)
        a = weight / w * (free + sig_old * k.F1)
        b = weight[:, 0] * (jnp.dot(J, k.V2) + k.F2)  # (n,)
        y = strain - (state.strain - state.x) - a + (b[:, None] / w) * sig_old
        y_eff, s, c, omega = effective_strain(y, alpha)
        x_old_eff = effective_strain(state.x, alpha)[0]

        p = strut_strengths(E, struts.l, p)
        sigma0 = strength_limit_sc(s, c, p)
        K_t, K_s = softening_moduli(E, struts.l, p)
        K = strength_slope(omega, K_t, K_s, p.kc_over_ec / ms.q1c, alpha)

        def bound(sig):
            x_eff = y_eff - b * sig
            rate = jnp.where(dt > 0.0, (x_eff - x_old_eff) / jnp.where(dt > 0.0, dt, 1.0), 0.0)
            return boundary(x_eff, rate_factor(rate, struts.l, p.c0, p.c1), sigma0, K, E)

        sig_e = (state.sigma + E * (y_eff - x_old_eff)) / (1.0 + b * E)

        def newton(_, sig):
            g, dg = jax.jvp(lambda z: z - bound(z), (sig,), (jnp.ones_like(sig),))
            return sig - g / jnp.where(dg != 0.0, dg, 1.0)

        on_boundary = jax.lax.fori_loop(0, NEWTON_ITERATIONS, newton, jnp.minimum(sig_e, bound(sig_e)))
        sigma = jnp.where(sig_e > bound(sig_e), on_boundary, sig_e)
        sigma = jnp.clip(sigma, 0.0, bound(sigma))

        sig_new = stress_components(sigma, y, y_eff, alpha)
        x_new = y - (b[:, None] / w) * sig_new
        gamma = state.gamma * (1.0 - k.P) + J * sig_old[..., None] * k.P + J * (sig_new - sig_old)[..., None] * k.R
        return sig_new, MSState(strain, x_new, sigma, gamma, k.S)
