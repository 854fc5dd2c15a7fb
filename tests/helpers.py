"""Small helpers shared by the tests: independent restatements of Eq 2 and a driver."""

import math

import numpy as np

import cslbench
from integrators import StrutControl


def series_modulus(l, d1, d2, E_a, E_c):
    """Eq 2 in plain floats: E0 = E_c l/(r l_a + l_c), r = E_c/E_a."""
    l_a = 0.5 * (d1 + d2)
    return E_c * l / ((E_c / E_a) * l_a + (l - l_a))


def tiny_lattice_run(**inputs) -> dict:
    """The inputs of a lattice_run of a few seconds (small prism, two Newton steps), for sweeps."""
    return {
        "specimen": "prism",
        "mode": "tension",
        "rate": 1e-3,
        "particles_scale": 0.15,
        "max_strain": 5e-5,
        "snapshots": 0,
        "integrator": "newton",
        "steps": 2,
        **inputs,
    }


def run_strut(law, protocol, length=10.0, d1=6.0, d2=6.0):
    return cslbench.run(cslbench.SingleStrut(length, d1, d2), law, StrutControl(), protocol, progress=False).data


def trapezoid(y, x):
    y, x = np.asarray(y), np.asarray(x)
    return float(np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(x)))


def char_lengths(E0, p):
    return 2 * E0 * p.G_t / p.sigma_t**2, 2 * p.alpha * E0 * p.G_s / p.sigma_s**2


def rate_factor(rate, l, p):
    """Eq 10 in plain floats."""
    return 1.0 + p.c1 * math.asinh(l * abs(rate) / p.c0)


def assert_clapeyron(out, area):
    """A linear elastic load-stepped run: external work = stored elastic energy = ½ F δ
    (Clapeyron's theorem, F = σ_A × ``area`` at the driven end, δ its displacement), nothing
    dissipated, no kinetic energy."""
    clapeyron = 0.5 * out["sigma_A_MPa"] * area * out["end_displacement_mm"]
    np.testing.assert_allclose(out["external_work_Nmm"], clapeyron, rtol=1e-6, atol=1e-12)
    np.testing.assert_allclose(out["elastic_energy_Nmm"], clapeyron, rtol=1e-6, atol=1e-12)
    assert np.max(np.abs(out["dissipated_energy_Nmm"])) < 1e-6 * clapeyron.max()
    assert not np.any(out["kinetic_energy_Nmm"]) and not np.any(out["damping_energy_Nmm"])
