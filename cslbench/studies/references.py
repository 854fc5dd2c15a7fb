"""Code reference curves of the dynamic increase factor (DIF) of concrete strength vs
strain rate, to plot beside the bench's DIF studies.

All functions take the strain rate magnitude in 1/s (scalar or array) and return the
DIF = dynamic / quasi-static strength (-).  Strengths are mean values in MPa.
"""

from __future__ import annotations

import numpy as np


def _rate(rate, name="rate"):
    r = np.asarray(rate, dtype=float)
    if not np.all(np.isfinite(r)) or np.any(r <= 0):
        raise ValueError(f"{name} = {rate!r} 1/s must be finite and > 0")
    return r


def _strength(value, name):
    if not (np.isfinite(value) and value > 0):
        raise ValueError(f"{name} = {value!r} MPa must be finite and > 0")
    return float(value)


def fib2010_compression(rate):
    """fib Model Code 2010, §5.1.11.1 (Eq 5.1-104/105): f_c,imp / f_cm =
    (ε̇/ε̇0)^0.014 for ε̇ ≤ 30 s⁻¹, 0.012 (ε̇/ε̇0)^(1/3) above, ε̇0 = 30·10⁻⁶ s⁻¹.
    (The published constants leave a 1.1 % step at 30 s⁻¹.)"""
    x = _rate(rate) / 30e-6
    return np.where(x * 30e-6 <= 30.0, x**0.014, 0.012 * x ** (1 / 3))


def fib2010_tension(rate):
    """fib Model Code 2010, §5.1.11.1 (Eq 5.1-106/107): f_ct,imp / f_ctm =
    (ε̇/ε̇0)^0.018 for ε̇ ≤ 10 s⁻¹, 0.0062 (ε̇/ε̇0)^(1/3) above, ε̇0 = 10⁻⁶ s⁻¹."""
    x = _rate(rate) / 1e-6
    return np.where(x * 1e-6 <= 10.0, x**0.018, 0.0062 * x ** (1 / 3))


def ceb1990_compression(rate, f_cm=22.0):
    """CEB-FIP Model Code 1990, §2.1.6.4.2: f_c,imp / f_cm = (ε̇/ε̇0)^(1.026 α_s) for
    ε̇ ≤ 30 s⁻¹, γ_s (ε̇/ε̇0)^(1/3) above; ε̇0 = 30·10⁻⁶ s⁻¹, α_s = 1/(5 + 9 f_cm/10 MPa),
    log10 γ_s = 6.156 α_s − 2 (continuous at 30 s⁻¹).  Default f_cm: the paper's ≈ 22 MPa."""
    a = 1.0 / (5.0 + 9.0 * _strength(f_cm, "f_cm") / 10.0)
    x = _rate(rate) / 30e-6
    return np.where(x * 30e-6 <= 30.0, x ** (1.026 * a), 10 ** (6.156 * a - 2.0) * x ** (1 / 3))


def ceb1990_tension(rate, f_cm=22.0):
    """CEB-FIP Model Code 1990, §2.1.6.4.2: f_ct,imp / f_ctm = (ε̇/ε̇0)^(1.016 δ_s) for
    ε̇ ≤ 30 s⁻¹, β_s (ε̇/ε̇0)^(1/3) above; ε̇0 = 3·10⁻⁶ s⁻¹, δ_s = 1/(10 + 6 f_cm/10 MPa),
    log10 β_s = 7.11 δ_s − 2.33 (the rounded constants leave a < 1 % step at 30 s⁻¹)."""
    d = 1.0 / (10.0 + 6.0 * _strength(f_cm, "f_cm") / 10.0)
    x = _rate(rate) / 3e-6
    return np.where(x * 3e-6 <= 30.0, x ** (1.016 * d), 10 ** (7.11 * d - 2.33) * x ** (1 / 3))


def malvar_ross1998_tension(rate, f_c=22.0):
    """Malvar & Ross (1998), ACI Materials Journal 95(6) 735-739: DIF = (ε̇/ε̇s)^δ for
    ε̇ ≤ 1 s⁻¹, β (ε̇/ε̇s)^(1/3) above; ε̇s = 10⁻⁶ s⁻¹, δ = 1/(1 + 8 f'c/10 MPa),
    log10 β = 6 δ − 2 (continuous at 1 s⁻¹).  Default f'c: the paper's ≈ 22 MPa."""
    d = 1.0 / (1.0 + 8.0 * _strength(f_c, "f_c") / 10.0)
    x = _rate(rate) / 1e-6
    return np.where(x * 1e-6 <= 1.0, x**d, 10 ** (6.0 * d - 2.0) * x ** (1 / 3))


# each code's quasi-static rate ε̇0 (1/s), where its DIF is 1 by definition
fib2010_compression.static_rate = 30e-6
fib2010_tension.static_rate = 1e-6
ceb1990_compression.static_rate = 30e-6
ceb1990_tension.static_rate = 3e-6
malvar_ross1998_tension.static_rate = 1e-6

COMPRESSION = {"fib MC2010": fib2010_compression, "CEB-FIP MC1990": ceb1990_compression}
TENSION = {
    "fib MC2010": fib2010_tension,
    "CEB-FIP MC1990": ceb1990_tension,
    "Malvar & Ross 1998": malvar_ross1998_tension,
}
"""The reference curves per loading mode (name -> function of the strain rate)."""


def column(name: str) -> str:
    """The table column of a reference curve: ``"fib MC2010"`` -> ``"dif_fib_mc2010"``."""
    slug = "".join(c if c.isalnum() else "_" for c in name.lower().replace("&", ""))
    return "dif_" + "_".join(part for part in slug.split("_") if part)


def rereferenced(mode: str, rate, reference_rate: float) -> dict:
    """Each code's DIF of ``mode`` at ``rate`` (1/s) divided by its value at ``reference_rate``
    (1/s), so that it is 1 where the bench's DIF is 1 (the bench divides by its own strength at
    the slowest rate it ran, not at each code's ε̇0).  Below its ε̇0 a code's strength is the
    quasi-static one (its formula is not extrapolated to DIF < 1): both rates are taken at
    least at ε̇0, so a reference rate below every ε̇0 gives each code's own DIF.  ``rate`` and
    ``reference_rate`` may be arrays of the same shape (a reference per row).  Keys:
    ``column(name)``."""
    if mode not in ("compression", "tension"):
        raise ValueError(f"mode = {mode!r} must be 'compression' or 'tension'")
    curves = COMPRESSION if mode == "compression" else TENSION
    r, ref = _rate(rate), _rate(reference_rate, "reference_rate")
    return {
        column(name): f(np.maximum(r, f.static_rate)) / f(np.maximum(ref, f.static_rate)) for name, f in curves.items()
    }
