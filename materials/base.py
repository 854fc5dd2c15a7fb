"""The strut-law interface and the per-strut geometry it reads."""

from __future__ import annotations

import abc
from dataclasses import dataclass
from dataclasses import fields as dataclass_fields
from typing import ClassVar

import equinox as eqx
import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float, PyTree

from .parameters import Parameter, check_range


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
        check_range("l", self.l, Parameter("mm", "a length"))
        check_range("l_a", self.l_a, Parameter("mm", "a length", lo_open=False))
        check_range("l_c", self.l_c, Parameter("mm", "a length", lo_open=False))
        check_range("area", self.area, Parameter("mm^2", "an area"))

    @classmethod
    def from_diameters(cls, l, d1, d2, area=1.0) -> StrutGeometry:
        """Struts of length ``l`` (mm) between spheres of diameters ``d1``, ``d2`` (mm).

        Raises ``ValueError`` if the particles overlap (l < (d1 + d2)/2).
        """
        l, d1, d2, area = (jnp.atleast_1d(jnp.asarray(a, dtype=jnp.float64)) for a in (l, d1, d2, area))
        l, d1, d2, area = jnp.broadcast_arrays(l, d1, d2, area)
        check_range("d1", d1, Parameter("mm", "a length"))
        check_range("d2", d2, Parameter("mm", "a length"))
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


def check_type(name: str, value, kind: type) -> None:
    """``TypeError`` naming the argument unless ``value`` is a ``kind`` (law constructors)."""
    if not isinstance(value, kind):
        raise TypeError(f"{name} must be a {kind.__module__}.{kind.__name__}, got {type(value).__name__} {value!r:.60}")


def elastic_modulus(struts: StrutGeometry, E_a, E_c):
    """Normal modulus of the strut, series coupling of aggregate and mortar (Eq 2), MPa.

    E0 = l / (l_a/E_a + l_c/E_c).
    """
    return struts.l / (struts.l_a / E_a + struts.l_c / E_c)


def diagonal_stiffness(E, alpha):
    """(n, 3) diagonal stiffness [E, αE, αE] of struts of normal modulus ``E`` (n,)."""
    return E[:, None] * jnp.array([1.0, alpha, alpha])


@dataclass(frozen=True)
class LoadingSpan:
    """What a law needs to know of the loading before a run, to set itself up.

    - ``duration_s``: loading time, s (> 0): the Maxwell law takes E*_c, η*_c from it
      (paper §5);
    - ``shortest_step_s``: the shortest time step to resolve, s (> 0): the MS law fits its
      Kelvin chain from it to the duration.

    Every ``cslbench`` protocol gives its own with ``protocol.span()``.
    """

    duration_s: float
    shortest_step_s: float

    def __post_init__(self):
        for name in ("duration_s", "shortest_step_s"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (np.isfinite(v) and v > 0):
                raise ValueError(f"{name} = {v!r} s must be a finite number > 0")
        if self.shortest_step_s > self.duration_s:
            raise ValueError(
                f"shortest_step_s = {self.shortest_step_s!r} s must not exceed duration_s = {self.duration_s!r} s"
            )


class AbstractMaterial(eqx.Module):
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

    Building from a parameter set: ``build(parameter_set, span, **options)`` is how every
    command and study makes a law by name (``cslbench.registry``); it reads the
    ``parameter_section`` table of the set (``"csl"`` for the built-in laws) and may use the
    loading's ``LoadingSpan``.  The default calls ``cls(parameter_set.section(...))``; a law
    that needs more (the loading duration, a solver) overrides it.  ``options`` are the
    command-line's law options (``solver``); a law ignores those it does not take.
    """

    parameter_section: ClassVar[str] = "csl"
    """The table of the parameter file this law reads (``[csl]`` for the built-in laws)."""

    @classmethod
    def parameter_names(cls) -> tuple[str, ...]:
        """The parameters the law reads, ``section.field`` (for ``cslbench laws``): every
        field of ``[csl]`` by default; a law with its own table lists its own."""
        if cls.parameter_section != "csl":
            return ()
        from .parameters import CSLParameters

        return tuple(f"csl.{f.name}" for f in dataclass_fields(CSLParameters))

    own_parameters: ClassVar[dict] = {}
    """A plugin law's declarations of its own table's fields, {field: ``materials.Parameter``}
    (unit, meaning, range): read by ``cslbench laws``, the docs and ``calibrate --free``."""

    @classmethod
    def parameter_declarations(cls) -> dict:
        """{``section.field``: ``materials.Parameter``} of every parameter the law reads
        (``parameter_names``): the built-in tables' from ``CSL_PARAMETERS`` and
        ``MS_PARAMETERS``, its own table's from ``own_parameters``; a field named but not
        declared is ``UNDECLARED`` (no unit, any number; not free-able)."""
        from .parameters import CSL_PARAMETERS, MS_PARAMETERS, UNDECLARED

        tables = {"csl": CSL_PARAMETERS, "ms": MS_PARAMETERS}
        out = {}
        for name in cls.parameter_names():
            section, _, field = name.partition(".")
            out[name] = tables.get(section, cls.own_parameters).get(field, UNDECLARED)
        return out

    @classmethod
    def build(cls, parameter_set, span: LoadingSpan | None = None, **options) -> AbstractMaterial:
        """The law from a ``ParameterSet`` for a loading of ``span`` (see the class docstring)."""
        return cls(parameter_set.section(cls.parameter_section))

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

    def check_times(self, times) -> None:
        """Raise ``ValueError`` if the law cannot run through the step end ``times`` (s);
        by default every time is fine (the MS law's Kelvin chain covers a bounded range)."""

    @property
    @abc.abstractmethod
    def alpha(self):
        """Shear-normal coupling α (-) of the law's effective strain ε = √(ε_N² + α ε_T²):
        results report effective strains and stresses with it, and strut protocols
        along a direction are built with it."""

    @abc.abstractmethod
    def elastic_stiffness(self, struts: StrutGeometry) -> Float[Array, "n 3"]:
        """Diagonal of the initial (unloading) stiffness in the (N, M, L) frame, MPa.

        Used for Newton fallbacks and stable explicit time steps.
        """
