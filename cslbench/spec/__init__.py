"""Test specs: a test described once, checked once, written beside its results and run
again from the file (``LatticeTest``, ``LatticeCreepTest``, ``StrutTest``, ``CreepTest``,
``load_spec``, ``spec_from_text``, ``spec_text``)."""

from .creep import CreepTest, LatticeCreepTest
from .files import load_spec, spec_from_text, spec_text
from .lattice import LatticeTest
from .strut import StrutTest

__all__ = ["CreepTest", "LatticeCreepTest", "LatticeTest", "StrutTest", "load_spec", "spec_from_text", "spec_text"]
