"""Dirichlet (Kelvin-chain) series of the non-aging micro-compliance (paper Eq 18).

Φ(τ)/q2 = ln(1 + (τ/λ0)^n) is approximated on [τ_lo, τ_hi] by Σ_μ A_μ (1 - e^{-τ/τ_μ})
with retardation times τ_μ log-spaced over the range the protocol needs (plus a
margin of one decade on either side) and A_μ >= 0 from a non-negative least-squares
fit at log-spaced points.  The chain is built from the time range, not fixed.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import nnls


def micro_compliance(tau_days, n, lambda0_days=1.0):
    """ln(1 + (τ/λ0)^n), the non-aging micro-compliance divided by q2 (-)."""
    return np.log1p((np.asarray(tau_days, dtype=float) / lambda0_days) ** n)


def fit_chain(t_lo_days: float, t_hi_days: float, n: float, lambda0_days: float = 1.0, units_per_decade: float = 1.0):
    """Retardation times τ_μ (days) and amplitudes A_μ (-) of the chain on [t_lo, t_hi].

    Returns ``(tau, amplitude, max_relative_error)`` where the error is measured on a
    fine log grid of [t_lo, t_hi] against ``micro_compliance``.
    """
    if not (0 < t_lo_days < t_hi_days and math.isfinite(t_hi_days)):
        raise ValueError(f"chain range [{t_lo_days!r}, {t_hi_days!r}] days must satisfy 0 < t_lo < t_hi < inf")
    if not units_per_decade > 0:
        raise ValueError(f"units_per_decade = {units_per_decade!r} must be > 0")
    lo, hi = math.log10(t_lo_days) - 1.0, math.log10(t_hi_days) + 1.0
    count = max(2, int(math.ceil((hi - lo) * units_per_decade)) + 1)
    tau = np.logspace(lo, hi, count)
    sample = np.logspace(math.log10(t_lo_days) - 0.5, math.log10(t_hi_days), 40 * count)
    basis = 1.0 - np.exp(-sample[:, None] / tau[None, :])
    target = micro_compliance(sample, n, lambda0_days)
    # relative weighting: the check is on relative compliance, so weight by 1/target
    amplitude, _ = nnls(basis / target[:, None], np.ones_like(target))
    check = np.logspace(math.log10(t_lo_days), math.log10(t_hi_days), 2001)
    fitted = (1.0 - np.exp(-check[:, None] / tau[None, :])) @ amplitude
    err = float(np.max(np.abs(fitted / micro_compliance(check, n, lambda0_days) - 1.0)))
    return tau, amplitude, err
