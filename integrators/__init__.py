"""Time stepping: advance a specimen and a material along a loading protocol."""

import materials  # noqa: F401  (enables float64 before any array is made)

from .base import Integrator
from .errors import ConvergenceError, NonFiniteStateError
from .explicit import ExplicitDynamics, stable_time_step
from .quasistatic import LoadStepping, QuasiStatic, SteppedRelaxation
from .relaxation import DynamicRelaxation, loading_frequency
from .strut import StrutControl

__all__ = ["ConvergenceError", "DynamicRelaxation", "ExplicitDynamics", "Integrator", "LoadStepping", "NonFiniteStateError", "QuasiStatic", "SteppedRelaxation", "StrutControl",
           "loading_frequency", "stable_time_step"]
