"""Specimen shapes, random particle placement and surface nodes.

A shape is an axis-aligned box [0, size] (mm) minus optional axis-aligned notch boxes.
Particles are spheres placed one by one, largest first, at uniform random positions
(try and reject): no overlap (plus an optional gap), fully inside the shape and at
least half a surface-node diameter away from every face (so that every strut to a
surface node has l >= (D1 + D2)/2).  Candidates are drawn and checked in batches
against a KD-tree of the particles already placed, then accepted in draw order, so
placement is vectorised and reproducible bit for bit for a given seed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import cKDTree

SURFACE_SPACING_FACTOR = 1.5
"""Surface-node spacing as a multiple of the smallest particle diameter (LDPM-style)."""
SURFACE_DIAMETER_FACTOR = 1.1
"""Fictitious diameter of surface nodes as a multiple of the smallest diameter (LDPM codes)."""
SURFACE_JITTER = 0.1
"""In-plane jitter of interior face nodes, as a fraction of the spacing (avoids degenerate
co-spherical Delaunay input); nodes on edges and corners are not moved."""


@dataclass(frozen=True)
class Shape:
    """A box of ``size`` (lx, ly, lz) mm with notch boxes ``notches`` ((lo, hi), ...) removed."""

    size: tuple
    notches: tuple = field(default_factory=tuple)

    def __post_init__(self):
        s = np.asarray(self.size, dtype=float)
        if s.shape != (3,) or np.any(~np.isfinite(s)) or np.any(s <= 0):
            raise ValueError(f"size = {self.size!r} must be three positive lengths (mm)")
        for lo, hi in self.notches:
            if np.any(np.asarray(hi) <= np.asarray(lo)):
                raise ValueError(f"notch {lo!r}-{hi!r} must have hi > lo in every axis")

    @property
    def box_volume(self) -> float:
        return float(np.prod(self.size))

    @property
    def volume(self) -> float:
        """Box volume minus the notches inside it, mm³."""
        v = self.box_volume
        for lo, hi in self.notches:
            lo_c = np.clip(lo, 0, self.size)
            hi_c = np.clip(hi, 0, self.size)
            v -= float(np.prod(np.maximum(hi_c - lo_c, 0)))
        return v

    def clearance_ok(self, x, r):
        """(n,) True where spheres (centres x, radii r) keep clear of every notch box."""
        ok = np.ones(len(x), bool)
        for lo, hi in self.notches:
            nearest = np.clip(x, np.asarray(lo), np.asarray(hi))
            ok &= np.sum((x - nearest) ** 2, axis=1) >= r**2
        return ok


class PlacementError(ValueError):
    """A particle could not be placed within the attempt budget; ``needed_mm`` is the width a
    particle needs (its diameter and the margins, mm) where it does not fit at all."""

    def __init__(self, message: str, needed_mm: float | None = None):
        super().__init__(message)
        self.needed_mm = needed_mm


def place_particles(
    shape: Shape,
    counts: dict,
    *,
    seed: int,
    margin: float,
    gap: float = 0.0,
    attempts_per_particle: int = 2000,
    batch: int = 4096,
):
    """Centres (n, 3) and diameters (n,) of non-overlapping spheres, largest first.

    Arguments:
        counts: diameter (mm) -> number of particles.
        seed: seed of ``numpy.random.default_rng``; the same seed gives the same particles.
        margin: extra clearance from every face and notch (mm), on top of the radius.
        gap: minimum surface-to-surface distance between particles (mm).
        attempts_per_particle: the budget; exceeding it raises ``PlacementError`` with
            what was placed per size and the volume fraction reached.
    """
    if gap < 0 or margin < 0:
        raise ValueError(f"gap = {gap!r} and margin = {margin!r} mm must be >= 0")
    rng = np.random.default_rng(seed)
    size = np.asarray(shape.size, dtype=float)
    xs, ds = [np.zeros((0, 3))], [np.zeros(0)]
    placed_per_size = {}
    for d in sorted(counts, reverse=True):
        need, r = int(counts[d]), 0.5 * float(d)
        if need <= 0:
            continue
        lo, hi = np.full(3, r + margin), size - r - margin
        if np.any(hi <= lo):
            raise PlacementError(
                f"particles of {d:g} mm do not fit in the specimen {' x '.join(f'{v:.4g}' for v in size)} mm "
                f"with margin {margin:.3g} mm",
                needed_mm=float(d + 2 * margin),
            )
        got, tried = [], 0
        budget = attempts_per_particle * need
        while len(got) < need:
            # the KD-tree holds every particle placed so far, this size's included
            x_all = np.concatenate(xs + ([np.asarray(got)] if got else []))
            d_all = np.concatenate(ds + [np.full(len(got), float(d))])
            tree = cKDTree(x_all) if len(x_all) else None
            r_max = 0.5 * float(d_all.max()) if len(d_all) else r
            if tried >= budget:
                placed_per_size[d] = len(got)
                frac = float(np.sum(np.pi * d_all**3 / 6)) / shape.volume
                raise PlacementError(
                    f"could not place particle {len(got) + 1} of {need} of diameter {d:g} mm after {tried} attempts; "
                    f"placed per size (mm: count): {placed_per_size}; volume fraction reached {frac:.4f}"
                )
            m = min(batch, max(64, 4 * (need - len(got))))
            cand = lo + rng.random((m, 3)) * (hi - lo)
            tried += m
            ok = shape.clearance_ok(cand, r + margin)
            if tree is not None:
                for k, nb in enumerate(tree.query_ball_point(cand, r + r_max + gap)):
                    if ok[k] and nb:
                        dist = np.linalg.norm(x_all[nb] - cand[k], axis=1)
                        ok[k] = np.all(dist >= r + 0.5 * d_all[nb] + gap)
            cand = cand[ok]
            # accept in draw order: a candidate loses to an earlier accepted one of this batch
            earlier = [[] for _ in range(len(cand))]
            if len(cand) > 1:
                for i, j in cKDTree(cand).query_pairs(2 * r + gap, output_type="ndarray"):
                    earlier[max(i, j)].append(min(i, j))
            accepted = np.zeros(len(cand), bool)
            for k in range(len(cand)):
                if len(got) == need:
                    break
                if not accepted[earlier[k]].any():
                    accepted[k] = True
                    got.append(cand[k])
        placed_per_size[d] = len(got)
        xs.append(np.asarray(got))
        ds.append(np.full(len(got), float(d)))
    return np.concatenate(xs), np.concatenate(ds)


def in_void(shape: Shape, x, tol=1e-9):
    """(n,) True for points in a notch's open region: strictly inside it, or on the part
    of a box face that the notch opens (a notch face inside the box is not void)."""
    size = np.asarray(shape.size, float)
    out = np.zeros(len(x), bool)
    for lo, hi in shape.notches:
        lo, hi = np.asarray(lo, float), np.asarray(hi, float)
        strictly = (x > lo + tol) & (x < hi - tol)
        opening = ((np.abs(x) <= tol) & (lo <= tol)) | ((np.abs(x - size) <= tol) & (hi >= size - tol))
        out |= np.all(strictly | opening, axis=1)
    return out


def _grid(n_cells: int, length: float):
    return np.linspace(0.0, length, n_cells + 1)


def surface_nodes(shape: Shape, spacing: float, *, seed: int, min_distance: float = 0.0):
    """Nodes (k, 3) on the faces of the box and of its notches.

    Each face gets a regular grid of about ``spacing`` (mm); its interior nodes are
    jittered in-plane by ``SURFACE_JITTER·spacing`` (seeded), nodes on edges and corners
    are shared between faces and not moved.  Nodes in a notch's void are dropped, and
    where grids of different faces meet (at a notch opening) nodes closer than
    ``min_distance`` to an earlier one are thinned out, edge and corner nodes first kept.
    """
    if not spacing > 0:
        raise ValueError(f"spacing = {spacing!r} mm must be > 0")
    rng = np.random.default_rng(seed + 7919)
    boxes = [(np.zeros(3), np.asarray(shape.size, float))] + [
        (np.clip(np.asarray(lo, float), 0, shape.size), np.clip(np.asarray(hi, float), 0, shape.size))
        for lo, hi in shape.notches
    ]
    pts = []
    for lo, hi in boxes:
        ext = hi - lo
        for axis in range(3):
            a, b = [k for k in range(3) if k != axis]
            ga = lo[a] + _grid(max(1, math.ceil(ext[a] / spacing)), ext[a])
            gb = lo[b] + _grid(max(1, math.ceil(ext[b] / spacing)), ext[b])
            A, B = np.meshgrid(ga, gb, indexing="ij")
            interior = np.zeros_like(A, bool)
            interior[1:-1, 1:-1] = True
            h_a = ext[a] / max(1, len(ga) - 1)
            h_b = ext[b] / max(1, len(gb) - 1)
            A = A + interior * rng.uniform(-1, 1, A.shape) * SURFACE_JITTER * h_a
            B = B + interior * rng.uniform(-1, 1, B.shape) * SURFACE_JITTER * h_b
            for plane in (lo[axis], hi[axis]):
                p = np.zeros((A.size, 3))
                p[:, axis] = plane
                p[:, a] = A.ravel()
                p[:, b] = B.ravel()
                pts.append(p)
    pts = np.concatenate(pts)
    pts = pts[~in_void(shape, pts)]
    _, keep = np.unique(np.round(pts, 9), axis=0, return_index=True)
    pts = pts[np.sort(keep)]
    if min_distance > 0:
        # border (unjittered) nodes first: they lie on the grid lines, k·h from the box corner
        on_line = np.zeros(len(pts), bool)
        for axis in range(3):
            on_line |= np.isclose(np.remainder(pts[:, axis] + 1e-9, spacing), 1e-9, atol=1e-6)
        order = np.argsort(~on_line, kind="stable")
        pts = pts[order]
        neighbours = cKDTree(pts).query_ball_point(pts, min_distance * (1 - 1e-9))
        alive = np.ones(len(pts), bool)
        for k, nb in enumerate(neighbours):
            if alive[k]:
                alive[[j for j in nb if j > k]] = False
        pts = pts[alive]
    return pts


def strut_frames(x1, x2):
    """Deterministic orthonormal frames (n_struts, 3, 3), rows (n, m, ℓ).

    m is built from the global axis least aligned with n (ties go to the lowest
    axis index), so the frame depends only on the two positions.
    """
    x1 = np.atleast_2d(np.asarray(x1, dtype=float))
    x2 = np.atleast_2d(np.asarray(x2, dtype=float))
    d = x2 - x1
    length = np.linalg.norm(d, axis=1)
    if np.any(length <= 0):
        i = int(np.argmax(length <= 0))
        raise ValueError(f"strut {i} has coincident end points (length {length[i]!r} mm)")
    n = d / length[:, None]
    helper = np.eye(3)[np.argmin(np.abs(n), axis=1)]
    m = np.cross(n, helper)
    m /= np.linalg.norm(m, axis=1)[:, None]
    ell = np.cross(n, m)
    return np.stack([n, m, ell], axis=1)
