"""What an integrator reads: the specimen and loading-protocol interfaces.

They are declared here, beside the integrators that consume them, so that an integrator
reads nothing that is not declared (no attribute probing) and the layers keep pointing one
way: ``cslbench`` (concrete specimens, protocol builders) → ``integrators`` → ``materials``.

- ``AbstractSpecimen``: particles and struts with rigid-particle kinematics
  (``cslbench.specimens.SingleStrut``);
- ``AbstractLatticeSpecimen``: a specimen the lattice integrators can step: lumped masses,
  the assembled elastic stiffness, strut blocks (``cslbench.specimens.LatticeSpecimen``);
- ``AbstractProtocol`` with its two kinds ``AbstractStrutProtocol`` (for ``StrutControl``)
  and ``AbstractLatticeProtocol`` (for the lattice integrators); the concrete ones and their
  builders are in ``cslbench.protocols``.
"""

from __future__ import annotations

import abc

import equinox as eqx
import numpy as np
from jaxtyping import Array, Float

from materials import LoadingSpan, StrutGeometry


class AbstractSpecimen(eqx.Module):
    """A set of rigid particles joined by struts.

    - ``positions``: (p, 3) particle centres, mm; ``struts``: the ``StrutGeometry``
      of the n struts; ``ends``: (n, 2) the particle indices of each strut; particle motions are (p, 3) translations u (mm) and (p, 3)
      small rotations θ (rad).
    - ``strain(u, theta)`` returns the (n, 3) strut strains in the local (N, M, L)
      frames; ``forces(stress)`` its exact transpose: (p, 3) forces (N) and (p, 3)
      moments (N·mm) from (n, 3) strut stresses (MPa).
    - ``table(rows, material)``: the integrator's ``Rows`` as the tidy columns of a
      result (units in the names), in order.
    - ``describe()`` is a JSON-ready dict for result metadata.
    """

    positions: eqx.AbstractVar[Float[Array, "p 3"]]
    struts: eqx.AbstractVar[StrutGeometry]
    ends: eqx.AbstractVar[np.ndarray]

    @abc.abstractmethod
    def strain(self, u, theta) -> Float[Array, "n 3"]:
        """Strut strains from particle translations and rotations."""

    @abc.abstractmethod
    def forces(self, stress) -> tuple[Float[Array, "p 3"], Float[Array, "p 3"]]:
        """Particle forces and moments from strut stresses."""

    @abc.abstractmethod
    def table(self, rows, material) -> dict[str, np.ndarray]:
        """Columns (name with unit -> (rows,) array) of the tidy table of a run's ``Rows``."""

    @abc.abstractmethod
    def describe(self) -> dict:
        """JSON-ready description (kind, sizes, seed...)."""


class AbstractLatticeSpecimen(AbstractSpecimen):
    """A lattice the explicit and inertia-free integrators can step.

    - ``mass``: (p, 6) lumped masses (t) on the translations and the diagonal of the
      rotational inertia (t·mm²) on the rotations;
    - ``stiffness_matrix(k)``: the sparse (6p, 6p) stiffness of strut stiffnesses ``k``
      ((n, 3) diagonal or (n, 3, 3) tangent, MPa), N/mm and N·mm/rad;
    - ``split(bounds)``: the struts ``bounds[b] <= i < bounds[b + 1]`` as one specimen each,
      over all particles; their forces add up to the lattice's (``integrators.blocks``).
    """

    @property
    @abc.abstractmethod
    def mass(self) -> np.ndarray:
        """(p, 6) lumped masses and rotational inertias (t, t·mm²)."""

    @abc.abstractmethod
    def stiffness_matrix(self, strut_stiffness):
        """Sparse global stiffness (6p x 6p) of the strut stiffness, MPa."""

    @abc.abstractmethod
    def split(self, bounds) -> tuple[AbstractSpecimen, ...]:
        """One specimen per strut block."""


class AbstractProtocol(abc.ABC):
    """A loading history an integrator steps a specimen through.

    What a law needs to know of it before a run is its ``span()``
    (``materials.LoadingSpan``): the duration (the Maxwell law's E*_c, η*_c) and the
    shortest step to resolve (the MS law's Kelvin chain).
    """

    @property
    @abc.abstractmethod
    def duration_s(self) -> float:
        """Loading time from the virgin state to the end, s."""

    @property
    @abc.abstractmethod
    def shortest_step_s(self) -> float:
        """The shortest time step the law must resolve, s (> 0)."""

    @abc.abstractmethod
    def describe(self) -> dict:
        """JSON-ready description for result metadata."""

    def span(self) -> LoadingSpan:
        """What a law's ``build`` reads of this protocol."""
        return LoadingSpan(duration_s=float(self.duration_s), shortest_step_s=float(self.shortest_step_s))


class AbstractStrutProtocol(AbstractProtocol):
    """The (N, M, L) history of one strut, read by ``StrutControl``.

    Attributes every implementation has:

    - ``time``: (N+1,) strictly increasing step end times, s; ``time[0]`` is the virgin state;
    - ``value``: (N+1, 3) targets of (N, M, L): strain (-) or stress (MPa) by ``control``;
    - ``control``: per component ``"strain"`` or ``"stress"``; ``stress_controlled``: its (3,) mask.
    """

    time: np.ndarray
    value: np.ndarray
    control: tuple[str, str, str]

    @property
    def stress_controlled(self) -> np.ndarray:
        return np.array([c == "stress" for c in self.control])


class AbstractLatticeProtocol(AbstractProtocol):
    """A lattice test, read by ``ExplicitDynamics``, ``DynamicRelaxation`` and the load-stepping
    integrators.

    Attributes every implementation has:

    - ``prescribed``: (k, 2) (particle, dof) pairs whose motion is prescribed;
    - ``prescribed_velocity``: (k,) their velocities, mm/s (rad/s), reached after ``ramp``;
    - ``duration``: loading time, s; ``ramp``: half-cosine start, s (0: sudden);
    - ``observations``: name -> (force (j, 2), weights (j,), displacement (j, 2), weights (j,)):
      each recorded value is Σ w f_int + Σ w q;
    - ``stop``: None or a callable on the recorded rows (``rows[name]``: the column's values
      so far) that ends the run;
    - ``jump``: None or a callable on the recorded rows returning a rate factor once;
    - ``times``: None or the step times (s) of the load-stepping integrators;
    - ``control``: None or a load control ``(observation name, target(t))``;
    - ``hinge``: None or (k,) lever arms (mm) of the prescribed entries about a hinge: the
      driven platen, rigid, is free to rotate about it (explicit integrators only).
    """

    prescribed: np.ndarray
    prescribed_velocity: np.ndarray
    duration: float
    ramp: float
    observations: dict
    stop: object
    jump: object
    times: object
    control: object
    hinge: object
