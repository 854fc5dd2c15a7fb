"""Step kernels of the Microprestress-Solidification creep ODEs, and the two solvers.

Over one step from age t (days) to t + Δt the stress of every strut varies linearly,
σ(t + sΔt) = σ_old + s Δσ, s in [0, 1].  Every creep ODE of the MS law (Eqs 16-20)
is then linear in (σ_old, Δσ), with coefficients that depend on time and environment
only, never on the strut.  These coefficients are the *kernels* of the step, per
Kelvin unit μ with x_μ = Δt/τ_μ:

- P_μ = 1 - e^{-x}: free decay of the unit's γ (dP/ds = x(1 - P));
- R_μ = 1 - (1 - e^{-x})/x: response of γ to a unit stress ramp (dR/ds = x(s - R));
- V1_μ = ∫ x(1 - P)/v ds and V2_μ = ∫ x(s - R)/v ds: the same, weighted by the
  solidification factor 1/v(t) = q3/q2 + (λ0/t)^m (viscoelastic strain, Eq 16);
- F1 = Δt ∫ k0 q4 S ds, F2 = Δt ∫ k0 q4 S s ds: flow compliance of σ_old and of the
  ramp (Eq 19), with the microprestress S of Eq 20, Ṡ = k1|Ṫ ln h + T ḣ/h| - k0 S²;
- S at the end of the step.

``ExponentialCreep`` evaluates them in closed form (exact for the units; 1/v at
mid-step; S exact at constant T and h), ``DiffraxCreep`` integrates the ODEs with a
stiff adaptive solver (the reference).  Their cost does not grow with the number
of struts: the kernels are shared by the whole lattice.
"""

from __future__ import annotations

import abc

import diffrax
import equinox as eqx
import jax.numpy as jnp

from .parameters import Parameter, check_range


class Environment(eqx.Module):
    """Piecewise-linear temperature T (K) and relative humidity h (-) against age (days),
    held constant outside the table.  ``Environment.constant()`` is 20 °C and h = 1."""

    age_days: jnp.ndarray
    T_K: jnp.ndarray
    h: jnp.ndarray

    def __check_init__(self):
        check_range("T_K", self.T_K, Parameter("K", "temperature", lo=250.0, hi=373.15, lo_open=False))
        check_range("h", self.h, Parameter("(-)", "relative humidity", hi=1.0))
        check_range("age_days", self.age_days, Parameter("day", "age", lo_open=False))
        if jnp.ndim(self.age_days) != 1 or not (jnp.shape(self.age_days) == jnp.shape(self.T_K) == jnp.shape(self.h)):
            raise ValueError("age_days, T_K and h must be 1-D arrays of the same length")
        if jnp.any(jnp.diff(self.age_days) <= 0):
            raise ValueError("age_days must be strictly increasing")

    @classmethod
    def constant(cls, T_K: float = 293.15, h: float = 1.0) -> Environment:
        return cls(jnp.array([0.0, 1.0]), jnp.array([T_K, T_K]), jnp.array([h, h]))

    def source(self, t_days):
        """k1-free source |Ṫ ln h + T ḣ/h| (K/day) at age t."""
        k = jnp.clip(jnp.searchsorted(self.age_days, t_days) - 1, 0, self.age_days.shape[0] - 2)
        span = self.age_days[k + 1] - self.age_days[k]
        inside = (t_days >= self.age_days[0]) & (t_days <= self.age_days[-1])
        T_dot = jnp.where(inside, (self.T_K[k + 1] - self.T_K[k]) / span, 0.0)
        h_dot = jnp.where(inside, (self.h[k + 1] - self.h[k]) / span, 0.0)
        T = jnp.interp(t_days, self.age_days, self.T_K)
        h = jnp.interp(t_days, self.age_days, self.h)
        return jnp.abs(T_dot * jnp.log(h) + T * h_dot / h)


class Kernels(eqx.Module):
    """The step kernels (see module docstring); P, R, V1, V2 are (M,), the rest scalars."""

    P: jnp.ndarray
    R: jnp.ndarray
    V1: jnp.ndarray
    V2: jnp.ndarray
    F1: jnp.ndarray
    F2: jnp.ndarray
    S: jnp.ndarray


def inverse_v(t_days, ms):
    """Solidification factor 1/v(t) = q3/q2 + (λ0/t)^m (Eq 16), -."""
    return ms.q3 / ms.q2 + (ms.lambda0_days / t_days) ** ms.m


class CreepSolver(eqx.Module):
    """How the MS law advances its creep ODEs over a step."""

    @abc.abstractmethod
    def kernels(self, t_days, dt_days, S, tau_days, ms, env) -> Kernels:
        """Kernels of the step from age ``t_days`` over ``dt_days`` (both days), starting
        from microprestress ``S``, for retardation times ``tau_days`` (M,)."""


def _riccati(S0, r, k0, dt):
    """S after dt of Ṡ = r - k0 S² with constant r >= 0, and ∫S dt (exact)."""
    a = k0 * S0 * dt
    # r = 0: S = S0/(1 + k0 S0 t), ∫S = ln(1 + a)/k0
    S_free = S0 / (1.0 + a)
    I_free = jnp.log1p(a) / k0
    r_safe = jnp.where(r > 0.0, r, 1.0)
    s_eq = jnp.sqrt(r_safe / k0)
    kap = jnp.sqrt(r_safe * k0) * dt
    th = jnp.tanh(kap)
    S_src = s_eq * (S0 + s_eq * th) / (s_eq + S0 * th)
    I_src = jnp.log(jnp.cosh(kap) + (S0 / s_eq) * jnp.sinh(kap)) / k0
    return jnp.where(r > 0.0, S_src, S_free), jnp.where(r > 0.0, I_src, I_free)


def _unit_kernels(x):
    """Exact Kelvin-unit kernels for x = Δt/τ: P = 1 - e^{-x}, R = 1 - (1 - e^{-x})/x."""
    P = -jnp.expm1(-x)
    safe = jnp.where(x > 1e-6, x, 1.0)
    R = jnp.where(x > 1e-6, 1.0 - P / safe, 0.5 * x - x**2 / 6.0)
    return P, R


def _mean_times(x):
    """Mean s of the weights x e^{-sx} (free decay) and 1 - e^{-sx} (ramp) on [0, 1].

    The aging factor 1/v(t) is evaluated there: fast units (x ≫ 1) act at the start of
    the step, not at its middle.  Limits: (1/2, 2/3) as x -> 0, (1/x, 1/2) as x -> inf.
    """
    small = x < 1e-3
    xs = jnp.where(small, 1.0, x)
    free = jnp.where(small, 0.5 - x / 12.0, 1.0 / xs - 1.0 / jnp.expm1(jnp.minimum(xs, 700.0)))
    e = jnp.exp(-xs)
    num = 0.5 - (1.0 - (1.0 + xs) * e) / xs**2
    den = 1.0 - (1.0 - e) / xs
    ramp = jnp.where(small, 2.0 / 3.0 - x / 36.0, num / jnp.where(den > 0.0, den, 1.0))
    return free, ramp


class ExponentialCreep(CreepSolver):
    """Closed-form kernels: the Kelvin units exactly for stress linear in the step
    (Bažant's exponential algorithm), the aging factor 1/v(t) of each unit evaluated
    at the mean time of its response within the step (``_mean_times``), and S from the
    Riccati equation with its source frozen at mid-step (exact at constant T, h)."""

    def kernels(self, t_days, dt_days, S, tau_days, ms, env):
        x = dt_days / tau_days
        P, R = _unit_kernels(x)
        s_free, s_ramp = _mean_times(x)
        V1 = P * inverse_v(t_days + s_free * dt_days, ms)
        V2 = R * inverse_v(t_days + s_ramp * dt_days, ms)
        r = ms.k1 * env.source(t_days + 0.5 * dt_days)
        S_new, I1 = _riccati(S, r, ms.k0, dt_days)
        a = ms.k0 * S * dt_days
        a_safe = jnp.where(a > 0.0, a, 1.0)
        # ∫ S s ds Δt for S = S0/(1 + a s): (Δt/a)[1 - ln(1 + a)/a]·S0, -> S0 Δt/2 as a -> 0
        I2 = jnp.where(a > 1e-8, S * dt_days / a_safe * (1.0 - jnp.log1p(a_safe) / a_safe), 0.5 * S * dt_days)
        return Kernels(P, R, V1, V2, ms.k0 * ms.q4 * I1, ms.k0 * ms.q4 * I2, S_new)


class DiffraxCreep(CreepSolver):
    """Kernels by integrating the creep ODEs numerically with diffrax (the reference).

    Each Kelvin unit is linear with constant coefficients, τγ̇ + γ = Jσ(t), so its
    homogeneous response e^{-sx} (s = (t - t_old)/Δt, x = Δt/τ) is used in closed form
    — the same P, R as ``ExponentialCreep``.  What diffrax integrates is everything the
    exponential algorithm approximates: the solidification weighting 1/v(t) of every
    unit's strain rate over the step (V1, V2), the microprestress ODE S(t) with its
    source (Eq 20), and the flow integrals (F1, F2).

    A naive setup stalls: with retardation times far below the step (x up to ~10¹⁰)
    every unit has a boundary layer of width 1/x at the start of the step, and a
    stiff solver on the full chain crawls through thousands of rejected steps.  Here
    the integrands carry no stiff feedback, the ODEs are written in the step's
    dimensionless *log* time u = ln s (each unit's bump has width O(1) in u), S is
    scaled by its start value (every state is O(1)), and the part s < s_min =
    min(1e-4/x_max, 1e-6) is applied analytically to first order.  An explicit
    adaptive ``Tsit5`` with a PID controller then takes a few hundred steps at most.

    Arguments:
        rtol, atol: tolerances of the adaptive step control.
        max_steps: solver steps allowed per creep step.
    """

    rtol: float = 1e-10
    atol: float = 1e-13
    max_steps: int = 16384

    def kernels(self, t_days, dt_days, S, tau_days, ms, env):
        x = dt_days / tau_days
        P, R = _unit_kernels(x)
        s_min = jnp.minimum(1e-4 / jnp.max(x), 1e-6)

        def rhs(u, y, args):
            V1, V2, sig, I1, I2 = y
            s = jnp.exp(u)
            t = t_days + s * dt_days
            iv = inverse_v(t, ms)
            r = ms.k1 * env.source(t)
            decay = jnp.exp(-s * x)
            return (
                s * x * decay * iv,
                -s * jnp.expm1(-s * x) * iv,
                s * dt_days * (r / S - ms.k0 * S * sig**2),
                s * dt_days * sig,
                s**2 * dt_days * sig,
            )

        iv0 = inverse_v(t_days, ms)
        P0, R0 = _unit_kernels(x * s_min)
        y0 = (P0 * iv0, s_min * R0 * iv0, jnp.ones(()), s_min * dt_days, 0.5 * s_min**2 * dt_days)
        sol = diffrax.diffeqsolve(
            diffrax.ODETerm(rhs),
            diffrax.Tsit5(),
            jnp.log(s_min),
            0.0,
            None,
            y0,
            stepsize_controller=diffrax.PIDController(rtol=self.rtol, atol=self.atol, pcoeff=0.3, icoeff=0.4),
            max_steps=self.max_steps,
            adjoint=diffrax.ForwardMode(),
            saveat=diffrax.SaveAt(t1=True),
        )
        V1, V2, sig, I1, I2 = (a[-1] for a in sol.ys)
        return Kernels(P, R, V1, V2, ms.k0 * ms.q4 * S * I1, ms.k0 * ms.q4 * S * I2, S * sig)
