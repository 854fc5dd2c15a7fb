"""A single strut between two spherical particles."""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from materials import StrutGeometry

from ..kinematics import strut_forces, strut_frames, strut_strains
from .base import Specimen

DEFAULT_LENGTH_MM = 10.0
"""Default strut length, mm: a typical centre distance of the 4-16 mm Dilger aggregate."""
DEFAULT_DIAMETER_MM = 6.0
"""Default particle diameter, mm (both ends): l_a = 6 mm, l_c = 4 mm at the default length."""


class SingleStrut(Specimen):
    """One strut along the global x axis, particle 1 at the origin.

    Its strain components are driven directly by a protocol; ``strain``/``forces``
    give the rigid-particle kinematics for checks (e.g. rigid-body motion).

    Arguments:
        length: centre distance l, mm (> (d1 + d2)/2).
        d1, d2: particle diameters, mm.
        area: cross-section, mm² (scales forces only).
    """

    positions: jnp.ndarray
    struts: StrutGeometry
    frames: jnp.ndarray
    centre: jnp.ndarray
    d1: float
    d2: float

    def __init__(self, length=DEFAULT_LENGTH_MM, d1=DEFAULT_DIAMETER_MM, d2=DEFAULT_DIAMETER_MM, area=1.0):
        self.struts = StrutGeometry.from_diameters(length, d1, d2, area)
        x = np.array([[0.0, 0.0, 0.0], [float(length), 0.0, 0.0]])
        self.positions = jnp.asarray(x)
        self.frames = jnp.asarray(strut_frames(x[:1], x[1:]))
        self.centre = self.positions[:1] + self.frames[:, 0] * self.struts.l1[:, None]
        self.d1, self.d2 = float(d1), float(d2)

    _ends = np.array([[0, 1]])

    def strain(self, u, theta):
        return strut_strains(u, theta, self._ends, self.positions, self.centre, self.frames, self.struts.l)

    def forces(self, stress):
        return strut_forces(stress, self.struts.area, self._ends, self.positions, self.centre, self.frames, 2)

    def describe(self) -> dict:
        return {
            "kind": "single-strut",
            "length_mm": float(self.struts.l[0]),
            "d1_mm": self.d1,
            "d2_mm": self.d2,
            "l_a_mm": float(self.struts.l_a[0]),
            "l_c_mm": float(self.struts.l_c[0]),
            "area_mm2": float(self.struts.area[0]),
        }
