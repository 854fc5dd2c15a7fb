"""The lattice shapes as instances: their areas from the paper's dimensions, scaling, and the
lattice each builds."""

import dataclasses

import numpy as np
import pytest

from cslbench import registry
from cslbench.specimens import AbstractLatticeShape, Notched, Prism


def test_the_paper_specimens_and_their_areas():
    """60 x 60 x 240 mm prism, gauge 160 mm (paper §6); 100 x 40 mm notched section with two
    12.5 mm notches: a 75 x 40 = 3000 mm² ligament."""
    prism, notched = Prism(), Notched()
    assert prism.size_mm == (60.0, 60.0, 240.0) and prism.gauge_mm == 160.0
    assert prism.loaded_area_mm2 == 3600.0 == prism.ligament_area_mm2
    assert notched.loaded_area_mm2 == 4000.0 and notched.ligament_area_mm2 == 3000.0
    assert notched.gauge_mm == 50.0
    assert registry.shape("notched") == notched and registry.shape("prism") == prism


def test_scaling_by_particles_multiplies_every_length_by_the_cube_root():
    """Eight times the particles: every length doubles, areas quadruple, the saw cuts stay."""
    big = Notched().scaled(8.0)
    np.testing.assert_allclose(big.size_mm, (200.0, 80.0, 200.0), rtol=1e-12)
    assert big.gauge_mm == pytest.approx(100.0, rel=1e-12)
    assert big.notch_depth_mm == 12.5 and big.notch_width_mm == 3.0
    assert big.ligament_area_mm2 == pytest.approx((200.0 - 25.0) * 80.0, rel=1e-12)
    with pytest.raises(dataclasses.FrozenInstanceError):
        big.gauge_mm = 1.0


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: Prism(size_mm=(60.0, 60.0)), r"size_mm = \(60.0, 60.0\) must be three finite lengths"),
        (lambda: Prism(size_mm=(60.0, -1.0, 240.0)), "size_mm"),
        (lambda: Prism(gauge_mm=300.0), r"gauge_mm = 300.0 must lie in \(0, 240\]"),
        (lambda: Notched(notch_depth_mm=50.0), r"notch_depth_mm = 50.0 must lie in \(0, 50\)"),
        (lambda: Notched(notch_width_mm=0.0), r"notch_width_mm = 0.0 must lie in \(0, 100\)"),
        (lambda: Prism(size_mm=("a", "b", "c")), "size_mm = \\('a', 'b', 'c'\\) must be three"),
        (lambda: Prism(size_mm=None), "size_mm = None must be three"),
        (lambda: Prism(gauge_mm="10"), "gauge_mm = '10' must lie in"),
        (lambda: Prism(gauge_mm=True), "gauge_mm = True must lie in"),
        (lambda: Notched(notch_depth_mm="5"), "notch_depth_mm = '5' must lie in"),
        (lambda: Prism().scaled(-1), "particles_scale = -1 must be a finite number > 0"),
    ],
)
def test_a_shape_that_cannot_exist_is_refused_naming_the_field(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_a_shape_builds_the_lattice_of_its_size():
    """The lattice's nodes span the shape's box exactly: its surface nodes lie on the faces."""
    shape = Prism().scaled(0.1)
    data = shape.build(seed=0)
    np.testing.assert_allclose(np.min(data.positions, axis=0), 0.0, atol=1e-9)
    np.testing.assert_allclose(np.max(data.positions, axis=0), shape.size_mm, rtol=1e-12)
    assert isinstance(shape, AbstractLatticeShape)
