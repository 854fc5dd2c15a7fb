"""What is measured on a lattice run: nominal stresses, gauge strain, load and
displacement, and the elastic constants of a uniaxial test."""

from .elastic import uniaxial_elastic as uniaxial_elastic
from .observations import gauge_strain as gauge_strain
from .observations import load_displacement as load_displacement
from .observations import nominal_stresses as nominal_stresses
