"""The bench's lattice specimens: the Dilger prism and the notched tension specimen."""

from __future__ import annotations

import numpy as np

from .geometry import Shape
from .lattice import LatticeData, build_lattice
from .mix import MixDesign

PRISM_SIZE_MM = (60.0, 60.0, 240.0)
"""Dilger prism, loaded along z (paper §6)."""
GAUGE_LENGTH_MM = 160.0
"""Central gauge length of the prism's nominal strain (paper §6)."""
NOTCHED_SIZE_MM = (100.0, 40.0, 100.0)
"""Notched tension specimen: width x 100, thickness y 40 (paper), height z 100, loaded along z.
[assumption] The paper's Fig. 3a is not in the text; with two side notches of 12.5 mm the
ligament is 75 mm x 40 mm = 3000 mm², so a nominal ligament strength of ~1.7 MPa (about
0.7 f_t of this concrete, f_t ≈ 2.4 MPa) gives the paper's ≈ 5 kN peak."""
NOTCH_DEPTH_MM = 12.5
NOTCH_WIDTH_MM = 3.0


def prism(seed: int, *, mix: MixDesign | None = None, size=PRISM_SIZE_MM, gap: float = 0.0) -> LatticeData:
    """The 60 x 60 x 240 mm prism of the Dilger concrete (≈ 2 000 coarse particles)."""
    return build_lattice(Shape(tuple(size)), mix or MixDesign.from_toml(), seed=seed, gap=gap)


def notched(seed: int, *, mix: MixDesign | None = None, size=NOTCHED_SIZE_MM, depth=NOTCH_DEPTH_MM,
            width=NOTCH_WIDTH_MM, gap: float = 0.0) -> LatticeData:
    """A direct-tension specimen with two side notches at mid-height (faces x = 0 and x = W)."""
    w, t, h = size
    if not (0 < depth < w / 2 and 0 < width < h):
        raise ValueError(f"notch depth {depth!r} mm must lie in (0, {w / 2}) and width {width!r} in (0, {h})")
    z0, z1 = 0.5 * (h - width), 0.5 * (h + width)
    notches = (((0.0, 0.0, z0), (depth, t, z1)), ((w - depth, 0.0, z0), (w, t, z1)))
    return build_lattice(Shape(tuple(size), notches), mix or MixDesign.from_toml(), seed=seed, gap=gap)


def face_nodes(data: LatticeData, axis: int, side: str, tol: float = 1e-9) -> np.ndarray:
    """Indices of the surface nodes on the face ``axis`` = 0 (``side="min"``) or = size."""
    value = 0.0 if side == "min" else data.shape.size[axis]
    return np.flatnonzero(np.abs(data.positions[:, axis] - value) <= tol)


END_CONDITIONS = ("free", "bonded")


def supports(data: LatticeData, axis: int = 2, end: str = "free"):
    """Prescribed DOFs of a uniaxial test along ``axis``: ``(fixed, driven)``, arrays of
    global DOF indices (6 per particle: u_x, u_y, u_z, θ_x, θ_y, θ_z).

    The surface nodes of the face axis = 0 are held, those of the opposite face are
    driven along ``axis``.  ``end="free"``: only the axial DOF of the end nodes is
    prescribed (laterally free, frictionless platens), plus three lateral DOFs at the
    held face that remove the rigid-body modes; ``end="bonded"``: every DOF of the end
    nodes is prescribed (glued platens; the driven face's lateral DOFs and rotations
    held at zero).
    """
    if end not in END_CONDITIONS:
        raise ValueError(f"end = {end!r} must be one of {END_CONDITIONS}")
    lo, hi = face_nodes(data, axis, "min"), face_nodes(data, axis, "max")
    driven = 6 * hi + axis
    if end == "bonded":
        fixed = np.concatenate([(6 * lo[:, None] + np.arange(6)).ravel(),
                                (6 * hi[:, None] + np.delete(np.arange(6), axis)).ravel()])
        return np.sort(fixed), driven
    lat = [a for a in range(3) if a != axis]
    p = data.positions[lo][:, lat]
    corner = lo[np.argmin(np.sum(p**2, axis=1))]
    far = lo[np.argmax(p[:, 1] - np.abs(p[:, 0]))]  # along the second lateral axis from the corner
    fixed = np.concatenate([6 * lo + axis, [6 * corner + lat[0], 6 * corner + lat[1], 6 * far + lat[0]]])
    return np.sort(fixed), driven


def nominal_stresses(data: LatticeData, nodal_forces, axis: int = 2):
    """σ_A and σ_R (MPa): the axial force on the driven (axis = max) and on the held
    (axis = 0) face's nodes, each over the specimen's cross-section; ``nodal_forces`` is
    (p, 3) or (p, 6).  Both are positive in tension (σ_R is the reaction's reverse)."""
    f = np.asarray(nodal_forces)[:, axis]
    area = float(np.prod([data.shape.size[a] for a in range(3) if a != axis]))
    return f[face_nodes(data, axis, "max")].sum() / area, -f[face_nodes(data, axis, "min")].sum() / area


def gauge_strain(data: LatticeData, u, axis: int = 2, gauge: float = GAUGE_LENGTH_MM, slab: float = 5.0):
    """Nominal strain over the central ``gauge`` (mm): the difference of the mean axial
    displacement of the aggregate particles in two slabs ``slab`` mm thick centred at
    L/2 ± gauge/2, over the distance between the slabs' mean positions."""
    L = data.shape.size[axis]
    if not 0 < gauge < L:
        raise ValueError(f"gauge = {gauge!r} mm must lie in (0, {L})")
    x = data.positions[: data.n_aggregate, axis]
    u = np.asarray(u)[: data.n_aggregate, axis]
    lo = np.abs(x - (0.5 * L - 0.5 * gauge)) <= 0.5 * slab
    hi = np.abs(x - (0.5 * L + 0.5 * gauge)) <= 0.5 * slab
    if not lo.any() or not hi.any():
        raise ValueError(f"no particle within the {slab:g} mm gauge slabs; use a thicker slab")
    return (u[hi].mean() - u[lo].mean()) / (x[hi].mean() - x[lo].mean())


def load_displacement(data: LatticeData, nodal_forces, u, axis: int = 2):
    """Notched specimen: load (N) on the driven face and the mean axial displacement (mm)
    of the driven face's nodes relative to the held face's."""
    hi, lo = face_nodes(data, axis, "max"), face_nodes(data, axis, "min")
    u = np.asarray(u)[:, axis]
    return float(np.asarray(nodal_forces)[hi, axis].sum()), float(u[hi].mean() - u[lo].mean())
