"""Loading protocols: one concept (``AbstractProtocol``), two kinds.

- ``StrutProtocol`` and its builders (``monotonic``, ``cyclic``, ``rate_jump``, ``history``,
  ``from_csv``, ``hold_stress``, ``creep``, ``relaxation``, ``constant_rate``): the (N, M, L)
  history of one strut (``cslbench.protocols.strut``);
- ``LatticeProtocol`` and its builders ``lattice.uniaxial`` (a displacement-driven test,
  with optional stop and rate jump) and ``lattice.sustained`` (a held load, for creep)
  (``cslbench.protocols.lattice``).
"""

from integrators.interfaces import AbstractProtocol as AbstractProtocol

from . import lattice as lattice
from . import strut as strut
from .lattice import LatticeProtocol as LatticeProtocol
from .strut import COMPONENTS as COMPONENTS
from .strut import CONTROLS as CONTROLS
from .strut import DEFAULT_ALPHA as DEFAULT_ALPHA
from .strut import DEFAULT_CREEP_START_S as DEFAULT_CREEP_START_S
from .strut import DEFAULT_MAX_STRAIN as DEFAULT_MAX_STRAIN
from .strut import DEFAULT_STRAIN_STEP as DEFAULT_STRAIN_STEP
from .strut import DIRECTIONS as DIRECTIONS
from .strut import SECONDS_PER_DAY as SECONDS_PER_DAY
from .strut import StrutProtocol as StrutProtocol
from .strut import constant_rate as constant_rate
from .strut import creep as creep
from .strut import cyclic as cyclic
from .strut import direction_angle as direction_angle
from .strut import effective_path as effective_path
from .strut import from_csv as from_csv
from .strut import history as history
from .strut import hold_stress as hold_stress
from .strut import monotonic as monotonic
from .strut import rate_jump as rate_jump
from .strut import relaxation as relaxation
from .strut import strain_direction as strain_direction
