"""cslbench: a bench for meso-scale concrete strut laws (CSL with rate effects and creep).

Pick a ``Material`` (``materials``), a ``Specimen`` (``cslbench.specimens``) and an
``Integrator`` (``integrators``), build a protocol (``cslbench.protocols``), and
``run`` them into a ``Result``.
"""

import materials  # noqa: F401  (enables float64 first)

from . import protocols
from .driver import run
from .results import Result
from .specimens import SingleStrut, Specimen

__version__ = "0.1.0"

__all__ = ["Result", "SingleStrut", "Specimen", "protocols", "run"]
