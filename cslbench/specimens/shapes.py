"""The lattice specimens a lattice run can name: each a shape, its default size, its gauge.

A shape is registered by name in the entry-point group ``cslbench.shapes``
(``cslbench.registry``); ``prism`` and ``notched`` are the paper's.
"""

from __future__ import annotations

import abc
from typing import ClassVar

import numpy as np
import pandas as pd

from ..lattice import shapes
from ..lattice.build import LatticeData
from ..lattice.mix import MixDesign


class AbstractLatticeShape(abc.ABC):
    """A lattice specimen recipe, loaded along z: the geometry for a seed and a size, the
    gauge its nominal strain is measured over, and the columns a run of it adds.

    ``scaled(particles_scale)`` gives the size and gauge with every dimension scaled by
    X^(1/3), about X times the particles of the same mix.
    """

    size_mm: ClassVar[tuple[float, float, float]]
    """Default size (x, y, z), mm."""
    gauge_mm: ClassVar[float]
    """Gauge length over which the nominal gauge strain is measured at the default size, mm."""

    @classmethod
    @abc.abstractmethod
    def geometry(cls, seed: int, *, size=None, mix: MixDesign | None = None) -> LatticeData:
        """The lattice of this shape at ``size`` (default ``size_mm``) for ``seed``."""

    @classmethod
    def scaled(cls, particles_scale: float) -> tuple[tuple[float, float, float], float]:
        """(size, gauge) in mm for a specimen with about ``particles_scale`` times the particles."""
        f = particles_scale ** (1 / 3)
        return tuple(float(v) for v in np.asarray(cls.size_mm) * f), float(cls.gauge_mm * f)

    @classmethod
    def add_columns(cls, data: pd.DataFrame, size, gauge: float) -> pd.DataFrame:
        """Columns a run of this specimen adds to the lattice table (none by default)."""
        return data


class Prism(AbstractLatticeShape):
    """The 60 x 60 x 240 mm Dilger prism (paper §6), gauge 160 mm."""

    size_mm = shapes.PRISM_SIZE_MM
    gauge_mm = shapes.GAUGE_LENGTH_MM

    @classmethod
    def geometry(cls, seed, *, size=None, mix=None):
        return shapes.prism(seed, size=cls.size_mm if size is None else tuple(size), mix=mix)


class Notched(AbstractLatticeShape):
    """The notched direct-tension specimen (100 x 40 x 100 mm, two 12.5 mm side notches),
    gauge half its height; adds ``displacement_mm`` over the gauge and ``load_N``."""

    size_mm = shapes.NOTCHED_SIZE_MM
    gauge_mm = 0.5 * shapes.NOTCHED_SIZE_MM[2]

    @classmethod
    def geometry(cls, seed, *, size=None, mix=None):
        return shapes.notched(seed, size=cls.size_mm if size is None else tuple(size), mix=mix)

    @classmethod
    def add_columns(cls, data, size, gauge):
        area = float(np.prod(size[:2]))
        return data.assign(displacement_mm=data["gauge_strain"] * gauge, load_N=data["sigma_A_MPa"] * area)
