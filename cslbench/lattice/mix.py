"""Concrete mix design -> number of coarse particles per size (paper §2, docs/equations.md, Geometry).

n_i = j_i M_a / (ρ_a v_i), v_i = π D_i³/6, M_a = (a/c) c V, rounded to the nearest
integer (ties to even).  Densities and the cement content are given in kg/m³ as in
mix designs and converted to t/mm³ (1 kg/m³ = 1e-12 t/mm³).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

from materials.files import parse_toml, read_text

KG_PER_M3 = 1e-12
"""t/mm³ per kg/m³."""


@dataclass(frozen=True)
class MixDesign:
    """A mix design.

    Attributes:
        aggregate_cement_ratio: a/c by mass (-), > 0.
        cement_content_kg_m3: c, kg of cement per m³ of concrete, > 0.
        aggregate_density_kg_m3: ρ_a, kg/m³, > 0.
        sieve_mm: sizes D_i (mm) of the simulated (coarse) fractions, decreasing.
        mass_fraction: j_i, mass of size D_i over the total aggregate mass (-); their sum
            (the simulated share of the aggregate) must lie in (0, 1].
        concrete_density_kg_m3: for particle masses (kg/m³) [assumption: 2400, a normal
            weight concrete; the paper gives none].
        name: label for metadata.
    """

    aggregate_cement_ratio: float
    cement_content_kg_m3: float
    aggregate_density_kg_m3: float
    sieve_mm: tuple
    mass_fraction: tuple
    concrete_density_kg_m3: float = 2400.0
    name: str = "custom"
    source: dict = field(default_factory=dict)

    def __post_init__(self):
        for k in (
            "aggregate_cement_ratio",
            "cement_content_kg_m3",
            "aggregate_density_kg_m3",
            "concrete_density_kg_m3",
        ):
            v = getattr(self, k)
            if isinstance(v, bool) or not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"{k} = {v!r} must be a finite number > 0")
        for k in ("sieve_mm", "mass_fraction"):  # booleans and strings are not sizes or fractions
            bad = [v for v in getattr(self, k) if isinstance(v, bool) or not isinstance(v, (int, float))]
            if bad:
                raise ValueError(f"{k} = {list(getattr(self, k))!r}: {bad[0]!r} is not a number")
        d = np.asarray(self.sieve_mm, dtype=float)
        j = np.asarray(self.mass_fraction, dtype=float)
        if d.ndim != 1 or d.size == 0 or d.shape != j.shape:
            raise ValueError(f"sieve_mm and mass_fraction must be 1-D of equal length, got {d.shape} and {j.shape}")
        if np.any(~np.isfinite(d)) or np.any(d <= 0) or np.any(np.diff(d) >= 0):
            raise ValueError(f"sieve_mm = {d.tolist()} must be positive and strictly decreasing (mm)")
        if np.any(~np.isfinite(j)) or np.any(j < 0) or not (0 < j.sum() <= 1 + 1e-12):
            raise ValueError(
                f"mass_fraction = {j.tolist()} must be >= 0 with a sum in (0, 1] (sum {float(j.sum()):.6g})"
            )
        solid = self.aggregate_volume_fraction
        if solid >= 0.74:
            raise ValueError(
                f"the mix asks for an aggregate volume fraction of {solid:.3f}: impossible "
                "(random packing of spheres stays well below 0.74)"
            )

    @property
    def aggregate_volume_fraction(self) -> float:
        """Volume of the simulated aggregate per volume of concrete (-)."""
        return (
            float(np.sum(self.mass_fraction))
            * self.aggregate_cement_ratio
            * self.cement_content_kg_m3
            / (self.aggregate_density_kg_m3)
        )

    @property
    def density_t_mm3(self) -> float:
        return self.concrete_density_kg_m3 * KG_PER_M3

    def particle_counts(self, volume_mm3: float) -> dict:
        """Diameter (mm) -> number of particles for a specimen volume (mm³)."""
        if not (volume_mm3 > 0 and math.isfinite(volume_mm3)):
            raise ValueError(f"volume_mm3 = {volume_mm3!r} must be > 0")
        m_a = self.aggregate_cement_ratio * self.cement_content_kg_m3 * KG_PER_M3 * volume_mm3
        rho_a = self.aggregate_density_kg_m3 * KG_PER_M3
        out = {}
        for d, j in zip(self.sieve_mm, self.mass_fraction):
            v = math.pi * d**3 / 6.0
            out[float(d)] = int(np.rint(j * m_a / (rho_a * v)))
        return out

    @classmethod
    def fuller(cls, d_min, d_max, exponent=0.5, n_sizes=6, share=1.0, **kw) -> MixDesign:
        """A Fuller curve P(D) = (D/d_max)^q between d_min and d_max, discretised into
        ``n_sizes`` log-spaced sieve sizes; ``share`` of the aggregate lies above d_min."""
        if not (0 < d_min < d_max):
            raise ValueError(f"need 0 < d_min < d_max, got d_min = {d_min!r}, d_max = {d_max!r} mm")
        if not 0 < exponent < 3:
            raise ValueError(f"exponent = {exponent!r} must lie in (0, 3)")
        edges = np.geomspace(d_max, d_min, n_sizes + 1)
        passing = (edges / d_max) ** exponent
        frac = -np.diff(passing) / (1 - (d_min / d_max) ** exponent) * share
        sizes = np.sqrt(edges[:-1] * edges[1:])
        return cls(sieve_mm=tuple(sizes), mass_fraction=tuple(frac), **kw)

    @classmethod
    def from_toml(cls, path=None) -> MixDesign:
        """Load a mix file (the paper's Dilger mix when ``path`` is None)."""
        if path is None:
            text = resources.files("cslbench").joinpath("data", "dilger_mix.toml").read_text()
        else:
            text = read_text(path, "mix", "mix file")
        where = "mix file" if path is None else f"mix = {str(Path(path))!r}"
        doc = parse_toml(text, where)
        valid = {
            "name",
            "aggregate_cement_ratio",
            "cement_content_kg_m3",
            "aggregate_density_kg_m3",
            "concrete_density_kg_m3",
            "sieve",
        }
        unknown = sorted(set(doc) - valid)
        if unknown:
            raise ValueError(f"{where} has unknown field(s) {unknown}; valid: {sorted(valid)}")
        sieve = doc.pop("sieve", None)
        if not sieve or "size_mm" not in sieve or "mass_fraction" not in sieve:
            raise ValueError(f"{where} needs a [sieve] table with size_mm and mass_fraction lists")
        if set(sieve) - {"size_mm", "mass_fraction"}:
            raise ValueError(
                f"{where}: [sieve] has unknown field(s) {sorted(set(sieve) - {'size_mm', 'mass_fraction'})}; "
                "valid: ['mass_fraction', 'size_mm']"
            )
        try:
            return cls(sieve_mm=tuple(sieve["size_mm"]), mass_fraction=tuple(sieve["mass_fraction"]), **doc)
        except (TypeError, ValueError) as err:
            # the file's names: [sieve] size_mm is the class's sieve_mm
            text = str(err).replace("sieve_mm", "[sieve] size_mm").replace("mass_fraction", "[sieve] mass_fraction")
            raise ValueError(f"{where}: {text}") from None
