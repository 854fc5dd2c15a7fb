"""Protocol builders: the histories they make, and a clear error for each bad argument."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from cslbench import protocols
from materials.effective import effective_strain


@given(st.floats(-math.pi / 2, math.pi / 2), st.floats(1e-7, 10.0), st.floats(0.1, 1.0))
def test_monotonic_has_the_requested_effective_rate_and_angle(omega, rate, alpha):
    pr = protocols.monotonic(omega, rate, max_strain=1e-3, alpha=alpha, strain_step=1e-5)
    eps, _, _, om = (np.asarray(a) for a in effective_strain(pr.value, alpha))
    np.testing.assert_allclose(eps[-1], 1e-3, rtol=1e-12)
    np.testing.assert_allclose(np.diff(eps) / np.diff(pr.time), rate, rtol=1e-9)
    np.testing.assert_allclose(om[1:], omega, atol=1e-12)
    assert pr.n_steps == 100 and pr.control == ("strain",) * 3


def test_rate_jump_changes_rate_by_factor():
    pr = protocols.rate_jump("tension", 1e-4, 1000.0, 1e-3, max_strain=2e-3, alpha=0.25, strain_step=1e-5)
    rate = np.diff(pr.value[:, 0]) / np.diff(pr.time)
    np.testing.assert_allclose(rate[:100], 1e-4, rtol=1e-9)
    np.testing.assert_allclose(rate[100:], 1e-1, rtol=1e-9)


def test_cyclic_path():
    pr = protocols.cyclic("shear", 1e-3, [1e-4, 3e-4], unload_to=2e-5, alpha=0.25, strain_step=1e-5)
    eps = np.asarray(effective_strain(pr.value, 0.25)[0])
    turning = eps[1:-1][(np.diff(eps)[:-1] * np.diff(eps)[1:]) < 0]
    np.testing.assert_allclose(turning, [1e-4, 2e-5], rtol=1e-9)
    assert eps[-1] == pytest.approx(3e-4)


def test_history_and_hold_stress():
    pr = protocols.history(
        [0, 1, 2], [[0, 0, 0], [1, 2, 3], [2, 2, 2]], ("strain", "stress", "strain"), steps_per_segment=[2, 4]
    )
    np.testing.assert_allclose(pr.time, [0, 0.5, 1, 1.25, 1.5, 1.75, 2])
    np.testing.assert_allclose(pr.value[1], [0.5, 1, 1.5])
    held = protocols.hold_stress(protocols.monotonic("tension", 1.0, alpha=0.25), ("strain", "stress", "stress"))
    assert held.control == ("strain", "stress", "stress") and np.all(held.value[:, 1:] == 0)


BAD = [
    (lambda: protocols.history([0, 1, 1], np.zeros((3, 3))), "strictly increasing"),
    (lambda: protocols.history([0, 2, 1], np.zeros((3, 3))), r"times\[2\]"),
    (lambda: protocols.history([0, 1], np.zeros((3, 3))), "values has shape"),
    (lambda: protocols.history([0], np.zeros((1, 3))), "at least 2"),
    (lambda: protocols.history([0, 1], [[1, 0, 0], [2, 0, 0]]), r"values\[0\]"),
    (lambda: protocols.history([0, 1], np.zeros((2, 3)), "force"), "control"),
    (lambda: protocols.history([0, 1], np.zeros((2, 3)), ("strain", "stress")), "control"),
    (lambda: protocols.history([0, 1], np.zeros((2, 3)), steps_per_segment=0), "steps_per_segment"),
    (lambda: protocols.history([0, float("nan")], np.zeros((2, 3))), "finite"),
    (lambda: protocols.monotonic("tension", 0.0), "rate = 0.0"),
    (lambda: protocols.monotonic("tension", -1.0), "rate"),
    (lambda: protocols.monotonic("tension", 1.0, max_strain=-1e-3), "max_strain"),
    (lambda: protocols.monotonic("tension", 1.0, strain_step=0.0), "strain_step"),
    (lambda: protocols.monotonic("sideways", 1.0), "direction = 'sideways'"),
    (lambda: protocols.monotonic(2.0, 1.0), "direction = 2.0 rad"),
    (lambda: protocols.monotonic("tension", 1.0, alpha=0.0), "alpha"),
    (lambda: protocols.cyclic("tension", 1.0, [2e-4, 1e-4]), "peaks"),
    (lambda: protocols.cyclic("tension", 1.0, [2e-4], unload_to=3e-4), "unload_to"),
    (lambda: protocols.rate_jump("tension", 1.0, 0.0, 1e-4), "factor"),
    (lambda: protocols.rate_jump("tension", 1.0, 10.0, 1e-2, max_strain=1e-3), "jump_strain"),
    (lambda: protocols.hold_stress(protocols.monotonic("tension", 1.0), ("strain", "x", "strain")), "control"),
]


@pytest.mark.parametrize("build, message", BAD)
def test_bad_input_names_the_argument(build, message):
    with pytest.raises(ValueError, match=message):
        build()


def test_from_csv(tmp_path):
    f = tmp_path / "h.csv"
    f.write_text("time_s,strain_N,stress_M_MPa,strain_L\n0,0,0,0\n1,1e-4,0.5,0\n")
    pr = protocols.from_csv(f, steps_per_segment=10)
    assert pr.control == ("strain", "stress", "strain") and pr.n_steps == 10
    f.write_text("time_s,strain_N,stress_N_MPa,strain_M,strain_L\n0,0,0,0,0\n1,1,1,0,0\n")
    with pytest.raises(ValueError, match="exactly one of strain_N, stress_N_MPa"):
        protocols.from_csv(f)
    f.write_text("t,strain_N,strain_M,strain_L\n0,0,0,0\n")
    with pytest.raises(ValueError, match="time_s"):
        protocols.from_csv(f)
    with pytest.raises(ValueError, match="no such file"):
        protocols.from_csv(tmp_path / "none.csv")
