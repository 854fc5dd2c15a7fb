"""Mixed strain/stress control of a strut: held stresses, analytic strains, clear errors."""

import numpy as np
import pytest
from helpers import run_strut, series_modulus

import materials
from cslbench import protocols
from integrators import ConvergenceError, NonFiniteStateError


@pytest.mark.parametrize("law_cls", [materials.Elastic, materials.CSL, materials.RateCSL])
def test_held_shear_stress_elastic_range(paper, law_cls):
    """ε_N ramps while σ_M is held at τ: in the elastic range ε_M = τ/(α E0) exactly."""
    p = paper.csl
    tau = 1.5
    pr = protocols.history([0, 1, 3], [[0, 0, 0], [2e-5, tau, 0], [4e-5, tau, 0]], ("strain", "stress", "strain"))
    df = run_strut(law_cls(p), pr)
    E0 = series_modulus(10.0, 6.0, 6.0, p.E_a, p.E_c)
    held = df["stress_M_MPa"].to_numpy()[1:]
    target = np.interp(df["time_s"].to_numpy()[1:], [0, 1, 3], [0, tau, tau])
    np.testing.assert_allclose(held, target, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(df["strain_M"].to_numpy()[1:], target / (p.alpha * E0), rtol=1e-9)


def test_stress_controlled_normal_component(paper):
    p = paper.csl
    E0 = series_modulus(10.0, 6.0, 6.0, p.E_a, p.E_c)
    pr = protocols.history([0, 1], [[0, 0, 0], [4.0, 0, 0]], ("stress", "strain", "strain"))
    df = run_strut(materials.CSL(p), pr)
    np.testing.assert_allclose(df["strain_N"].iloc[-1], 4.0 / E0, rtol=1e-9)


def test_free_shear_through_softening(paper):
    """Tension with σ_M = σ_L = 0 held: shear stays zero through the whole softening."""
    p = paper.csl
    pr = protocols.hold_stress(
        protocols.monotonic("tension", 1e-3, max_strain=2e-3, alpha=p.alpha), ("strain", "stress", "stress")
    )
    df = run_strut(materials.RateCSL(p), pr)
    assert np.max(np.abs(df[["stress_M_MPa", "stress_L_MPa"]].to_numpy())) <= 1e-9
    assert df["effective_stress_MPa"].max() > p.sigma_t  # it did load and soften
    assert df["effective_stress_MPa"].iloc[-1] < 0.1 * p.sigma_t


def test_stress_above_strength_is_a_clear_error(paper):
    p = paper.csl
    pr = protocols.history([0, 1], [[0, 0, 0], [10.0, 0, 0]], ("stress", "strain", "strain"), steps_per_segment=50)
    with pytest.raises(ConvergenceError, match=r"step \d+ of 50 \(t = .* s.*residual") as info:
        run_strut(materials.CSL(p), pr)
    partial = info.value.partial
    assert 0 < len(partial["time_s"]) < 51
    assert np.all(partial["stress"][:, 0] <= p.sigma_t + 1e-9)


def test_non_finite_state_is_reported(paper):
    """An absurd compressive strain overflows the stress: the run stops naming the step
    instead of returning NaNs, and keeps the rows before it."""
    p = paper.csl
    pr = protocols.history([0, 1], [[0, 0, 0], [-1e305, 0, 0]], "strain", steps_per_segment=10)
    with pytest.raises(NonFiniteStateError, match=r"step \d+ of 10") as info:
        run_strut(materials.CSL(p), pr)
    assert np.all(np.isfinite(info.value.partial["stress"]))
