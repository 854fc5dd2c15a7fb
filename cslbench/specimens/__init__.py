"""Specimens: what is being tested (particles, struts, kinematics, observations)."""

from .base import Specimen
from .strut import SingleStrut

__all__ = ["SingleStrut", "Specimen"]
