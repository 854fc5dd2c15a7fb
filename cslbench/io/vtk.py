"""VTK output of a lattice (meshio): particles as vertices, struts as lines."""

from __future__ import annotations

from pathlib import Path

import meshio
import numpy as np

from ..lattice.build import LatticeData


def write_vtk(data: LatticeData, path, strut_fields: dict | None = None, particle_fields: dict | None = None) -> Path:
    """Write ``path`` (.vtu or .vtk): one vertex cell per particle (fields ``diameter_mm``,
    ``particle_id``, ``is_surface_node``, ``mass_t``) and one line cell per strut (fields
    ``length_mm``, ``area_mm2`` and any (s,) or (s, 3) array in ``strut_fields``).

    meshio stores cell data per cell block; a field defined on one block only is
    written as NaN on the other."""
    path = Path(path)
    n_p, n_s = data.n_particles, len(data.ends)
    pf = {
        "diameter_mm": data.diameters,
        "particle_id": np.arange(n_p, dtype=float),
        "is_surface_node": (np.arange(n_p) >= data.n_aggregate).astype(float),
        "mass_t": data.mass,
        **(particle_fields or {}),
    }
    sf = {"length_mm": data.length, "area_mm2": data.area, **(strut_fields or {})}
    cell_data = {}
    for name, values in pf.items():
        v = np.asarray(values, dtype=float)
        cell_data[name] = [v, np.full((n_s,) + v.shape[1:], np.nan)]
    for name, values in sf.items():
        v = np.asarray(values, dtype=float)
        if v.shape[0] != n_s:
            raise ValueError(f"strut field {name!r} has {v.shape[0]} rows; the lattice has {n_s} struts")
        cell_data[name] = [np.full((n_p,) + v.shape[1:], np.nan), v]
    mesh = meshio.Mesh(data.positions, [("vertex", np.arange(n_p)[:, None]), ("line", data.ends)], cell_data=cell_data)
    mesh.write(path)
    return path
