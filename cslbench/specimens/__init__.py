"""Specimens: what is tested (particles, struts, their kinematics and masses)."""

from integrators.interfaces import AbstractLatticeSpecimen as AbstractLatticeSpecimen
from integrators.interfaces import AbstractSpecimen as AbstractSpecimen

from .lattice import LatticeSpecimen as LatticeSpecimen
from .lattice import StrutBlock as StrutBlock
from .lattice import stiffness_matrix as stiffness_matrix
from .shapes import AbstractLatticeShape as AbstractLatticeShape
from .shapes import Notched as Notched
from .shapes import Prism as Prism
from .strut import SingleStrut as SingleStrut
