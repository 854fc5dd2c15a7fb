"""The lattice specimens a lattice run can name: each a shape instance that knows its size,
gauge, loaded area and ligament, and builds its lattice for a seed.

A shape class is registered by name in the entry-point group ``cslbench.shapes``
(``cslbench.registry``); its default instance is the paper's specimen. ``prism`` and
``notched`` are the paper's.
"""

from __future__ import annotations

import abc
import dataclasses
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..lattice import shapes
from ..lattice.build import LatticeData
from ..lattice.mix import MixDesign


@dataclass(frozen=True)
class AbstractLatticeShape(abc.ABC):
    """A lattice specimen, loaded along z: its ``size_mm`` (x, y, z), the ``gauge_mm`` its
    nominal strain is measured over, the areas a load is divided by, and ``build(seed, mix)``,
    its lattice.  Frozen: ``scaled`` gives a new one."""

    size_mm: tuple[float, float, float]
    """Size (x, y, z), mm."""
    gauge_mm: float
    """Gauge length over which the nominal gauge strain is measured, mm."""

    def __post_init__(self):
        size = self.size_mm
        ok = isinstance(size, (tuple, list)) and len(size) == 3 and all(_length(v) for v in size)
        if not ok:
            raise ValueError(f"size_mm = {size!r} must be three finite lengths > 0 (x, y, z), mm")
        size = tuple(float(v) for v in size)
        if not (_length(self.gauge_mm) and self.gauge_mm <= size[2]):
            raise ValueError(f"gauge_mm = {self.gauge_mm!r} must lie in (0, {size[2]:g}] (the height), mm")
        object.__setattr__(self, "size_mm", size)
        object.__setattr__(self, "gauge_mm", float(self.gauge_mm))

    @abc.abstractmethod
    def build(self, seed: int, mix: MixDesign | None = None) -> LatticeData:
        """The lattice of this shape for ``seed`` (placement and tessellation), ``mix``
        default the Dilger concrete."""

    def scaled(self, particles_scale: float):
        """This shape with its size and gauge scaled by X^(1/3): about X times the particles
        of the same mix."""
        if not _length(particles_scale):
            raise ValueError(f"particles_scale = {particles_scale!r} must be a finite number > 0")
        f = float(particles_scale) ** (1 / 3)
        return dataclasses.replace(self, size_mm=tuple(v * f for v in self.size_mm), gauge_mm=self.gauge_mm * f)

    @property
    def loaded_area_mm2(self) -> float:
        """Area of the loaded face (x × y), mm²: the nominal stress is the load over it."""
        return float(self.size_mm[0] * self.size_mm[1])

    @property
    def ligament_area_mm2(self) -> float:
        """Smallest cross-section a crack separates, mm² (the loaded area, without notches)."""
        return self.loaded_area_mm2

    def add_columns(self, data: pd.DataFrame) -> pd.DataFrame:
        """Columns a run of this specimen adds to the lattice table (none by default)."""
        return data


@dataclass(frozen=True)
class Prism(AbstractLatticeShape):
    """The 60 x 60 x 240 mm Dilger prism (paper §6), gauge 160 mm."""

    size_mm: tuple[float, float, float] = shapes.PRISM_SIZE_MM
    gauge_mm: float = shapes.GAUGE_LENGTH_MM

    def build(self, seed, mix=None):
        return shapes.prism(seed, size=self.size_mm, mix=mix)


@dataclass(frozen=True)
class Notched(AbstractLatticeShape):
    """The notched direct-tension specimen (100 x 40 x 100 mm, two side notches 12.5 mm deep
    and 3 mm wide at mid-height), gauge half its height; adds ``displacement_mm`` over the
    gauge and ``load_N``.  ``scaled`` keeps the notches' size: they are cuts of a saw, not a
    feature of the mix."""

    size_mm: tuple[float, float, float] = shapes.NOTCHED_SIZE_MM
    gauge_mm: float = 0.5 * shapes.NOTCHED_SIZE_MM[2]
    notch_depth_mm: float = shapes.NOTCH_DEPTH_MM
    notch_width_mm: float = shapes.NOTCH_WIDTH_MM

    def __post_init__(self):
        super().__post_init__()
        w, _, h = self.size_mm
        if not (_length(self.notch_depth_mm) and self.notch_depth_mm < w / 2):
            raise ValueError(f"notch_depth_mm = {self.notch_depth_mm!r} must lie in (0, {w / 2:g}) (half the width)")
        if not (_length(self.notch_width_mm) and self.notch_width_mm < h):
            raise ValueError(f"notch_width_mm = {self.notch_width_mm!r} must lie in (0, {h:g}) (the height)")

    def build(self, seed, mix=None):
        return shapes.notched(seed, size=self.size_mm, depth=self.notch_depth_mm, width=self.notch_width_mm, mix=mix)

    @property
    def ligament_area_mm2(self) -> float:
        """(width − 2 notch depths) × thickness, mm²: the section between the notches."""
        return float((self.size_mm[0] - 2 * self.notch_depth_mm) * self.size_mm[1])

    def add_columns(self, data):
        return data.assign(
            displacement_mm=data["gauge_strain"] * self.gauge_mm, load_N=data["sigma_A_MPa"] * self.loaded_area_mm2
        )


def _length(v) -> bool:
    """Whether ``v`` is a real number, finite and > 0 (a length, mm, or a scale)."""
    return (
        isinstance(v, (int, float, np.floating, np.integer))
        and not isinstance(v, bool)
        and bool(np.isfinite(v) and v > 0)
    )
