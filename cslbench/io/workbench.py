"""Lattice geometry in the files of the Chrono Workbench (Concrete-Chrono-Development/chrono-preprocessor),
the preprocessor where most LDPM and CSL geometry is made, read by Project Chrono, JAX-LDPM and FERIS.

A geometry is the files ``PREFIX-data-nodes.dat`` (x y z per node), ``-data-particles.dat``
(n x y z d: the diameter, 0 for a surface node), ``-data-tets.dat`` (4 node indices per
tetrahedron), ``-data-facets.dat`` (one row per facet, 12 per tetrahedron: 19 columns for LDPM,
``Tet IDx IDy IDz Vol pArea cx cy cz px py pz qx qy qz sx sy sz mF``, or 24 for CSL, with the
edge first and sorted by it, the edges in ``-data-edges.dat``) and ``-data-facetsVertices.dat``
(x y z, three rows per facet), with ``-para-mesh.000.vtk`` (the tetrahedra, legacy VTK) beside
them.  Indices are 0-based, lengths mm.  Lines that start with ``//`` or ``#`` and blank lines are
comments.  The layouts are the Workbench's writers' (``output/mkData_*.py``); docs/lattices.md
says what is read and how.

A strut joins each pair of particles that share facets.  Its area is the sum of the facets'
projected areas (pArea); its length, frame and contact point follow from the particles as for
a generated lattice, and each particle's mass and inertia from the pyramids over its facets.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

from ..lattice import geometry
from ..lattice.build import LatticeData, assemble
from ..lattice.mix import MixDesign
from ..lattice.tessellation import (
    _EDGES,
    cells,
    facet_triangles,
    pyramid_second_moments,
    pyramid_volumes,
    strut_pairs,
    tet_volumes,
)

SUFFIXES = {
    "nodes": "-data-nodes.dat",
    "particles": "-data-particles.dat",
    "tets": "-data-tets.dat",
    "facets": "-data-facets.dat",
    "vertices": "-data-facetsVertices.dat",
}
"""The files of a geometry, after its prefix (``edges`` too for CSL facets, ``mesh`` written)."""
EDGES_SUFFIX = "-data-edges.dat"
MESH_SUFFIX = "-para-mesh.000.vtk"
LDPM_COLUMNS, CSL_COLUMNS = 19, 24
LOCAL_PAIR = _EDGES[np.arange(12) // 2]
"""(12, 2) the local particle pair of a tetrahedron's facet k: two facets per edge, edges
01, 02, 03, 12, 13, 23 (the Workbench's tetn1/tetn2)."""
VOLUME_RTOL = 1e-6
"""A facet's Vol against the pyramids over its vertices: the files print 10 digits."""


class WorkbenchFileError(ValueError):
    """A Workbench file that cannot be read as one: names the file and the line."""


def _prefix(prefix) -> str:
    if not isinstance(prefix, (str, os.PathLike)) or not str(prefix):
        raise ValueError(f"prefix = {prefix!r} must be a path prefix such as DIR/NAME (of NAME-data-nodes.dat, ...)")
    return os.fspath(prefix)


def _rows(path: Path, columns: tuple, what: str):
    """(values (r, c) float, line numbers (r,)) of the data lines of ``path``; every line must have
    one of ``columns`` fields (the first line's count is then kept)."""
    # a byte order mark is not a field; an undecodable byte in a comment is harmless, and in a
    # data line it makes that line's numbers unreadable, which is said with the line
    text = path.read_text(encoding="utf-8-sig", errors="replace")
    if "\x00" in text:
        raise WorkbenchFileError(f"{path}: not a text file (it holds NUL bytes)")
    rows, lines = [], []
    for number, line in enumerate(text.splitlines(), start=1):  # splitlines: CRLF files too
        s = line.strip()
        if not s or s.startswith("//") or s.startswith("#"):
            continue
        fields = s.split()
        want = columns if not rows else (len(rows[0]),)
        if len(fields) not in want:
            raise WorkbenchFileError(
                f"{path}, line {number}: {len(fields)} columns; {what} has {' or '.join(map(str, want))}"
            )
        try:
            values = [float(f) for f in fields]
        except ValueError:
            raise WorkbenchFileError(f"{path}, line {number}: {s[:60]!r} is not {len(fields)} numbers") from None
        if not np.all(np.isfinite(values)):
            raise WorkbenchFileError(f"{path}, line {number}: a value is not finite")
        rows.append(values)
        lines.append(number)
    if not rows:
        raise WorkbenchFileError(f"{path}: no data line ({what})")
    return np.asarray(rows), np.asarray(lines)


def _indices(values, lines, path, name, bound, bound_name):
    """Integer columns ``values`` (r, k) as int64, each in [0, bound)."""
    small = np.abs(values) < 2.0**53  # beyond, not an index (and not castable)
    ints = np.rint(np.where(small, values, -1.0)).astype(np.int64)
    bad = np.flatnonzero(np.any(~small | (ints != values) | (ints < 0) | (ints >= bound), axis=1))
    if len(bad):
        r = int(bad[0])
        raise WorkbenchFileError(
            f"{path}, line {lines[r]}: {name} {values[r].tolist()} must be integers in [0, {bound}) ({bound_name})"
        )
    return ints


def geometry_files(prefix: str) -> dict:
    """{kind: path} of the Workbench geometry ``prefix``'s files, ``WorkbenchFileError`` (a
    ``ValueError``) naming the first that is missing."""
    paths = {k: Path(prefix + s) for k, s in SUFFIXES.items()}
    for key, path in paths.items():
        if not path.is_file():
            hint = ""
            if key == "vertices" and Path(prefix + "-data-facetsVerticesNew.dat").is_file():
                hint = (
                    "; -data-facetsVerticesNew.dat (the de-duplicated vertices of newer Workbench versions) "
                    "is not indexed by the facets' vertex ids, which count three rows per facet"
                )
            raise WorkbenchFileError(
                f"{path}: no such file (a Workbench geometry is the files PREFIX"
                + ", PREFIX".join(SUFFIXES.values())
                + f"){hint}"
            )
    return paths


def _particles(paths):
    """(centres (n, 3) mm, diameters (n,) mm, the line of each particle (n,)) by particle number,
    checked against the nodes file."""
    nodes, _ = _rows(paths["nodes"], (3,), "a node line (x y z)")
    part, part_lines = _rows(paths["particles"], (5,), "a particle line (n x y z d)")
    n = len(nodes)
    if len(part) != n:
        raise WorkbenchFileError(f"{paths['particles']}: {len(part)} particles; {paths['nodes']} has {n} nodes")
    ids = _indices(part[:, :1], part_lines, paths["particles"], "particle number", n, f"{n} nodes")[:, 0]
    if len(np.unique(ids)) != n:
        r = int(np.flatnonzero(np.bincount(ids, minlength=n) > 1)[0])
        lines = part_lines[ids == r].tolist()
        raise WorkbenchFileError(f"{paths['particles']}, lines {lines[0]} and {lines[1]}: particle {r} is given twice")
    negative = np.flatnonzero(part[:, 4] < 0)
    if len(negative):
        r = int(negative[0])
        raise WorkbenchFileError(
            f"{paths['particles']}, line {part_lines[r]}: diameter d = {part[r, 4]:g} mm must be >= 0 "
            "(0 marks a surface node)"
        )
    pts, diam, line = np.empty((n, 3)), np.empty(n), np.empty(n, np.int64)
    pts[ids], diam[ids], line[ids] = part[:, 1:4], part[:, 4], part_lines
    if not np.any(diam > 0):
        raise WorkbenchFileError(f"{paths['particles']}: every diameter is 0: the geometry has no particle")
    scale = float(np.ptp(pts, axis=0).max()) or 1.0
    off = np.flatnonzero(np.abs(pts - nodes).max(axis=1) > 1e-8 * scale + 1e-12)
    if len(off):
        raise WorkbenchFileError(
            f"{paths['particles']}: particle {int(off[0])} at {pts[off[0]].tolist()} is not node {int(off[0])} of "
            f"{paths['nodes']} at {nodes[off[0]].tolist()}"
        )
    return pts, diam, line


def _tetrahedra(paths, n):
    tv, tet_lines = _rows(paths["tets"], (4,), "a tetrahedron line (4 node numbers)")
    tets = _indices(tv, tet_lines, paths["tets"], "node numbers", n, f"{n} nodes")
    flat = np.flatnonzero(np.sort(tets, axis=1)[:, 1:] == np.sort(tets, axis=1)[:, :-1])
    if len(flat):
        r = int(flat[0]) // 3
        raise WorkbenchFileError(f"{paths['tets']}, line {tet_lines[r]}: a node appears twice in {tets[r].tolist()}")
    return tets


def _facets(prefix, paths, tets, n):
    """Per facet: (its particle pair (f, 2), vertices (f, 3, 3), Vol (f,), pArea (f,), lines (f,),
    "LDPM" or "CSL")."""
    verts, _ = _rows(paths["vertices"], (3,), "a facet vertex line (x y z)")
    fv, f_lines = _rows(paths["facets"], (LDPM_COLUMNS, CSL_COLUMNS), "a facet line (LDPM, CSL)")
    csl = fv.shape[1] == CSL_COLUMNS
    c = 1 if csl else 0  # the CSL rows start with their edge
    where = paths["facets"]
    tet = _indices(fv[:, c : c + 1], f_lines, where, "tetrahedron", len(tets), f"{len(tets)} tetrahedra")[:, 0]
    vid = _indices(fv[:, c + 1 : c + 4], f_lines, where, "vertex ids", len(verts), f"{len(verts)} facet vertices")
    if csl:
        edge_path = Path(prefix + EDGES_SUFFIX)
        if not edge_path.is_file():
            raise WorkbenchFileError(f"{edge_path}: no such file (CSL facets name their edges in it)")
        ev, e_lines = _rows(edge_path, (2,), "an edge line (2 node numbers)")
        edges = _indices(ev, e_lines, edge_path, "node numbers", n, f"{n} nodes")
        eid = _indices(fv[:, :1], f_lines, where, "edge", len(edges), f"{len(edges)} edges")[:, 0]
        pair = edges[eid]
        inside = np.all(np.any(pair[:, :, None] == tets[tet][:, None, :], axis=2), axis=1)
        if not inside.all():
            r = int(np.flatnonzero(~inside)[0])
            raise WorkbenchFileError(
                f"{where}, line {f_lines[r]}: edge {eid[r]} {pair[r].tolist()} is not an edge of "
                f"tetrahedron {tet[r]} {tets[tet[r]].tolist()}"
            )
    else:
        back = np.flatnonzero(np.diff(tet) < 0)
        if len(back):
            raise WorkbenchFileError(
                f"{where}, line {f_lines[back[0] + 1]}: LDPM facets come 12 per tetrahedron in "
                f"tetrahedron order; this one's tetrahedron {tet[back[0] + 1]} comes after {tet[back[0]]}"
            )
        counts = np.bincount(tet, minlength=len(tets))
        if np.any(counts != 12):
            r = int(np.flatnonzero(counts != 12)[0])
            raise WorkbenchFileError(
                f"{where}: LDPM facets come 12 per tetrahedron in tetrahedron order; tetrahedron {r} has {counts[r]}"
            )
        pair = np.take_along_axis(tets[tet], LOCAL_PAIR[np.arange(len(tet)) - 12 * tet], axis=1)
    return pair, verts[vid], fv[:, c + 4], fv[:, c + 5], f_lines, "CSL" if csl else "LDPM"


def _mismatch(a, b):
    """Indices where two volumes (mm³) differ by more than the files' 10 digits allow."""
    return np.flatnonzero(np.abs(a - b) > VOLUME_RTOL * np.maximum(np.abs(a), np.abs(b)) + 1e-12)


def read_workbench(prefix, *, mix: MixDesign | None = None) -> LatticeData:
    """The lattice of the Workbench geometry ``PREFIX-data-*.dat`` (LDPM or CSL facets).

    ``mix`` gives the density (t/mm³) of the masses (default: the Dilger mix).  The particles
    are reordered aggregates first (d > 0), then surface nodes (d = 0, given the fictitious
    diameter ``SURFACE_DIAMETER_FACTOR`` × the smallest particle's, the Workbench's own), and
    the geometry is translated so that its bounding box starts at the origin: the shape is
    that box (the bench loads its faces; notches are not recovered).  A file that is missing,
    a line with the wrong number of columns, an index out of range, a negative diameter or a
    facet whose vertices do not enclose its volume is a ``WorkbenchFileError`` (a
    ``ValueError``) naming the file and the line."""
    prefix = _prefix(prefix)
    paths = geometry_files(prefix)
    pts, diam, line = _particles(paths)
    n = len(pts)
    tets = _tetrahedra(paths, n)
    pair, tri, vol, p_area, f_lines, layout = _facets(prefix, paths, tets, n)
    apex = pts[pair]  # (f, 2, 3)
    v = pyramid_volumes(tri[:, None], apex)[:, 0]  # (f, 2)
    l_facet = np.linalg.norm(apex[:, 1] - apex[:, 0], axis=1)
    facets = paths["facets"]
    for wrong, say in (
        (
            _mismatch(v.sum(axis=1), vol),
            lambda r: (
                f"Vol = {vol[r]:.6g} mm³, but the pyramids from particles {pair[r].tolist()} over its "
                f"vertices hold {v[r].sum():.6g} mm³: the facets and the vertices file do not match"
            ),
        ),
        (  # Vol = pArea l/3: the two pyramids over the facet, l the particles' distance
            np.union1d(np.flatnonzero(p_area < 0), _mismatch(p_area * l_facet / 3, vol)),
            lambda r: (
                f"pArea = {p_area[r]:.6g} mm², but the facet's Vol = {vol[r]:.6g} mm³ over the particles' "
                f"distance {l_facet[r]:.6g} mm needs pArea = 3 Vol/l = {3 * vol[r] / l_facet[r]:.6g}"
            ),
        ),
    ):
        if len(wrong):
            raise WorkbenchFileError(f"{facets}, line {f_lines[wrong[0]]}: {say(int(wrong[0]))}")
    # aggregates first, surface nodes after (stable), as a generated lattice
    order = np.argsort(diam <= 0, kind="stable")
    new = np.empty(n, np.int64)
    new[order] = np.arange(n)
    origin = pts.min(axis=0)
    pts, diam, tets, pair = pts[order] - origin, diam[order].copy(), new[tets], new[pair]
    n_agg = int(np.sum(diam > 0))
    d_s = geometry.SURFACE_DIAMETER_FACTOR * float(diam[:n_agg].min())
    diam[n_agg:] = d_s
    ends, inverse = strut_pairs(pair[:, 0], pair[:, 1], n)
    length = np.linalg.norm(pts[ends[:, 1]] - pts[ends[:, 0]], axis=1)
    overlap = np.flatnonzero(length < 0.5 * (diam[ends[:, 0]] + diam[ends[:, 1]]) * (1 - 1e-9))
    if len(overlap):
        a, b = order[ends[overlap[0]]]  # their numbers in the files
        raise WorkbenchFileError(
            f"{paths['particles']}, lines {line[a]} and {line[b]}: particles {int(a)} and {int(b)} share "
            f"facets but overlap: centre distance {length[overlap[0]]:.4g} mm < the mean of their diameters"
        )
    strut_volume = np.bincount(inverse, weights=p_area, minlength=len(ends)) * length / 3.0
    moments = pyramid_second_moments(tri[:, None], apex, v[:, None])[:, 0]  # (f, 2, 3, 3)
    T = cells(pts, ends, strut_volume, pair.ravel(), v.ravel(), moments.reshape(-1, 3, 3), tet_volumes(pts, tets))
    shape = geometry.Shape(tuple(float(s) for s in pts.max(axis=0)))
    moved = "" if not np.any(origin) else f", translated by {(-origin).tolist()} mm"
    return assemble(
        shape,
        pts,
        diam,
        n_agg,
        tets,
        T,
        mix or MixDesign.from_toml(),
        surface=(d_s, np.nan),
        source=f"workbench {prefix} ({layout} facets{moved})",
    )


HEADER = """// ================================================================================
// {title}, written by cslbench {version} in the Chrono Workbench layout
// ================================================================================
//
// Data Structure:
// {columns}
{notes}// Note: All indices are zero-indexed; lengths in mm
//
// ================================================================================
"""


def _table(title, columns, rows, fmt, notes="") -> str:
    from .. import __version__

    head = HEADER.format(title=title, version=__version__, columns=columns, notes=notes)
    return head + "".join(line + "\n" for line in _lines(rows, fmt))


def _lines(rows, fmt) -> list[str]:
    return [fmt % tuple(r) for r in rows]


def _vtk(points, tets) -> str:
    """The tetrahedra as the Workbench's ``-para-mesh.000.vtk`` (legacy ASCII, as TetGen writes)."""
    lines = ["# vtk DataFile Version 2.0", "Unstructured Grid", "ASCII", "DATASET UNSTRUCTURED_GRID"]
    lines += [f"POINTS {len(points)} double", *_lines(points, "%.17g %.17g %.17g"), ""]
    lines += [f"CELLS {len(tets)} {5 * len(tets)}", *_lines(tets, "4  %4d %4d %4d %4d"), ""]
    lines += [f"CELL_TYPES {len(tets)}", *(["10"] * len(tets)), ""]
    return "\n".join(lines) + "\n"


def workbench_files(data: LatticeData) -> dict:
    """The text of each file of ``data`` in the Workbench layout (LDPM facets), by suffix.

    Surface nodes get d = 0 (the Workbench's mark).  Facet k of tetrahedron t is the bench's
    facet (edge k // 2, face k % 2) of ``tessellation.facet_triangles``, the vertices (centroid,
    face centroid, edge midpoint) rows 3(12t + k) + 0, 1, 2.  p is the unit vector of the local
    pair, pArea = |n·p| × the triangle's area, Vol the two pyramids; q and s are the strut's
    frame (``strut_frames``) turned with p.  Numbers are written to 17 digits, so a file read
    back gives the same lattice to round-off."""
    tets = np.asarray(data.tets)
    if tets.size == 0:
        raise ValueError("the lattice has no tetrahedra to write (LatticeData.tets is empty)")
    pts = data.positions
    tri, apex, vol = facet_triangles(pts, tets)  # (t, 6, 2, 3, 3), (t, 6, 2, 3), (t, 6, 2, 2)
    tri, vol = tri.reshape(-1, 3, 3), vol.reshape(-1, 2).sum(axis=1)
    t_of = np.repeat(np.arange(len(tets)), 12)
    pair = np.take_along_axis(tets[t_of], np.tile(LOCAL_PAIR, (len(tets), 1)), axis=1)
    d = pts[pair[:, 1]] - pts[pair[:, 0]]
    p = d / np.linalg.norm(d, axis=1)[:, None]
    p_area = 0.5 * np.abs(np.einsum("fi,fi->f", np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), p))
    lo, hi = np.sort(pair, axis=1).T
    q = geometry.strut_frames(pts[lo], pts[hi])[:, 1]
    s = np.cross(p, q)
    ids = 3 * np.arange(len(t_of))[:, None] + np.arange(3)
    facets = np.column_stack([t_of, ids, vol, p_area, tri.mean(axis=1), p, q, s, np.zeros(len(t_of))])
    diam = np.where(np.arange(data.n_particles) < data.n_aggregate, data.diameters, 0.0)
    f17 = "%.17g"
    return {
        SUFFIXES["nodes"]: _table("Node Data File", "X Y Z", pts, " ".join([f17] * 3)),
        SUFFIXES["particles"]: _table(
            "Particle Data File",
            "n x y z d",
            np.column_stack([np.arange(len(pts)), pts, diam]),
            "%d " + " ".join([f17] * 4),
            "// d: particle diameter; 0 marks a surface node\n",
        ),
        SUFFIXES["tets"]: _table("Tetrahedra Data File", "Node 1 Node 2 Node 3 Node 4", tets, "%d %d %d %d"),
        SUFFIXES["facets"]: _table(
            "Facet Data File",
            "Tet IDx IDy IDz Vol pArea cx cy cz px py pz qx qy qz sx sy sz mF",
            facets,
            "%d %d %d %d " + " ".join([f17] * 14) + " %d",
            "// One line per facet, ordering is Tet 1 (Facet 1-12),...,Tet N (Facet 1-12)\n",
        ),
        SUFFIXES["vertices"]: _table("Facet Vertex Data File", "X Y Z", tri.reshape(-1, 3), " ".join([f17] * 3)),
        MESH_SUFFIX: _vtk(pts, tets),
    }


def write_workbench(data: LatticeData, prefix, *, overwrite: bool = False) -> list[Path]:
    """Write ``data`` as ``PREFIX-data-*.dat`` and ``PREFIX-para-mesh.000.vtk``; returns the paths.

    All or nothing: the files are written beside their places first and moved in only when
    every one is complete.  An existing file of the set is refused unless ``overwrite``."""
    prefix = _prefix(prefix)
    texts = workbench_files(data)
    targets = [Path(prefix + suffix) for suffix in texts]
    folder = targets[0].parent
    if folder.exists() and not folder.is_dir():
        raise ValueError(f"prefix = {prefix!r}: {folder} is a file, not a folder")
    there = [t for t in targets if t.exists()]
    if there and not overwrite:
        raise ValueError(f"prefix = {prefix!r}: {there[0]} exists; give another prefix or overwrite")
    folder.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=folder, prefix=".workbench-") as tmp:
        staged = []
        for target, text in zip(targets, texts.values()):
            path = Path(tmp) / target.name
            path.write_text(text, encoding="utf-8")
            staged.append(path)
        for path, target in zip(staged, targets):
            os.replace(path, target)
    return targets
