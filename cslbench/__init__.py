"""cslbench: a bench for meso-scale concrete strut laws (CSL with rate effects and creep).

Pick a law (``materials``, or any registered by name: ``cslbench.registry``), a specimen
(``cslbench.specimens``) and an integrator (``integrators``), build a protocol
(``cslbench.protocols``), and ``run`` them into a ``Result``.
"""

import materials  # noqa: F401  (enables float64 first)

from . import protocols as protocols
from . import registry as registry
from .driver import run as run
from .io.results import Result as Result
from .specimens import AbstractSpecimen as AbstractSpecimen
from .specimens import LatticeSpecimen as LatticeSpecimen
from .specimens import SingleStrut as SingleStrut

__version__ = "0.1.0"
