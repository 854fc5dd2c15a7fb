"""Elementary functions the laws need, written in plain arithmetic.

``atan_from_hypot`` computes the coupling angle ω of every CSL-family law, in place of
``jnp.arctan``: jaxlib 0.10.2 computes ``jnp.arctan``
wrongly on the CPU for arrays of more than a few dozen elements on some machines
(jax-ml/jax#39352: most elements wrong, no error).  On this project's machine it is right with
XLA's default vector width but wrong in most elements with ``xla_cpu_prefer_vector_width=512``
(``tests/unit/test_elementary.py`` checks both).  Multiplications, divisions, one square root and
selects are all it uses, so XLA's own transcendental kernels never enter the laws' ω.
"""

from __future__ import annotations

import jax.numpy as jnp

# Rational approximation atan(t) = t + t·z·P(z)/Q(z), z = t², for |t| <= 0.66, with the
# coefficients of Cephes' atan.c (S. L. Moshier, Methods and Programs for Mathematical
# Functions, 1989): relative error ~1e-16 on that range.  P highest degree first; Q is monic.
_ATAN_P = (
    -8.750608600031904122785e-1,
    -1.615753718733365076637e1,
    -7.500855792314704667340e1,
    -1.228866684490136173410e2,
    -6.485021904942025371773e1,
)
_ATAN_Q = (
    2.485846490142306297962e1,
    1.650270098316988542046e2,
    4.328810604912902668951e2,
    4.853903996359136964868e2,
    1.945506571482613964425e2,
)


def _horner(z, coefficients, monic=False):
    acc = z + coefficients[0] if monic else jnp.full_like(z, coefficients[0])
    for c in coefficients[1:]:
        acc = acc * z + c
    return acc


def atan_from_hypot(y, x, r):
    """atan2(y, x) for x >= 0 (the right half-plane), in [-π/2, π/2], given r = √(x² + y²),
    which the caller has (the CSL laws' effective strain ε): ±π/2 where x = 0 < |y|, 0 at
    r = 0; NaN in, NaN out.  Within 4 ulp of NumPy's ``arctan2`` (2 ulp of relative error)
    for finite arguments whose r² is a normal number (tested over 2·10⁶ pairs spanning
    10^±10, with r from ``np.hypot`` and from √(x² + y²)).  XLA's CPU backend flushes
    subnormal arguments to zero, as everywhere.

    The quarter-angle identity tan(ω/4) = y/(x + r + √(2r(x + r))) maps the half-plane onto
    |tan(ω/4)| <= tan(π/8) ≈ 0.414, inside the rational's range: no case split, one square root
    and two divisions, so XLA keeps it inside the law's own fusion, where a case split would
    be cut into fusions of its own (docs/notes/performance-decisions.md).  The guards keep the derivative finite at r = 0 (Newton differentiates through
    ω at zero strain).
    """
    s = x + r
    zero = r == 0.0
    t = y / jnp.where(zero, 1.0, s + jnp.sqrt(jnp.where(zero, 1.0, 2.0 * r * s)))
    z = t * t
    return 4.0 * (t + t * (z * _horner(z, _ATAN_P) / _horner(z, _ATAN_Q, monic=True)))
