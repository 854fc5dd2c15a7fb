"""Time stepping: advance a specimen and a material along a loading protocol."""

import materials  # noqa: F401  (enables float64 before any array is made)

from .base import Integrator
from .errors import ConvergenceError, NonFiniteStateError
from .explicit import ExplicitDynamics, stable_time_step
from .quasistatic import QuasiStatic
from .relaxation import DynamicRelaxation, loading_frequency
from .strut import StrutControl

__all__ = ["ConvergenceError", "DynamicRelaxation", "ExplicitDynamics", "Integrator", "NonFiniteStateError", "QuasiStatic", "StrutControl",
           "loading_frequency", "stable_time_step"]
