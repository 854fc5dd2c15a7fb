"""Strut constitutive laws of the Confinement-Shear Lattice (CSL) family.

Importing this package enables JAX float64 once, for the whole bench
(``integrators`` and ``cslbench`` import it first).  The laws are registered by name
(``elastic``, ``csl``, ``csl-rate``, ``maxwell``, ``ms``) in the entry-point group
``cslbench.laws`` of this distribution (``cslbench.registry``), the same way a law from
another package is.
"""

import jax

jax.config.update("jax_enable_x64", True)

from .base import AbstractMaterial, LoadingSpan, StrutGeometry, elastic_modulus  # noqa: E402
from .compliance import (  # noqa: E402
    b3_compliance,
    b3_compliance_rate,
    maxwell_equivalent,
    q_approx,
    q_integral,
    strut_creep_compliance,
)
from .creep_solvers import DiffraxCreep, Environment, ExponentialCreep  # noqa: E402
from .csl import CSL, CSLState, RateCSL  # noqa: E402
from .effective import crack_opening  # noqa: E402
from .elastic import Elastic  # noqa: E402
from .maxwell import Maxwell  # noqa: E402
from .ms import MS, MSState  # noqa: E402
from .parameters import (  # noqa: E402
    CSLParameters,
    MSParameters,
    Parameter,
    ParameterSet,
    load_parameters,
    parameter_set,
    parameter_tables,
    parameters_from_tables,
    write_parameters,
)
from .strength import (  # noqa: E402
    boundary,
    rate_factor,
    softening_moduli,
    strength_limit,
    strength_slope,
)

__all__ = [
    "CSL",
    "CSLParameters",
    "CSLState",
    "DiffraxCreep",
    "Elastic",
    "Environment",
    "ExponentialCreep",
    "MS",
    "MSState",
    "Maxwell",
    "LoadingSpan",
    "MSParameters",
    "AbstractMaterial",
    "Parameter",
    "ParameterSet",
    "RateCSL",
    "StrutGeometry",
    "b3_compliance",
    "b3_compliance_rate",
    "boundary",
    "crack_opening",
    "elastic_modulus",
    "load_parameters",
    "parameter_tables",
    "parameters_from_tables",
    "write_parameters",
    "parameter_set",
    "maxwell_equivalent",
    "q_approx",
    "q_integral",
    "rate_factor",
    "softening_moduli",
    "strength_limit",
    "strength_slope",
    "strut_creep_compliance",
]
