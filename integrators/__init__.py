"""Time stepping: advance a specimen and a material along a loading protocol.

One integrator per module, each named after what it does:

- ``StrutControl`` (``strut_control``): a single strut, strain/stress/mixed control;
- ``ExplicitDynamics`` (``explicit``): a lattice with inertia (central difference);
- ``DynamicRelaxation`` (``dynamic_relaxation``): a lattice without inertia, by damped
  pseudo-dynamics through the whole protocol;
- ``SteppedRelaxation`` (``stepped_relaxation``): a lattice without inertia, each load step
  relaxed to equilibrium with the elastic stiffness as mass, and its converged setting
  ``Equilibrium`` (registered ``quasistatic``, the recommended one);
- ``Newton`` (``newton``): a lattice without inertia, Newton equilibrium per load step.

Each returns ``Rows`` (``rows``); the stepping ones are ``AbstractStepper``s, run by the one
loop of ``loop``.
"""

import materials  # noqa: F401  (enables float64 before any array is made)

from .base import AbstractIntegrator as AbstractIntegrator
from .dynamic_relaxation import DynamicRelaxation as DynamicRelaxation
from .dynamic_relaxation import loading_frequency as loading_frequency
from .errors import ConvergenceError as ConvergenceError
from .errors import IntegrationError as IntegrationError
from .errors import NonFiniteStateError as NonFiniteStateError
from .errors import RunTooLong as RunTooLong
from .explicit import ExplicitDynamics as ExplicitDynamics
from .explicit import stable_time_step as stable_time_step
from .load_stepping import LoadStepping as LoadStepping
from .loop import AbstractStepper as AbstractStepper
from .newton import Newton as Newton
from .rows import Final as Final
from .rows import Rows as Rows
from .rows import Snapshot as Snapshot
from .stepped_relaxation import Equilibrium as Equilibrium
from .stepped_relaxation import SteppedRelaxation as SteppedRelaxation
from .strut_control import StrutControl as StrutControl
from .unknowns import Unknowns as Unknowns
