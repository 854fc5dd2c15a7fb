"""Quasi-static elastic response of a lattice: a uniaxial test by a direct sparse solve."""

from __future__ import annotations

import numpy as np
import scipy.sparse.linalg as spla

from ..lattice.build import LatticeData
from ..protocols.lattice import supports
from ..specimens.lattice import stiffness_matrix
from .observations import gauge_strain, nominal_stresses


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
        if not (lo_a.any() and hi_a.any()):
            raise ValueError(
                f"the lattice has no surface node on a lateral face ({'xyz'[a]} = 0 or {w:.4g} mm) in the central "
                f"half of its length: Poisson's ratio cannot be measured on it"
            )
        lateral.append((u[hi_a, a].mean() - u[lo_a, a].mean()) / w)
    axial = gauge_strain(data, u, axis, gauge=0.5 * L)
    return {
        "E_MPa": sigma_a / strain,
        "nu": float(-np.mean(lateral) / axial),
        "sigma_A_MPa": sigma_a,
        "sigma_R_MPa": sigma_r,
        "axial_strain_centre": float(axial),
        "lateral_strains": [float(v) for v in lateral],
        "end": end,
        "relative_residual": residual,
    }
