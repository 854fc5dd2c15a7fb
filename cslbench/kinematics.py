"""Rigid-particle kinematics of lattice struts (EQUATIONS.md §2), vectorised over struts.

Particles carry 6 DOF: translation u (mm) and small rotation θ (rad).  A strut
joins particles ``i`` (1) and ``j`` (2); its local frame rows are (n, m, ℓ) with n
the unit vector from 1 to 2, and its interaction point c lies at l1 from particle 1.
``strut_strains`` and ``strut_forces`` are exact transposes: for any u, θ and σ,
Σ f·u + Σ M·θ = Σ A l σ·ε (virtual work).
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np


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


def strut_strains(u, theta, ends, x, c, frames, l):
    """Strains (n, 3) in the (N, M, L) frames from particle motions.

    Arguments:
        u, theta: (p, 3) particle translations (mm) and rotations (rad).
        ends: (n, 2) integer particle indices (1, 2) of each strut.
        x: (p, 3) particle centres (mm); c: (n, 3) interaction points (mm).
        frames: (n, 3, 3) rows (n, m, ℓ); l: (n,) lengths (mm).
    """
    i, j = ends[:, 0], ends[:, 1]
    uc1 = u[i] + jnp.cross(theta[i], c - x[i])
    uc2 = u[j] + jnp.cross(theta[j], c - x[j])
    return jnp.einsum("sab,sb->sa", frames, uc2 - uc1) / l[:, None]


def strut_forces(stress, area, ends, x, c, frames, n_particles: int):
    """Particle forces (p, 3) in N and moments (p, 3) in N·mm from strut stresses (n, 3).

    The strut force t = A σ (local frame) acts at c: +t and (c - x2) × t on particle 2,
    -t and -(c - x1) × t on particle 1.
    """
    i, j = ends[:, 0], ends[:, 1]
    t = jnp.einsum("sba,sb->sa", frames, area[:, None] * stress)
    f = jnp.zeros((n_particles, 3)).at[j].add(t).at[i].add(-t)
    m = jnp.zeros((n_particles, 3)).at[j].add(jnp.cross(c - x[j], t)).at[i].add(-jnp.cross(c - x[i], t))
    return f, m
