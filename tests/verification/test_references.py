"""DIF reference curves: hand-computed values and continuity at the branch points."""

import numpy as np
import pytest

from cslbench.studies import references as R


def test_hand_computed_values():
    # fib MC2010 compression, 1e-3/s: (1e-3/3e-5)^0.014 = exp(0.014 ln 33.333) = exp(0.049092) = 1.05032
    assert R.fib2010_compression(1e-3) == pytest.approx(1.05032, rel=1e-5)
    # fib MC2010 tension, 1e-3/s: (1e3)^0.018 = 10^0.054 = 1.13240
    assert R.fib2010_tension(1e-3) == pytest.approx(1.13240, rel=1e-5)
    # fib MC2010 tension, 100/s: 0.0062 (1e8)^(1/3) = 0.0062 x 464.159 = 2.87779
    assert R.fib2010_tension(100.0) == pytest.approx(2.87779, rel=1e-5)
    # CEB 1990 compression, f_cm 30: alpha = 1/32, 1e-3/s: 33.333^(0.0320625) = exp(0.112429) = 1.11899
    assert R.ceb1990_compression(1e-3, f_cm=30.0) == pytest.approx(1.11899, rel=1e-5)
    # Malvar & Ross, f'c 30: delta = 1/25 = 0.04; 1e-3/s: (1e3)^0.04 = 10^0.12 = 1.31826
    assert R.malvar_ross1998_tension(1e-3, f_c=30.0) == pytest.approx(1.31826, rel=1e-5)
    # 10/s: beta = 10^(0.24 - 2) = 0.0173780; (1e7)^(1/3) = 215.443 -> 3.74398
    assert R.malvar_ross1998_tension(10.0, f_c=30.0) == pytest.approx(3.74398, rel=1e-5)
    # at the reference rates every DIF is 1
    for f, r0 in [
        (R.fib2010_compression, 30e-6),
        (R.fib2010_tension, 1e-6),
        (R.ceb1990_compression, 30e-6),
        (R.ceb1990_tension, 3e-6),
        (R.malvar_ross1998_tension, 1e-6),
    ]:
        assert f(r0) == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize(
    "f, knee, step",
    [
        (R.fib2010_compression, 30.0, 0.012),
        (R.fib2010_tension, 10.0, 1e-3),
        (R.ceb1990_compression, 30.0, 1e-9),
        (R.ceb1990_tension, 30.0, 0.01),
        (R.malvar_ross1998_tension, 1.0, 1e-9),
    ],
)
def test_branches_meet(f, knee, step):
    """The two branches meet at the knee (exactly where the code's constants are derived
    from continuity; within the published rounding otherwise)."""
    below, above = f(knee * (1 - 1e-12)), f(knee * (1 + 1e-12))
    assert abs(above / below - 1) <= step
    r = np.logspace(-9, 3, 400)
    assert np.all(np.diff(f(r)) >= -1e-12)  # increasing with the rate


def test_bad_rates_and_strengths():
    with pytest.raises(ValueError, match="rate"):
        R.fib2010_tension(-1.0)
    with pytest.raises(ValueError, match="f_cm"):
        R.ceb1990_compression(1.0, f_cm=0.0)


def test_rereferenced_codes_are_not_extrapolated_below_their_static_rate():
    """Divided by their value at the bench's reference rate, the codes are 1 there; below its
    ε̇0 a code's strength is the static one, so a reference rate below every ε̇0 (1e-9/s) gives
    each code's own DIF.  By hand, Malvar & Ross, f'c = 22 MPa, 10/s: δ = 1/18.6 = 0.0537634,
    β = 10^(6δ − 2) = 0.0210175, β (1e7)^(1/3) = 0.0210175 × 215.443 = 4.52808."""
    codes = R.rereferenced("tension", np.array([1e-9, 1e-7, 10.0]), 1e-9)
    assert codes["dif_malvar_ross_1998"] == pytest.approx([1.0, 1.0, 4.52808], rel=1e-5)
    assert codes["dif_fib_mc2010"][2] == pytest.approx(R.fib2010_tension(10.0), rel=1e-12)
    above = R.rereferenced("compression", np.array([1e-3]), 1e-4)  # both above ε̇0 = 3e-5: a plain ratio
    assert above["dif_fib_mc2010"][0] == pytest.approx(10**0.014, rel=1e-12)
    with pytest.raises(ValueError, match="mode"):
        R.rereferenced("shear", 1.0, 1.0)
