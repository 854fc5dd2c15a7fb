"""The law's admissible region as bounds of the fit (``calibration.admissible``), against a
hand computation on one strut: l = 10 mm between two 6 mm particles (l_a = 6, l_c = 4 mm),
the printed set (E_a = 300 000, E_c = 51 022.12 MPa, α = 0.25, σ_s = 18 MPa, G_s = 0.2 N/mm,
σ_t = 6 MPa, G_t = 0.04 N/mm).  E0 = 10/(6/300 000 + 4/51 022.12) = 101 629 MPa, so
l_s = 2 α E0 G_s/σ_s² = 31.37 mm and l_t = 2 E0 G_t/σ_t² = 225.8 mm: the strut is admissible
while G_s > 10/(2 · 0.25 · 101 629) · 18² = 0.063 76 N/mm."""

import math

import numpy as np
import pytest

import materials
from cslbench.calibration.admissible import SAFETY, admissible_box
from cslbench.calibration.evaluation import Evaluation
from cslbench.calibration.problem import Problem
from cslbench.calibration.report import missed
from cslbench.calibration.targets import Target
from materials import StrutGeometry

PS = materials.load_parameters()
STRUT = StrutGeometry.from_diameters(10.0, 6.0, 6.0, 1.0)
E0 = 10.0 / (6.0 / PS.csl.E_a + 4.0 / PS.csl.E_c)
G_S_MIN = 10.0 / (2 * 0.25 * E0) * 18.0**2


def _box(free, lower, upper, ps=PS):
    lo, hi, found = admissible_box(free, np.log(lower), np.log(upper), ps, [STRUT])
    return np.exp(lo), np.exp(hi), found


def test_hand_values():
    assert E0 == pytest.approx(101_629, rel=1e-5) and G_S_MIN == pytest.approx(0.06376, rel=1e-3)


def test_a_free_fracture_energy_gets_the_lower_bound_of_the_longest_strut():
    lo, hi, found = _box(["csl.G_s"], [0.02], [2.0])
    assert lo[0] == pytest.approx(SAFETY * G_S_MIN, rel=1e-12) and hi[0] == 2.0
    assert [(b.name, b.side) for b in found] == [("csl.G_s", "lower")]
    assert "long_strut_margin=0.99" in found[0].sentence() and "10 mm" in found[0].sentence()


def test_a_free_strength_gets_an_upper_bound():
    """σ_s < √(G_s/q_s) with q_s = 10/(2 α E0): √(0.2 · 2 · 0.25 · 101 629/10 / 1.001) = 31.86 MPa."""
    lo, hi, found = _box(["csl.sigma_s"], [1.8], [180.0])
    assert hi[0] == pytest.approx(math.sqrt(0.2 * 2 * 0.25 * E0 / 10.0 / SAFETY), rel=1e-12)
    assert hi[0] == pytest.approx(31.86, rel=1e-3) and lo[0] == 1.8 and found[0].side == "upper"


def test_both_free_keep_every_corner_admissible():
    lo, hi, _ = _box(["csl.G_s", "csl.sigma_s"], [0.02, 1.8], [2.0, 180.0])
    assert lo[0] / hi[1] ** 2 >= (G_S_MIN / 18.0**2) * (1 - 1e-12)  # the worst corner: the least G, the most σ
    assert lo[0] <= 0.2 <= hi[0] and lo[1] <= 18.0 <= hi[1] * (1 + 1e-12)  # the start stays inside


def test_untouched_where_admissible_or_with_a_margin():
    lo, hi, found = _box(["csl.G_s"], [0.1], [2.0])  # 0.1 > 0.0638: every point admissible
    assert lo[0] == pytest.approx(0.1) and not found
    margin = materials.load_parameters(**{"csl.long_strut_margin": 0.99})
    lo, _, found = _box(["csl.G_s"], [0.02], [2.0], margin)
    assert lo[0] == pytest.approx(0.02) and not found


def test_a_start_outside_the_region_is_refused_naming_the_option():
    low = materials.load_parameters(**{"csl.G_s": 0.05})
    with pytest.raises(ValueError, match="outside the law's admissible region.*long_strut_margin=0.99"):
        _box(["csl.sigma_s"], [1.8], [180.0], low)


def test_the_stop_names_an_active_admissibility_bound():
    """A fit ending on the admissibility bound says so, and what lifts it."""
    target = Target(quantity="strength", value=30.0, tolerance=0.03)
    problem = Problem([target], ["csl.G_s"], PS, particles_scale=0.15, seed=0, lattices=[STRUT])
    best = Evaluation(problem.lower.copy(), np.array([45.16]))
    (sentence,) = missed(problem, best, [("values", best)], "optimiser converged")
    assert "csl.G_s at its lower bound" in sentence and "l_s = 2 α E0 G_s/σ_s²" in sentence
    assert "long_strut_margin=0.99" in sentence


def test_a_fit_stopped_just_inside_the_bound_is_at_it():
    """The trust-region method stops strictly inside a bound it is pressed against (measured on
    the 30 MPa example: G_s 3.5e-4 above its long-strut bound): that is the bound, named; a
    parameter 1 % inside is not."""
    target = Target(quantity="strength", value=30.0, tolerance=0.03)
    problem = Problem([target], ["csl.G_s"], PS, particles_scale=0.15, seed=0, lattices=[STRUT])
    near = Evaluation(problem.lower + 3.5e-4, np.array([44.58]))
    (sentence,) = missed(problem, near, [("values", near)], "optimiser stopped short")
    assert "csl.G_s at its lower bound" in sentence
    inside = Evaluation(problem.lower + 0.01, np.array([44.58]))
    (sentence,) = missed(problem, inside, [("values", inside)], "optimiser stopped short")
    assert "lower bound" not in sentence and "no better point" in sentence
