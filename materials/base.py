"""The strut-law interface and the per-strut geometry it reads."""

from __future__ import annotations

import abc

import equinox as eqx
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float, PyTree

from .parameters import _Range, check_range


class StrutGeometry(eqx.Module):
    """Geometry of ``n`` struts, each an (n,) float64 array, lengths in mm, area in mm².

    - ``l``: strut length (distance between the two particle centres);
    - ``l1``, ``l2``: distances from particle 1 and 2 to the interaction point,
      l1 = l D1/(D1 + D2), l2 = l - l1;
    - ``l_a`` = (D1 + D2)/2: aggregate length inside the strut; ``l_c`` = l - l_a:
      mortar length (>= 0; zero for touching particles);
    - ``area``: cross-section (tessellation facet projected normal to the strut).
    """

    l: Float[Array, " n"]
    l1: Float[Array, " n"]
    l2: Float[Array, " n"]
    l_a: Float[Array, " n"]
    l_c: Float[Array, " n"]
    area: Float[Array, " n"]

    def __check_init__(self):
        check_range("l", self.l, _Range(0.0, np.inf, "mm"))
        check_range("l_a", self.l_a, _Range(0.0, np.inf, "mm", lo_open=False))
        check_range("l_c", self.l_c, _Range(0.0, np.inf, "mm", lo_open=False))
        check_range("area", self.area, _Range(0.0, np.inf, "mm^2"))

    @classmethod
    def from_diameters(cls, l, d1, d2, area=1.0) -> "StrutGeometry":
        """Struts of length ``l`` (mm) between spheres of diameters ``d1``, ``d2`` (mm).

        Raises ``ValueError`` if the particles overlap (l < (d1 + d2)/2).
        """
        l, d1, d2, area = (jnp.atleast_1d(jnp.asarray(a, dtype=jnp.float64)) for a in (l, d1, d2, area))
        l, d1, d2, area = jnp.broadcast_arrays(l, d1, d2, area)
        check_range("d1", d1, _Range(0.0, np.inf, "mm"))
        check_range("d2", d2, _Range(0.0, np.inf, "mm"))
        l_a = 0.5 * (d1 + d2)
        if np.any(np.asarray(l) < np.asarray(l_a)):
            i = int(np.argmax(np.asarray(l) < np.asarray(l_a)))
            raise ValueError(
                f"l = {float(l[i])!r} mm is shorter than (d1 + d2)/2 = {float(l_a[i])!r} mm "
                f"for strut {i}: the particles would overlap"
            )
        l1 = l * d1 / (d1 + d2)
        return cls(l=l, l1=l1, l2=l - l1, l_a=l_a, l_c=l - l_a, area=area)

    @property
    def n(self) -> int:
        return self.l.shape[0]


def elastic_modulus(struts: StrutGeometry, E_a, E_c):
    """Normal modulus of the strut, series coupling of aggregate and mortar (Eq 2), MPa.

    E0 = l / (l_a/E_a + l_c/E_c).
    """
    return struts.l / (struts.l_a / E_a + struts.l_c / E_c)


def diagonal_stiffness(E, alpha):
    """(n, 3) diagonal stiffness [E, αE, αE] of struts of normal modulus ``E`` (n,)."""
    return E[:, None] * jnp.array([1.0, alpha, alpha])


class Material(eqx.Module):
    """A strut constitutive law, batched over ``n`` struts.

    Contract:

    - ``strain`` and ``stress`` are ``(n, 3)`` float64 arrays of the components
      (N, M, L) in each strut's local frame; stress in MPa, strain dimensionless.
    - ``state`` is a pytree of arrays with leading dimension ``n`` holding what the
      law needs from the past (previous strain, effective stress, creep variables...).
      It must not change shape between steps, so a whole run can be one ``lax.scan``.
    - ``t`` (s) is the time at the end of the step and ``dt`` (s) the step length;
      ``dt = 0`` is allowed and then the law sees a zero strain rate.
    - ``update`` is pure and traceable: no Python control flow on values, no
      exceptions; geometry checks that can fail belong in ``init_state``.

    Parameters are pytree leaves, so a law can be ``jit``-ted, ``vmap``-ped over
    parameters and differentiated.
    """

    @abc.abstractmethod
    def init_state(self, struts: StrutGeometry) -> PyTree:
        """The virgin state of ``struts.n`` struts (zero strain, zero stress)."""

    @abc.abstractmethod
    def update(
        self,
        state: PyTree,
        strain: Float[Array, "n 3"],
        t,
        dt,
        struts: StrutGeometry,
    ) -> tuple[Float[Array, "n 3"], PyTree]:
        """Stress at the end of a step reaching total ``strain``, and the new state."""

    @abc.abstractmethod
    def elastic_stiffness(self, struts: StrutGeometry) -> Float[Array, "n 3"]:
        """Diagonal of the initial (unloading) stiffness in the (N, M, L) frame, MPa.

        Used for Newton fallbacks and stable explicit time steps.
        """
