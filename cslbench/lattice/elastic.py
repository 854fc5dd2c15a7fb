"""Quasi-static elastic response of a lattice: the assembled stiffness and a uniaxial test."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from .lattice import LatticeData
from .specimens import gauge_strain, nominal_stresses, supports


def _skew(r):
    """(..., 3, 3) matrices [r]x with [r]x v = r x v."""
    z = np.zeros(r.shape[:-1])
    return np.stack([np.stack([z, -r[..., 2], r[..., 1]], -1), np.stack([r[..., 2], z, -r[..., 0]], -1),
                     np.stack([-r[..., 1], r[..., 0], z], -1)], -2)


def strain_operator(data: LatticeData):
    """Per-strut blocks B_1, B_2 (s, 3, 6): ε = B_1 q_1 + B_2 q_2 with q = (u, θ) of the ends.

    From EQUATIONS.md §2: u_c = u + θ x (c - x) = u - [c - x]x θ, ε = R Δ/l.
    """
    R = data.frames / data.length[:, None, None]
    blocks = []
    for k, sign in ((0, -1.0), (1, 1.0)):
        r = data.centres - data.positions[data.ends[:, k]]
        blocks.append(sign * np.concatenate([R, -R @ _skew(r)], axis=2))
    return blocks


def stiffness_matrix(data: LatticeData, strut_stiffness) -> sp.csr_matrix:
    """Global stiffness (6p x 6p, N/mm and N·mm/rad), K = Σ A l Bᵀ D B, for the strut
    stiffness ``strut_stiffness`` in MPa: (s, 3) diagonal D (a law's ``elastic_stiffness``)
    or a full (s, 3, 3) tangent."""
    B1, B2 = strain_operator(data)
    B = np.concatenate([B1, B2], axis=2)  # (s, 3, 12)
    k = np.asarray(strut_stiffness)
    vol = data.area * data.length
    if k.ndim == 3:  # full (s, 3, 3) tangent
        Ke = np.einsum("sai,sab,sbj->sij", B, vol[:, None, None] * k, B)
    else:
        Ke = np.einsum("sai,sa,saj->sij", B, vol[:, None] * k, B)
    dofs = np.concatenate([6 * data.ends[:, :1] + np.arange(6), 6 * data.ends[:, 1:] + np.arange(6)], axis=1)
    rows = np.repeat(dofs, 12, axis=1)
    cols = np.tile(dofs, (1, 12))
    n = 6 * data.n_particles
    return sp.csr_matrix((Ke.ravel(), (rows.ravel(), cols.ravel())), shape=(n, n))


def uniaxial_elastic(data: LatticeData, strut_stiffness, *, strain=1e-4, axis=2, end="free") -> dict:
    """Uniaxial elastic test (``supports``): the far face moved by strain·L along ``axis``.

    Returns E = σ_A/ε (MPa) with ε the imposed end strain, the gauge strain, ν measured on
    the central half of the specimen (lateral faces' mean displacements over the mean
    axial strain there), σ_A and σ_R (equal in equilibrium) and the solve residual.
    """
    K = stiffness_matrix(data, strut_stiffness)
    L = data.shape.size[axis]
    fixed, driven = supports(data, axis, end)
    idx = np.concatenate([fixed, driven])
    val = np.concatenate([np.zeros(len(fixed)), np.full(len(driven), strain * L)])
    n = K.shape[0]
    free = np.setdiff1d(np.arange(n), idx)
    q = np.zeros(n)
    q[idx] = val
    q[free] = spla.spsolve(K[free][:, free].tocsc(), -K[free][:, idx] @ val)
    f = (K @ q).reshape(-1, 6)
    residual = float(np.abs(f.ravel()[free]).max() / np.abs(f.ravel()[idx]).max())
    u = q.reshape(-1, 6)[:, :3]
    sigma_a, sigma_r = nominal_stresses(data, f, axis)
    lat = [a for a in range(3) if a != axis]
    centre = np.abs(data.positions[:, axis] - 0.5 * L) <= 0.25 * L
    lateral = []
    for a in lat:
        w = data.shape.size[a]
        lo_a = centre & (np.abs(data.positions[:, a]) <= 1e-9)
        hi_a = centre & (np.abs(data.positions[:, a] - w) <= 1e-9)
        lateral.append((u[hi_a, a].mean() - u[lo_a, a].mean()) / w)
    axial = gauge_strain(data, u, axis, gauge=0.5 * L)
    return {"E_MPa": sigma_a / strain, "nu": float(-np.mean(lateral) / axial), "sigma_A_MPa": sigma_a,
            "sigma_R_MPa": sigma_r, "axial_strain_centre": float(axial),
            "lateral_strains": [float(v) for v in lateral], "end": end, "relative_residual": residual}
