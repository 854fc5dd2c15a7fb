"""A 3D particle lattice: particles + surface nodes, Delaunay struts, tessellated areas
and lumped masses (geometry only; the specimen that moves is ``cslbench.specimens.LatticeSpecimen``)."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import jax.numpy as jnp
import numpy as np

from materials import StrutGeometry

from . import geometry
from .geometry import strut_frames
from .mix import MixDesign
from .tessellation import delaunay, tessellate


@dataclass(frozen=True, eq=False)  # hashed by identity: a static field of the specimen module
class LatticeData:
    """Everything a lattice is made of (NumPy arrays; mm, t, s).

    Particles are the aggregate pieces first (``n_aggregate`` of them), then the
    surface nodes (fictitious diameter ``surface_diameter``).
    """

    shape: geometry.Shape
    positions: np.ndarray
    diameters: np.ndarray
    n_aggregate: int
    ends: np.ndarray
    length: np.ndarray
    area: np.ndarray
    l1: np.ndarray
    frames: np.ndarray
    centres: np.ndarray
    mass: np.ndarray
    inertia: np.ndarray
    tet_volume: float
    surface_diameter: float
    surface_spacing: float
    seed: int
    mix: MixDesign
    timings_s: dict = field(default_factory=dict)
    tets: np.ndarray = field(default_factory=lambda: np.zeros((0, 4), np.int64))
    """(t, 4) the tetrahedra the struts and cells come from (particle indices)."""
    source: str = "generated"
    """Where the geometry comes from: "generated" (``build_lattice``) or the files it was read from."""

    @property
    def n_particles(self) -> int:
        return len(self.positions)

    def struts(self) -> StrutGeometry:
        d1, d2 = self.diameters[self.ends[:, 0]], self.diameters[self.ends[:, 1]]
        l_a = 0.5 * (d1 + d2)
        # particles may touch (gap 0): l = l_a up to round-off
        l_c = np.maximum(self.length - l_a, 0.0)
        return StrutGeometry(
            l=jnp.asarray(self.length),
            l1=jnp.asarray(self.l1),
            l2=jnp.asarray(self.length - self.l1),
            l_a=jnp.asarray(l_a),
            l_c=jnp.asarray(l_c),
            area=jnp.asarray(self.area),
        )

    def statistics(self) -> dict:
        """Counts, size distribution, strut length/area statistics, volumes and mass."""
        agg = self.diameters[: self.n_aggregate]
        sizes, counts = np.unique(agg, return_counts=True)
        is_surf = self.ends >= self.n_aggregate
        kind = np.where(
            is_surf.all(axis=1),
            "surface-surface",
            np.where(is_surf.any(axis=1), "particle-surface", "particle-particle"),
        )
        vol_agg = float(np.sum(np.pi * agg**3 / 6))
        # a read geometry's shape is its bounding box; its volume is that of its tetrahedra
        volume = self.shape.volume if self.source == "generated" else self.tet_volume

        def stats(a):
            return {"min": float(a.min()), "mean": float(a.mean()), "max": float(a.max()), "std": float(a.std())}

        return {
            "specimen_size_mm": list(self.shape.size),
            "notches_mm": [[list(lo), list(hi)] for lo, hi in self.shape.notches],
            "seed": self.seed,
            "source": self.source,
            "mix": self.mix.name,
            "particles": int(self.n_aggregate),
            "particles_per_size": {f"{d:g}": int(c) for d, c in zip(sizes[::-1], counts[::-1])},
            "target_particles_per_size": {
                f"{d:g}": int(c) for d, c in self.mix.particle_counts(self.shape.volume).items()
            },
            "surface_nodes": int(self.n_particles - self.n_aggregate),
            "surface_node_spacing_mm": self.surface_spacing,
            "surface_node_diameter_mm": self.surface_diameter,
            "struts": int(len(self.ends)),
            "struts_by_kind": {
                k: int(np.sum(kind == k)) for k in ("particle-particle", "particle-surface", "surface-surface")
            },
            "strut_length_mm": stats(self.length),
            "strut_area_mm2": stats(self.area),
            "volume_mm3": volume,
            "tetrahedra_volume_mm3": self.tet_volume,
            "strut_volume_mm3": float(np.sum(self.area * self.length) / 3.0),
            "aggregate_volume_fraction": vol_agg / volume,
            "target_aggregate_volume_fraction": self.mix.aggregate_volume_fraction,
            "mass_t": float(self.mass.sum()),
            "density_t_per_mm3": self.mix.density_t_mm3,
            "timings_s": self.timings_s,
        }


def build_lattice(
    shape: geometry.Shape, mix: MixDesign, *, seed: int, gap: float = 0.0, attempts_per_particle: int = 2000
) -> LatticeData:
    """Place the mix's particles in ``shape``, add surface nodes, triangulate, tessellate.

    Tetrahedra whose centroid or an edge midpoint lies in a notch's void are removed
    (the notch is a hole: no strut crosses it; the tessellated volume then falls short of
    the notched volume by the sliver of non-conforming tetrahedra along the notch, which
    ``statistics()`` reports), and so are particles left without any tetrahedron.  Struts between two surface nodes are kept: they hold
    the skin of the tessellation, without them Σ A·l/3 would fall short of the volume.
    """
    if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool):
        raise ValueError(f"seed = {seed!r} must be an integer")
    times = {}
    counts = mix.particle_counts(shape.volume)
    d_min = min(d for d, n in counts.items() if n > 0)
    d_s = geometry.SURFACE_DIAMETER_FACTOR * d_min
    spacing = geometry.SURFACE_SPACING_FACTOR * d_min
    t = time.perf_counter()
    x, d = geometry.place_particles(
        shape, counts, seed=seed, margin=0.5 * d_s, gap=gap, attempts_per_particle=attempts_per_particle
    )
    times["placement"] = time.perf_counter() - t
    nodes = geometry.surface_nodes(shape, spacing, seed=seed, min_distance=d_s)
    pts = np.vstack([x, nodes])
    diam = np.concatenate([d, np.full(len(nodes), d_s)])
    t = time.perf_counter()
    tets = delaunay(pts)
    times["delaunay"] = time.perf_counter() - t
    if shape.notches:
        # drop tetrahedra reaching into a notch: centroid or any edge midpoint in the void
        xt = pts[tets]
        probes = [xt.mean(axis=1)] + [0.5 * (xt[:, a] + xt[:, b]) for a in range(4) for b in range(a + 1, 4)]
        void = np.any([geometry.in_void(shape, q, tol=0.0) for q in probes], axis=0)
        tets = tets[~void]
    used = np.zeros(len(pts), bool)
    used[tets.ravel()] = True
    n_agg = int(used[: len(x)].sum())
    remap = np.cumsum(used) - 1
    pts, diam, tets = pts[used], diam[used], remap[tets]
    t = time.perf_counter()
    T = tessellate(pts, tets)
    times["tessellation"] = time.perf_counter() - t
    return assemble(shape, pts, diam, n_agg, tets, T, mix, seed=int(seed), surface=(d_s, spacing), times=times)


def assemble(
    shape, pts, diam, n_agg, tets, T, mix, *, seed=0, surface=(np.nan, np.nan), times=None, source="generated"
) -> LatticeData:
    """The ``LatticeData`` of a tessellation ``T`` (``tessellation.tessellate``'s dict) of the
    particles ``pts`` (mm, the ``n_agg`` aggregate pieces first) of diameters ``diam`` (mm):
    the struts that carry an area, lumped masses and inertias from the mix's density, strut
    frames and the contact points at l1 = l d1/(d1 + d2).  ``surface`` is (surface-node
    diameter, spacing), mm."""
    times = {} if times is None else times
    keep = T["area"] > 1e-12 * T["area"].mean()  # edges of flat (zero-volume) tetrahedra carry nothing
    ends, length, area = T["ends"][keep], T["length"][keep], T["area"][keep]
    t = time.perf_counter()
    rho = mix.density_t_mm3
    mass = rho * T["cell_volume"]
    second = rho * T["cell_second_moment"]
    inertia = np.trace(second, axis1=1, axis2=2)[:, None, None] * np.eye(3) - second
    d1, d2 = diam[ends[:, 0]], diam[ends[:, 1]]
    l1 = length * d1 / (d1 + d2)
    frames = strut_frames(pts[ends[:, 0]], pts[ends[:, 1]])
    centres = pts[ends[:, 0]] + frames[:, 0] * l1[:, None]
    times["masses_and_frames"] = time.perf_counter() - t
    if np.any(length < 0.5 * (d1 + d2) * (1 - 1e-9)):
        k = int(np.argmax(length < 0.5 * (d1 + d2) * (1 - 1e-9)))
        raise ValueError(f"strut {k} is shorter than its aggregate length: particles overlap")
    return LatticeData(
        shape,
        pts,
        diam,
        n_agg,
        ends,
        length,
        area,
        l1,
        frames,
        centres,
        mass,
        inertia,
        float(T["tet_volume"].sum()),
        float(surface[0]),
        float(surface[1]),
        int(seed),
        mix,
        times,
        np.asarray(tets, np.int64),
        source,
    )


def face_nodes(data: LatticeData, axis: int, side: str, tol: float = 1e-9) -> np.ndarray:
    """Indices of the surface nodes on the face ``axis`` = 0 (``side="min"``) or = size."""
    value = 0.0 if side == "min" else data.shape.size[axis]
    return np.flatnonzero(np.abs(data.positions[:, axis] - value) <= tol)
