"""The target measurements and their derivatives on curves with closed forms."""

import numpy as np
import pytest

from cslbench.calibration.quantities import RunRows, derivative_caveat, measure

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


def _stepped(bad_row=None, rtol=1e-5):
    rows = _rows()
    rows.rtol = rtol
    rows.residual_ratio = np.full(EPS.size, 0.5 * rtol)
    if bad_row is not None:
        rows.residual_ratio[bad_row] = 100 * rtol  # a step accepted far above its tolerance
    return rows


def test_derivative_caveat_follows_the_steps_convergence_to_the_peak():
    peak = int(np.argmax(np.abs(_rows().columns["sigma_A_MPa"])))  # ε = a/2b: row 40
    assert peak == 40
    assert derivative_caveat("strength", [_stepped()]) is None
    assert derivative_caveat("modulus", [_stepped(bad_row=5)]) is None  # the elastic branch holds
    caveat = derivative_caveat("strength", [_stepped(bad_row=peak)])
    assert caveat is not None and "step 40" in caveat
    assert derivative_caveat("strength", [_stepped(bad_row=peak + 1)]) is not None  # the parabola reads it
    assert derivative_caveat("strength", [_stepped(bad_row=peak + 2)]) is None  # after the measured rows
    assert derivative_caveat("work_of_fracture_N_per_m", [_stepped(bad_row=peak + 2)]) is not None  # all rows
    assert derivative_caveat("dif", [_stepped(), _stepped(bad_row=3)]) is not None  # either run


def test_derivative_caveat_of_a_run_that_is_not_load_stepped():
    caveat = derivative_caveat("strength", [_rows()])  # no residual ratios: dynamic relaxation
    assert caveat is not None and "load-stepped" in caveat
    assert derivative_caveat("poisson", [_rows()]) is None
