"""The bench's lattice specimens: the Dilger prism and the notched tension specimen."""

from __future__ import annotations

from .build import LatticeData, build_lattice
from .geometry import Shape
from .mix import MixDesign

PRISM_SIZE_MM = (60.0, 60.0, 240.0)
"""Dilger prism, loaded along z (paper §6)."""
GAUGE_LENGTH_MM = 160.0
"""Central gauge length of the prism's nominal strain (paper §6)."""
NOTCHED_SIZE_MM = (100.0, 40.0, 100.0)
"""Notched tension specimen: width x 100, thickness y 40 (paper), height z 100, loaded along z.
[assumption] The paper's Fig. 3a is not in the text; with two side notches of 12.5 mm the
ligament is 75 mm x 40 mm = 3000 mm², so a nominal ligament strength of ~1.7 MPa (about
0.7 f_t of this concrete, f_t ≈ 2.4 MPa) gives the paper's ≈ 5 kN peak."""
NOTCH_DEPTH_MM = 12.5
NOTCH_WIDTH_MM = 3.0


def prism(seed: int, *, mix: MixDesign | None = None, size=PRISM_SIZE_MM, gap: float = 0.0) -> LatticeData:
    """The 60 x 60 x 240 mm prism of the Dilger concrete (≈ 2 000 coarse particles)."""
    return build_lattice(Shape(tuple(size)), mix or MixDesign.from_toml(), seed=seed, gap=gap)


def notched(
    seed: int,
    *,
    mix: MixDesign | None = None,
    size=NOTCHED_SIZE_MM,
    depth=NOTCH_DEPTH_MM,
    width=NOTCH_WIDTH_MM,
    gap: float = 0.0,
) -> LatticeData:
    """A direct-tension specimen with two side notches at mid-height (faces x = 0 and x = W)."""
    w, t, h = size
    if not (0 < depth < w / 2 and 0 < width < h):
        raise ValueError(f"notch depth {depth!r} mm must lie in (0, {w / 2}) and width {width!r} in (0, {h})")
    z0, z1 = 0.5 * (h - width), 0.5 * (h + width)
    notches = (((0.0, 0.0, z0), (depth, t, z1)), ((w - depth, 0.0, z0), (w, t, z1)))
    return build_lattice(Shape(tuple(size), notches), mix or MixDesign.from_toml(), seed=seed, gap=gap)
