"""A single strut between two spherical particles."""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from integrators.interfaces import AbstractSpecimen
from materials import StrutGeometry
from materials.effective import effective_strain, effective_stress

from ..constants import DEFAULT_DIAMETER_MM, DEFAULT_LENGTH_MM  # (re-exported: the defaults live there, JAX-free)
from ..lattice.geometry import strut_frames
from .kinematics import strut_forces, strut_strains


class SingleStrut(AbstractSpecimen):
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
    ends: np.ndarray

    def __init__(self, length=DEFAULT_LENGTH_MM, d1=DEFAULT_DIAMETER_MM, d2=DEFAULT_DIAMETER_MM, area=1.0):
        self.struts = StrutGeometry.from_diameters(length, d1, d2, area)
        x = np.array([[0.0, 0.0, 0.0], [float(length), 0.0, 0.0]])
        self.positions = jnp.asarray(x)
        self.frames = jnp.asarray(strut_frames(x[:1], x[1:]))
        self.centre = self.positions[:1] + self.frames[:, 0] * self.struts.l1[:, None]
        self.d1, self.d2 = float(d1), float(d2)
        self.ends = np.array([[0, 1]])

    def strain(self, u, theta):
        return strut_strains(u, theta, self.ends, self.positions, self.centre, self.frames, self.struts.l)

    def forces(self, stress):
        return strut_forces(stress, self.struts.area, self.ends, self.positions, self.centre, self.frames, 2)

    def table(self, raw, material) -> dict:
        """Time, the (N, M, L) components, shear resultants, the effective values at the
        law's α, ω and the solver's iterations and residual."""
        strain, stress = raw["strain"], raw["stress"]
        alpha = material.alpha
        eps, *_, omega = (np.asarray(a) for a in effective_strain(strain, alpha))
        cols = {"time_s": raw["time_s"]}
        for k, c in enumerate("NML"):
            cols[f"strain_{c}"] = strain[:, k]
        for k, c in enumerate("NML"):
            cols[f"stress_{c}_MPa"] = stress[:, k]
        cols["strain_T"] = np.hypot(strain[:, 1], strain[:, 2])
        cols["stress_T_MPa"] = np.hypot(stress[:, 1], stress[:, 2])
        cols["effective_strain"] = eps
        cols["effective_stress_MPa"] = np.asarray(effective_stress(stress, alpha))
        cols["omega_rad"] = omega
        cols["newton_iterations"] = raw["newton_iterations"]
        cols["residual_MPa"] = raw["residual_MPa"]
        return cols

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
