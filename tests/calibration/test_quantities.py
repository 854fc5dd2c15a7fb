"""The target measurements and their derivatives on curves with closed forms."""

import numpy as np
import pytest

from cslbench.calibration.quantities import RunRows, measure

A, B = 2e4, 5e6  # σ = a ε − b ε² (compression): peak a²/4b at ε = a/2b
EPS = np.linspace(0.0, 3e-3, 61)


def _rows(a=A):
    sigma = -(a * EPS - B * EPS**2)
    d_sigma = -(a * EPS)[:, None]  # d σ / d log a
    zero = np.zeros_like(d_sigma)
    cols = {"sigma_A_MPa": sigma, "gauge_strain": -EPS, "lateral_strain": 0.2 * EPS}
    return RunRows(cols, {"sigma_A_MPa": d_sigma, "gauge_strain": zero, "lateral_strain": zero}, 1.0, 1.0)


def test_strength_is_the_parabolas_vertex_and_its_derivative():
    value, grad = measure("strength", [_rows()])
    assert value == pytest.approx(A**2 / (4 * B), rel=1e-12)
    assert grad[0] == pytest.approx(2 * value, rel=1e-12)  # ∝ a²
    strain, _ = measure("strain_at_peak", [_rows()])
    assert strain == pytest.approx(A / (2 * B), rel=1e-12)


def test_poisson_and_the_modulus_derivative_on_the_held_rows():
    assert measure("poisson", [_rows()])[0] == pytest.approx(0.2, rel=1e-12)
    value, grad = measure("modulus", [_rows()])
    # the chord slope a − b(ε_i + ε_j) over the held rows: its derivative along log a is a
    assert grad[0] == pytest.approx(A, rel=1e-12) and value < A


def test_dif_of_a_run_against_itself_is_one_and_does_not_move():
    value, grad = measure("dif", [_rows(), _rows()])
    assert value == pytest.approx(1.0, rel=1e-12) and abs(grad[0]) < 1e-12
