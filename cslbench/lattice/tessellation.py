"""Delaunay struts and their tessellated areas, particle cell volumes and inertias.

Every Delaunay tetrahedron is cut into 24 sub-tetrahedra (vertex, edge midpoint, face
centroid, tetrahedron centroid).  The sub-tetrahedra with edge ij and vertex i or j
form the part of the tetrahedron that belongs to strut ij: a double pyramid with apexes
i and j over the strut's facets, of volume A·l/3 where A is the facets' area projected
on the plane normal to the strut.  So A = 3 V_ij/l, and Σ A·l/3 is the volume of the
tetrahedra to round-off.  The sub-tetrahedra with vertex i form particle i's cell: its
volume and inertia give the lumped mass and rotational inertia.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import Delaunay

# the 6 edges of a tetrahedron (local vertex pairs) and, for each, the 2 faces that
# contain it (a face is named by the local vertex it does not contain)
_EDGES = np.array([[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3]])
_EDGE_FACES = np.array([[2, 3], [1, 3], [1, 2], [0, 3], [0, 2], [0, 1]])


def delaunay(points):
    """Tetrahedra (t, 4) of the Delaunay triangulation of ``points`` (scipy/Qhull)."""
    return Delaunay(points).simplices.astype(np.int64)


def _det(a, b, c):
    return np.einsum("...i,...i->...", a, np.cross(b, c))


def facet_triangles(points, tets):
    """The 12 facets of each tetrahedron and the two pyramids over each.

    Facet (e, f) of a tetrahedron is the triangle (centroid, centroid of face ``_EDGE_FACES[e,
    f]``, midpoint of edge ``_EDGES[e]``) between the edge's two vertices; its index 2e + f is the
    order of the Chrono Workbench facet files (``cslbench.io.workbench``).

    Returns ``(tri, apex, vol)``: ``tri`` (t, 6, 2, 3 vertices, 3) the triangles, ``apex``
    (t, 6, 2 ends, 3) the edge's end points and ``vol`` (t, 6, 2 faces, 2 ends) the volume of
    the pyramid from each end over each facet (mm³).
    """
    x = points[tets]  # (t, 4, 3)
    centroid = x.mean(axis=1)  # (t, 3)
    face_c = (x.sum(axis=1, keepdims=True) - x) / 3.0  # face opposite vertex k, (t, 4, 3)
    vi, vj = x[:, _EDGES[:, 0]], x[:, _EDGES[:, 1]]  # (t, 6, 3)
    mid = 0.5 * (vi + vj)
    faces = face_c[:, _EDGE_FACES]  # (t, 6, 2, 3)
    tri = np.stack(
        np.broadcast_arrays(centroid[:, None, None, :], faces, mid[:, :, None, :]), axis=-2
    )  # (t, 6, 2, 3, 3)
    apex = np.stack([vi, vj], axis=2)  # (t, 6, 2, 3)
    return tri, apex, pyramid_volumes(tri, apex)


def pyramid_volumes(tri, apex):
    """Volumes (..., faces, ends) of the pyramids from each apex (..., ends, 3) over each
    triangle (..., faces, 3, 3), mm³."""
    p = tri[..., :, None, :, :] - apex[..., None, :, None, :]  # (..., faces, ends, 3, 3)
    return np.abs(_det(p[..., 0, :], p[..., 1, :], p[..., 2, :])) / 6.0


def pyramid_second_moments(tri, apex, vol):
    """Second moments ∫(x − a)(x − a)ᵀ dV (..., faces, ends, 3, 3) of the same pyramids about
    their apexes a, mm⁵: V/20 (Σ p pᵀ + (Σ p)(Σ p)ᵀ) over the vertices p relative to a."""
    p = tri[..., :, None, :, :] - apex[..., None, :, None, :]
    s = p.sum(axis=-2)
    return vol[..., None, None] / 20.0 * (np.einsum("...ki,...kj->...ij", p, p) + s[..., :, None] * s[..., None, :])


def cells(points, ends, strut_volume, owner, vol, moments, tet_volume):
    """The tessellation's dict from pyramids: ``owner`` (k,) the particle at each pyramid's
    apex, ``vol`` (k,) and ``moments`` (k, 3, 3) their volumes and second moments."""
    n = len(points)
    length = np.linalg.norm(points[ends[:, 1]] - points[ends[:, 0]], axis=1)
    second = np.zeros((n, 3, 3))
    np.add.at(second, owner, moments)
    return {
        "ends": ends,
        "length": length,
        "area": 3.0 * strut_volume / length,
        "strut_volume": strut_volume,
        "cell_volume": np.bincount(owner, weights=vol, minlength=n),
        "cell_second_moment": second,
        "tet_volume": tet_volume,
    }


def strut_pairs(i, j, n):
    """The struts of the particle pairs (i, j) (k,) among ``n`` particles: ``ends`` (s, 2) the
    distinct pairs, lower index first, in sorted order, and ``inverse`` (k,) each pair's strut."""
    i, j = np.asarray(i), np.asarray(j)
    keys, inverse = np.unique(np.minimum(i, j) * n + np.maximum(i, j), return_inverse=True)
    return np.stack([keys // n, keys % n], axis=1), inverse.ravel()


def tet_volumes(points, tets):
    """(t,) volumes of the tetrahedra, mm³."""
    x = points[tets]
    return np.abs(_det(x[:, 1] - x[:, 0], x[:, 2] - x[:, 0], x[:, 3] - x[:, 0])) / 6.0


def tessellate(points, tets):
    """Struts, areas, cell volumes and cell inertias of a tetrahedralisation.

    Returns a dict with ``ends`` (s, 2) sorted particle pairs, ``length`` (s,), ``area``
    (s,) projected facet areas (mm²), ``strut_volume`` (s,) = A·l/3, ``cell_volume``
    (p,) and ``cell_second_moment`` (p, 3, 3) = ∫(x - x_p)(x - x_p)ᵀ dV over each cell
    (mm⁵), and ``tet_volume`` (t,).
    """
    tri, apex, vol = facet_triangles(points, tets)
    gi, gj = tets[:, _EDGES[:, 0]], tets[:, _EDGES[:, 1]]
    ends, inverse = strut_pairs(gi.ravel(), gj.ravel(), len(points))
    strut_volume = np.bincount(inverse, weights=vol.sum(axis=(2, 3)).ravel(), minlength=len(ends))
    owner = np.broadcast_to(np.stack([gi, gj], axis=2)[:, :, None, :], vol.shape)  # the apex of each pyramid
    moments = pyramid_second_moments(tri, apex, vol)
    return cells(
        points, ends, strut_volume, owner.ravel(), vol.ravel(), moments.reshape(-1, 3, 3), tet_volumes(points, tets)
    )
