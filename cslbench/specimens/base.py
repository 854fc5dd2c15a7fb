"""The specimen interface."""

from __future__ import annotations

import abc

import equinox as eqx
from jaxtyping import Array, Float

from materials import StrutGeometry


class Specimen(eqx.Module):
    """A set of rigid particles joined by struts.

    Contract:

    - ``positions``: (p, 3) particle centres, mm; ``struts``: the ``StrutGeometry``
      of the n struts; particle motions are (p, 3) translations u (mm) and (p, 3)
      small rotations θ (rad).
    - ``strain(u, theta)`` returns the (n, 3) strut strains in the local (N, M, L)
      frames; ``forces(stress)`` its exact transpose: (p, 3) forces (N) and (p, 3)
      moments (N·mm) from (n, 3) strut stresses (MPa).
    - ``describe()`` is a JSON-ready dict for result metadata.

    Which DOFs are driven and what is observed belong to each specimen (a single
    strut is driven directly in strain space; lattices add supports and reactions).
    """

    positions: eqx.AbstractVar[Float[Array, "p 3"]]
    struts: eqx.AbstractVar[StrutGeometry]

    @abc.abstractmethod
    def strain(self, u, theta) -> Float[Array, "n 3"]:
        """Strut strains from particle translations and rotations."""

    @abc.abstractmethod
    def forces(self, stress) -> tuple[Float[Array, "p 3"], Float[Array, "p 3"]]:
        """Particle forces and moments from strut stresses."""

    @abc.abstractmethod
    def describe(self) -> dict:
        """JSON-ready description (kind, sizes, seed...)."""
