"""Rigid-particle kinematics of lattice struts (docs/equations.md, Kinematics), vectorised over struts.

Particles carry 6 DOF: translation u (mm) and small rotation θ (rad).  A strut
joins particles ``i`` (1) and ``j`` (2); its local frame rows are (n, m, ℓ) with n
the unit vector from 1 to 2, and its interaction point c lies at l1 from particle 1.
``strut_strains`` and ``strut_forces`` are exact transposes: for any u, θ and σ,
Σ f·u + Σ M·θ = Σ A l σ·ε (virtual work).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp


def strut_strains(u, theta, ends, x, c, frames, l):
    """Strains (n, 3) in the (N, M, L) frames from particle motions.

    Arguments:
        u, theta: (p, 3) particle translations (mm) and rotations (rad).
        ends: (n, 2) integer particle indices (1, 2) of each strut.
        x: (p, 3) particle centres (mm); c: (n, 3) interaction points (mm).
        frames: (n, 3, 3) rows (n, m, ℓ); l: (n,) lengths (mm).
    """
    # The displacement of a particle's material at c is u + θ × (c - x) = w + θ × c with
    # w = u - θ × x, a per-particle quantity: one gather of (w, θ) rows per end and one
    # cross product per strut instead of two (and no gather of x), with ``strut_forces``' matching
    # form (docs/notes/performance-decisions.md); the rounding it adds is ~eps·|θ||x|.
    wt = jnp.concatenate([u - jnp.cross(theta, x), theta], axis=1)
    jump = wt[ends[:, 1]] - wt[ends[:, 0]]
    d = jump[:, :3] + jnp.cross(jump[:, 3:], c)
    return jump_strains(frames, l, d)


def strut_forces(stress, area, ends, x, c, frames, n_particles: int):
    """Particle forces (p, 3) in N and moments (p, 3) in N·mm from strut stresses (n, 3).

    The strut force t = A σ (local frame) acts at c: +t and (c - x2) × t on particle 2,
    -t and -(c - x1) × t on particle 1.
    """
    # the transpose of ``strut_strains``' form: each strut adds (t, c × t) to particle 2 and
    # subtracts it from particle 1, and a particle's moment about its centre is then
    # Σ c × t - x × Σ t.  Two separate segment sums: on XLA's CPU backend a chain of
    # .at[].add() into one array costs about twice as much
    t = force_vectors(frames, area, stress)
    tc = jnp.concatenate([t, jnp.cross(c, t)], axis=1)
    s = jax.ops.segment_sum(tc, ends[:, 1], n_particles) - jax.ops.segment_sum(tc, ends[:, 0], n_particles)
    f = s[:, :3]
    return f, s[:, 3:] - jnp.cross(x, f)


def jump_strains(frames, l, d):
    """Local strains R d / l (n, 3) of the struts' displacement jumps d (n, 3) in mm at their
    interaction points; ``frames`` (n, 3, 3), lengths ``l`` (n,) mm (``fenced``)."""
    return fenced(_jump_strains, frames, l, d)


def force_vectors(frames, area, stress):
    """Global strut forces t = Rᵀ A σ (n, 3) in N of local stresses ``stress`` (n, 3) MPa on
    cross-sections ``area`` (n,) mm² (``fenced``)."""
    return fenced(_force_vectors, frames, area, stress)


def _jump_strains(frames, l, d):
    return to_local(frames, d) / l[:, None]


def _force_vectors(frames, area, stress):
    return to_global(frames, area[:, None] * stress)


def to_local(frames, v):
    """R v per strut: the (n, 3) components along the frame rows (n, m, ℓ) of global vectors
    ``v`` (n, 3); ``frames`` (n, 3, 3).  Written as three products with the frame's columns
    (slices of the (n, 9) rows), which XLA compiles to one streaming loop; see ``fenced``."""
    f = frames.reshape(-1, 9)
    return f[:, 0::3] * v[:, 0:1] + f[:, 1::3] * v[:, 1:2] + f[:, 2::3] * v[:, 2:3]


def to_global(frames, v):
    """Rᵀ v per strut: the global (n, 3) vectors of local components ``v`` (n, 3)."""
    f = frames.reshape(-1, 9)
    return f[:, 0:3] * v[:, 0:1] + f[:, 3:6] * v[:, 1:2] + f[:, 6:9] * v[:, 2:3]


def fenced(fn, probe, *args):
    """``fn(probe, *args)``, on XLA's CPU backend evaluated inside a conditional whose two
    branches are both ``fn``, so that XLA's fusion can neither merge it with the operations
    around it nor copy it into several consumers; elsewhere (GPU) just ``fn(probe, *args)``.

    The predicate, ``probe``'s first element equal to itself, is unknown at compile time
    (false only for NaN, which takes the same ``fn``), so the conditional stays.  Why: the
    frame products as elementwise loops are cheaper than XLA's batched ``dot``, but left to fuse
    freely XLA builds their input in a transposed layout and copies the strains into several of
    the law's fusions, which makes the step slower; fenced, it is faster than with the ``dot``
    (docs/notes/performance-decisions.md).  ``probe`` should be an argument that
    is not batched (the frames): under ``vmap`` a batched predicate turns the conditional into
    a select of both branches, which is still right but computes ``fn`` twice."""
    if jax.default_backend() != "cpu" or jnp.size(probe) == 0:
        return fn(probe, *args)
    first = jnp.ravel(probe)[0]
    return jax.lax.cond(first == first, fn, fn, probe, *args)
