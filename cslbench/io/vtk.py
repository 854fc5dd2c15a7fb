"""VTK output of a lattice (meshio), for ParaView: particles as points with their diameters
(a Glyph filter scaled by ``diameter_mm`` draws them as spheres), struts as lines, and each
strut's facets as polygons carrying the strut's fields (colour them by ``crack_opening_mm`` to
see the cracks)."""

from __future__ import annotations

from pathlib import Path

import meshio
import numpy as np

from ..lattice.build import LatticeData
from ..lattice.tessellation import _EDGES, facet_triangles


def facet_polygons(data: LatticeData):
    """The facets of ``data`` as quadrilaterals, one per (tetrahedron, edge) whose strut carries
    an area: (points (k, 3) mm, quads (c, 4) into those points, strut (c,) of each quad).  A
    quad is (centroid, face centroid, edge midpoint, other face centroid), the two facets of
    ``tessellation.facet_triangles`` on that edge.  Empty where ``data`` keeps no tetrahedra."""
    tets = np.asarray(data.tets)
    if tets.size == 0:
        return np.zeros((0, 3)), np.zeros((0, 4), np.int64), np.zeros(0, np.int64)
    tri = facet_triangles(data.positions, tets)[0]  # (t, 6, 2, 3, 3)
    corners = np.stack([tri[:, :, 0, 0], tri[:, :, 0, 1], tri[:, :, 0, 2], tri[:, :, 1, 1]], axis=2)  # (t, 6, 4, 3)
    gi, gj = tets[:, _EDGES[:, 0]], tets[:, _EDGES[:, 1]]
    n = data.n_particles
    key = (np.minimum(gi, gj) * n + np.maximum(gi, gj)).ravel()
    struts = data.ends[:, 0] * n + data.ends[:, 1]
    order = np.argsort(struts)
    pos = np.clip(np.searchsorted(struts[order], key), 0, len(struts) - 1)
    found = struts[order][pos] == key
    strut = order[pos][found]
    pts, inverse = np.unique(np.round(corners.reshape(-1, 4, 3)[found].reshape(-1, 3), 12), axis=0, return_inverse=True)
    return pts, inverse.reshape(-1, 4), strut


def write_vtk(data: LatticeData, path, strut_fields: dict | None = None, particle_fields: dict | None = None) -> Path:
    """Write ``path`` (.vtu or .vtk).

    Cells: one vertex per particle (cell fields ``diameter_mm``, ``particle_id``,
    ``is_surface_node``, ``mass_t`` and any (p,) array in ``particle_fields``), one line per
    strut and one quad per facet pair of a strut (``facet_polygons``), both with the strut fields
    ``strut_id``, ``length_mm``, ``area_mm2`` and any (s,) or (s, 3) array in ``strut_fields``.
    Points: the particles first, then the facet corners; point fields ``diameter_mm`` (0 at a
    facet corner) and ``is_particle``.

    meshio stores cell data per cell block; a field defined on one block only is written as
    NaN on the others."""
    path = Path(path)
    n_p, n_s = data.n_particles, len(data.ends)
    corners, quads, quad_strut = facet_polygons(data)
    pf = {
        "diameter_mm": data.diameters,
        "particle_id": np.arange(n_p, dtype=float),
        "is_surface_node": (np.arange(n_p) >= data.n_aggregate).astype(float),
        "mass_t": data.mass,
        **(particle_fields or {}),
    }
    sf = {
        "strut_id": np.arange(n_s, dtype=float),
        "length_mm": data.length,
        "area_mm2": data.area,
        **(strut_fields or {}),
    }
    blocks = [("vertex", np.arange(n_p)[:, None]), ("line", data.ends)]
    if len(quads):
        blocks.append(("quad", quads + n_p))
    cell_data = {}
    for name, values in pf.items():
        v = np.asarray(values, dtype=float)
        cell_data[name] = [v] + [np.full((len(c),) + v.shape[1:], np.nan) for _, c in blocks[1:]]
    for name, values in sf.items():
        v = np.asarray(values, dtype=float)
        if v.shape[0] != n_s:
            raise ValueError(f"strut field {name!r} has {v.shape[0]} rows; the lattice has {n_s} struts")
        cell_data[name] = [np.full((n_p,) + v.shape[1:], np.nan), v] + ([v[quad_strut]] if len(quads) else [])
    points = np.vstack([data.positions, corners])
    point_data = {
        "diameter_mm": np.concatenate([data.diameters, np.zeros(len(corners))]),
        "is_particle": np.concatenate([np.ones(n_p), np.zeros(len(corners))]),
    }
    meshio.Mesh(points, blocks, point_data=point_data, cell_data=cell_data).write(path)
    return path
