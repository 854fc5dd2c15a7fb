"""The rate-independent CSL strut law (Eqs 1-6) and its rate-dependent cohesion (Eqs 9-10)."""

from __future__ import annotations

import equinox as eqx
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from .base import AbstractMaterial, StrutGeometry, check_type, diagonal_stiffness, elastic_modulus
from .effective import effective_strain, step_rate, stress_components
from .parameters import CSLParameters
from .strength import (
    boundary,
    characteristic_lengths,
    rate_factor,
    softening_moduli,
    strength_limit_sc,
    strength_slope,
    strut_strengths,
)


class CSLState(eqx.Module):
    """State of a CSL-family strut: effective strain ε (n,) and effective stress σ (n,),
    MPa, both at the end of the last step (Eq 1).

    The laws need the last strain only through its ε (the increment Δε of Eq 3 and the
    rate Δε/Δt), so ε is kept rather than the (n, 3) strain: a third of the state, and no
    second effective-strain evaluation per step."""

    eps: Float[Array, " n"]
    sigma: Float[Array, " n"]

    @classmethod
    def virgin(cls, n: int) -> CSLState:
        return cls(eps=jnp.zeros((n,)), sigma=jnp.zeros((n,)))


def check_no_snapback(E, struts: StrutGeometry, p: CSLParameters) -> None:
    """Refuse struts at least as long as l_t or l_s: their softening would snap back.

    Nothing to refuse when ``p.long_strut_margin`` > 0: such struts get reduced strengths
    (``strength.strut_strengths``)."""
    if p.long_strut_margin > 0.0:
        return
    l = np.asarray(struts.l)
    for name, lc in zip(("l_t", "l_s"), characteristic_lengths(np.asarray(E), p)):
        bad = l >= np.asarray(lc)
        if np.any(bad):
            i = int(np.argmax(bad))
            raise ValueError(
                f"strut {i}: l = {float(l[i]):.6g} mm must be < {name} = {float(np.broadcast_to(lc, l.shape)[i]):.6g} mm "
                "(longer struts snap back in softening; shorten the strut, raise the fracture energy, or set "
                "csl.long_strut_margin, e.g. 0.99, to reduce such struts' strengths as LDPM codes do)"
            )


def vertical_return(trial, eps, s, c, omega, F, E, K_c, struts, p):
    """Return the trial effective stress to [0, σ_b(ε, ε̇, ω)] at constant strain (Eq 3).

    ``E`` is the strut modulus that sets ε0 = σ0/E and the softening moduli (E0 for
    CSL, the Maxwell E for the creep simplification); ``F`` the rate factor (1 for
    the rate-independent law).
    """
    p = strut_strengths(E, struts.l, p)
    sigma0 = strength_limit_sc(s, c, p)
    K_t, K_s = softening_moduli(E, struts.l, p)
    K = strength_slope(omega, K_t, K_s, K_c, p.alpha)
    return jnp.clip(trial, 0.0, boundary(eps, F, sigma0, K, E))


def _csl_step(p: CSLParameters, rate_dependent: bool, state: CSLState, strain, dt, struts):
    E0 = elastic_modulus(struts, p.E_a, p.E_c)
    eps, s, c, omega = effective_strain(strain, p.alpha)
    d_eps = eps - state.eps
    trial = state.sigma + E0 * d_eps
    if rate_dependent:
        F = rate_factor(step_rate(d_eps, dt), struts.l, p.c0, p.c1)
    else:
        F = 1.0
    sigma = vertical_return(trial, eps, s, c, omega, F, E0, p.K_c, struts, p)
    return stress_components(sigma, strain, eps, p.alpha), CSLState(eps=eps, sigma=sigma)


class _CSLFamily(AbstractMaterial):
    params: CSLParameters

    def __check_init__(self):
        check_type("params", self.params, CSLParameters)

    @property
    def alpha(self):
        return self.params.alpha

    def elastic_stiffness(self, struts: StrutGeometry):
        E0 = elastic_modulus(struts, self.params.E_a, self.params.E_c)
        return diagonal_stiffness(E0, self.params.alpha)

    def init_state(self, struts: StrutGeometry) -> CSLState:
        check_no_snapback(elastic_modulus(struts, self.params.E_a, self.params.E_c), struts, self.params)
        return CSLState.virgin(struts.n)


class CSL(_CSLFamily):
    """Rate-independent CSL law: damage-like effective stress with a vertical return to
    the boundary σ_b(ε, ω) of Eq 4 (Eqs 1-6). State: ``CSLState``.

    Arguments:
        params: ``CSLParameters``.
    """

    def update(self, state, strain, t, dt, struts):
        return _csl_step(self.params, False, state, strain, dt, struts)


class RateCSL(_CSLFamily):
    """Rate-dependent CSL law: the boundary of Eq 9 scaled by F(ε̇) of Eq 10, with ε̇ the
    rate of the effective strain over the step, Δε/Δt. For c1 = 0 it is the
    rate-independent ``CSL`` bit for bit. State: ``CSLState``.

    Arguments:
        params: ``CSLParameters``.
    """

    def update(self, state, strain, t, dt, struts):
        return _csl_step(self.params, True, state, strain, dt, struts)
