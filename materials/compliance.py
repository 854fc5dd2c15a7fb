"""B3 / Microprestress-Solidification basic-creep compliance of the mortar (paper §4-5).

Ages and durations are in **days** here (lambda0 = 1 day in the paper's set); the
Maxwell equivalents take and return seconds.  These are parameter-preparation tools
(NumPy/SciPy, not traced by JAX).
"""

from __future__ import annotations

import numpy as np
from scipy import integrate

SECONDS_PER_DAY = 86400.0


def _check_times(t, t0):
    t = np.asarray(t, dtype=float)
    t0 = np.asarray(t0, dtype=float)
    if np.any(t0 <= 0):
        raise ValueError(f"t0 = {t0.min()!r} day: the age at loading must be > 0 days")
    if np.any(t < t0):
        raise ValueError("t must be >= t0 (ages in days)")
    return np.broadcast_arrays(t, t0)


def q_integral(t, t0, ms) -> np.ndarray:
    """Q(t, t0) = ∫_{t0}^{t} (λ0/τ)^m d/dτ ln(1 + ((τ-t0)/λ0)^n) dτ, by quadrature (-).

    Substituting u = ((τ-t0)/λ0)^n turns it into ∫_0^U (λ0/(t0 + λ0 u^{1/n}))^m /(1+u) du,
    a smooth integrand with no endpoint singularity.
    """
    t, t0 = _check_times(t, t0)
    lam, n, m = ms.lambda0_days, ms.n, ms.m

    def one(ti, t0i):
        upper = ((ti - t0i) / lam) ** n
        f = lambda u: (lam / (t0i + lam * u ** (1.0 / n))) ** m / (1.0 + u)
        return integrate.quad(f, 0.0, upper, epsabs=0.0, epsrel=1e-12, limit=200)[0]

    return np.vectorize(one, otypes=[float])(t, t0)


def q_approx(t, t0) -> np.ndarray:
    """Bažant's approximation of Q(t, t0) for m = 0.5, n = 0.1, λ0 = 1 day (-).

    Bažant & Baweja (1995), "Creep and shrinkage prediction model ... B3", Eq. for
    Q(t, t'): Q ≈ Q_f [1 + (Q_f/Z)^r]^(-1/r), Q_f = (0.086 t0^(2/9) + 1.21 t0^(4/9))^-1,
    Z = t0^-m ln(1 + (t - t0)^n), r = 1.7 t0^0.12 + 8.  A cross-check of ``q_integral``.
    """
    t, t0 = _check_times(t, t0)
    qf = 1.0 / (0.086 * t0 ** (2.0 / 9.0) + 1.21 * t0 ** (4.0 / 9.0))
    z = t0**-0.5 * np.log1p((t - t0) ** 0.1)
    r = 1.7 * t0**0.12 + 8.0
    with np.errstate(divide="ignore"):
        return np.where(z > 0, qf * (1.0 + (qf / np.where(z > 0, z, 1.0)) ** r) ** (-1.0 / r), 0.0)


def _log_power_rate(t, t0, ms):
    """d/dt ln(1 + ((t - t0)/λ0)^n), in 1/day."""
    x = (t - t0) / ms.lambda0_days
    return ms.n * x ** (ms.n - 1.0) / (ms.lambda0_days * (1.0 + x**ms.n))


def b3_compliance(t, t0, ms) -> np.ndarray:
    """Mortar compliance J(t, t0) = q1c + q2 Q + q3 ln(1 + ((t-t0)/λ0)^n) + q4 ln(t/t0) (1/MPa)."""
    t, t0 = _check_times(t, t0)
    log_power = np.log1p(((t - t0) / ms.lambda0_days) ** ms.n)
    return ms.q1c + ms.q2 * q_integral(t, t0, ms) + ms.q3 * log_power + ms.q4 * np.log(t / t0)


def b3_compliance_rate(t, t0, ms) -> np.ndarray:
    """∂J/∂t of ``b3_compliance`` for t > t0, in 1/(MPa day)."""
    t, t0 = _check_times(t, t0)
    if np.any(t <= t0):
        raise ValueError("the compliance rate needs t > t0 (it is infinite at t = t0)")
    aging = (ms.lambda0_days / t) ** ms.m
    return (ms.q2 * aging + ms.q3) * _log_power_rate(t, t0, ms) + ms.q4 / t


def maxwell_equivalent(t_load_s: float, ms, age_at_loading_days: float | None = None):
    """Maxwell-equivalent mortar modulus E*_c (MPa) and viscosity η*_c (MPa s), paper §5.

    The Maxwell compliance is made tangent to J(t, t0) at t_ch = t_load/2 after loading:
    E*_c = 1/(J_ch - t_ch J̇_ch), η*_c = 1/J̇_ch.

    Arguments:
        t_load_s: duration of the loading event (s), > 0.
        ms: ``MSParameters``.
        age_at_loading_days: t0 (day); defaults to ``ms.age_at_loading_days``.
    """
    if not t_load_s > 0:
        raise ValueError(f"t_load = {t_load_s!r} s must be > 0 s")
    t0 = ms.age_at_loading_days if age_at_loading_days is None else age_at_loading_days
    t_ch = 0.5 * t_load_s / SECONDS_PER_DAY
    j = float(b3_compliance(t0 + t_ch, t0, ms))
    jdot = float(b3_compliance_rate(t0 + t_ch, t0, ms))  # 1/(MPa day)
    e_star = 1.0 / (j - t_ch * jdot)
    eta_star = SECONDS_PER_DAY / jdot
    return e_star, eta_star


def strut_creep_compliance(
    t_after_days, ms, E_a: float, l_a: float, l_c: float, age_at_loading_days: float | None = None
) -> np.ndarray:
    """Normal strain per unit constant normal stress of a strut (1/MPa), docs/equations.md, Microprestress–Solidification creep:
    (l_a/E_a + l_c q1c)/l + (l_c/l)[q2 Q + q3 ln(1 + ((t - t0)/λ0)^n) + q4 ln(t/t0)]."""
    t0 = ms.age_at_loading_days if age_at_loading_days is None else age_at_loading_days
    t_after = np.asarray(t_after_days, dtype=float)
    l = l_a + l_c
    mortar_creep = b3_compliance(t0 + t_after, t0, ms) - ms.q1c
    return (l_a / E_a + l_c * ms.q1c) / l + (l_c / l) * mortar_creep
