"""Elementary functions the laws need, written in plain arithmetic.

``atan_ratio`` replaces ``jnp.arctan`` in the coupling angle ω of every CSL-family law:
jaxlib 0.10.2 (the newest release as of 2026-12) computes ``jnp.arctan`` wrongly on the CPU
for arrays of more than a few dozen elements on some machines (jax-ml/jax#39352: most
elements wrong, no error).  On this project's machine it is right with XLA's default vector
width but wrong in most elements with ``xla_cpu_prefer_vector_width=512``
(``tests/test_elementary.py`` checks both).  Multiplications, divisions and selects are
all it uses, so XLA's own transcendental kernels never enter the laws' ω.
"""

from __future__ import annotations

import jax.numpy as jnp

# Rational approximation atan(r) = r + r·z·P(z)/Q(z), z = r², for |r| <= 0.66, with the
# coefficients of Cephes' atan.c (S. L. Moshier, Methods and Programs for Mathematical
# Functions, 1989): relative error ~1e-16 on that range.  P highest degree first; Q is monic.
_ATAN_P = (-8.750608600031904122785e-1, -1.615753718733365076637e1, -7.500855792314704667340e1,
           -1.228866684490136173410e2, -6.485021904942025371773e1)
_ATAN_Q = (2.485846490142306297962e1, 1.650270098316988542046e2, 4.328810604912902668951e2,
           4.853903996359136964868e2, 1.945506571482613964425e2)
_PIO2_HI = 1.57079632679489661923  # π/2 rounded to double ...
_PIO2_LO = 6.123233995736765886130e-17  # ... and what the rounding left out
_MID = 0.66  # the rational's range: above it, atan(t) = π/4 + atan((t - 1)/(t + 1))


def _horner(z, coefficients, monic=False):
    acc = z + coefficients[0] if monic else jnp.full_like(z, coefficients[0])
    for c in coefficients[1:]:
        acc = acc * z + c
    return acc


def atan_ratio(y, x):
    """atan2(y, x) for x >= 0 (the right half-plane), in [-π/2, π/2]: ±π/2 where x = 0 < |y|,
    0 at (0, 0); NaN in, NaN out.  Within 2 ulp of NumPy's ``arctan2`` (tested over 2·10⁶
    pairs spanning 10^±10 in both arguments).

    The reduction: t = min(|y|, x)/max(|y|, x) in [0, 1] (|ω| > π/4 takes π/2 minus the angle
    of the swapped pair), and t > 0.66 takes π/4 + atan((min − max)/(min + max)), so one
    division gives the reduced argument.  Below π/4 and 0.66 the ratio y/x keeps its sign,
    so dω/dy = 1/x at y = 0 needs no convention for the derivative of |y| there (Newton
    differentiates through ω), and ties |y| = x take the mid branch with both arguments in
    it (no min/max tie rule).
    """
    a = jnp.abs(y)
    swap = a > x
    lo = jnp.where(swap, x, a)
    hi = jnp.where(swap, a, x)
    mid = lo > _MID * hi
    plain = ~(swap | mid)
    num = jnp.where(mid, lo - hi, jnp.where(plain, y, lo))
    den = jnp.where(mid, lo + hi, jnp.where(hi == 0.0, 1.0, hi))
    r = num / den
    z = r * r
    w = r + r * (z * _horner(z, _ATAN_P) / _horner(z, _ATAN_Q, monic=True))
    w = jnp.where(mid, 0.5 * _PIO2_HI + (w + 0.5 * _PIO2_LO), w)
    w = jnp.where(swap, _PIO2_HI - (w - _PIO2_LO), w)
    # the plain branch carries y's sign already; the others were computed on |y|
    return jnp.where(plain | (y >= 0.0), w, -w)
