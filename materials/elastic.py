"""The linear elastic strut law."""

from __future__ import annotations

from .base import AbstractMaterial, StrutGeometry, check_type, diagonal_stiffness, elastic_modulus
from .parameters import CSLParameters


class Elastic(AbstractMaterial):
    """σ_N = E0 ε_N, σ_{M,L} = α E0 ε_{M,L}, with E0 from Eq 2. Stateless (state ``()``).

    Arguments:
        params: ``CSLParameters``; only ``alpha``, ``E_a`` and ``E_c`` are used.
    """

    params: CSLParameters

    def __check_init__(self):
        check_type("params", self.params, CSLParameters)

    @classmethod
    def parameter_names(cls) -> tuple[str, ...]:
        return ("csl.alpha", "csl.E_a", "csl.E_c")

    def init_state(self, struts: StrutGeometry):
        return ()

    @property
    def alpha(self):
        return self.params.alpha

    def elastic_stiffness(self, struts: StrutGeometry):
        E0 = elastic_modulus(struts, self.params.E_a, self.params.E_c)
        return diagonal_stiffness(E0, self.params.alpha)

    def update(self, state, strain, t, dt, struts):
        return self.elastic_stiffness(struts) * strain, state
