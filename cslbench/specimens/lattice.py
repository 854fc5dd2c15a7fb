"""A lattice as a specimen: rigid-particle kinematics of its struts, its lumped masses and
its assembled elastic stiffness."""

from __future__ import annotations

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import scipy.sparse as sp

from integrators.interfaces import AbstractLatticeSpecimen, AbstractSpecimen
from materials import StrutGeometry

from ..lattice.build import LatticeData
from .kinematics import strut_forces, strut_strains


def _skew(r):
    """(..., 3, 3) matrices [r]x with [r]x v = r x v."""
    z = np.zeros(r.shape[:-1])
    return np.stack(
        [
            np.stack([z, -r[..., 2], r[..., 1]], -1),
            np.stack([r[..., 2], z, -r[..., 0]], -1),
            np.stack([-r[..., 1], r[..., 0], z], -1),
        ],
        -2,
    )


def strain_operator(data: LatticeData):
    """Per-strut blocks B_1, B_2 (s, 3, 6): ε = B_1 q_1 + B_2 q_2 with q = (u, θ) of the ends.

    From docs/equations.md, Kinematics: u_c = u + θ x (c - x) = u - [c - x]x θ, ε = R Δ/l.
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


class LatticeSpecimen(AbstractLatticeSpecimen):
    """A lattice as an ``AbstractSpecimen``: rigid-particle kinematics of all its struts.

    Built with ``LatticeSpecimen.from_data(data)``; ``data`` keeps the NumPy view
    (statistics, masses, supports)."""

    positions: jnp.ndarray
    struts: StrutGeometry
    frames: jnp.ndarray
    centres: jnp.ndarray
    ends: np.ndarray
    data: LatticeData = eqx.field(static=True)

    @classmethod
    def from_data(cls, data: LatticeData) -> LatticeSpecimen:
        return cls(
            positions=jnp.asarray(data.positions),
            struts=data.struts(),
            frames=jnp.asarray(data.frames),
            centres=jnp.asarray(data.centres),
            ends=np.asarray(data.ends),
            data=data,
        )

    def strain(self, u, theta):
        return strut_strains(u, theta, self.ends, self.positions, self.centres, self.frames, self.struts.l)

    def forces(self, stress):
        return strut_forces(
            stress, self.struts.area, self.ends, self.positions, self.centres, self.frames, self.positions.shape[0]
        )

    @property
    def mass(self) -> np.ndarray:
        """(p, 6): each particle's cell mass (t) on the translations, the diagonal of its
        cell's rotational inertia (t·mm²) on the rotations."""
        d = self.data
        return np.concatenate([np.repeat(d.mass[:, None], 3, axis=1), np.einsum("pii->pi", d.inertia)], axis=1)

    def stiffness_matrix(self, strut_stiffness):
        """Sparse global stiffness (6p x 6p) of the strut stiffness ((n, 3) diagonal or
        (n, 3, 3) tangent), MPa."""
        return stiffness_matrix(self.data, strut_stiffness)

    def table(self, rows, material) -> dict:
        """The recorded observations and energies (``integrators.rows.Rows``), with the nominal
        strain (the driven end's displacement over the specimen length along z) second."""
        rows = {k: np.asarray(v) for k, v in rows.columns.items() if np.ndim(v) == 1}
        cols = {"time_s": rows.pop("time_s")}
        if "end_displacement_mm" in rows:
            cols["nominal_strain"] = rows.pop("end_displacement_mm") / self.data.shape.size[2]
        return {**cols, **rows}

    def describe(self) -> dict:
        s = self.data.statistics()
        return {
            "kind": "lattice",
            **{k: s[k] for k in ("specimen_size_mm", "notches_mm", "seed", "particles", "surface_nodes", "struts")},
        }

    def split(self, bounds) -> tuple[StrutBlock, ...]:
        """The struts ``bounds[b] <= i < bounds[b + 1]`` of each block b as a ``StrutBlock``
        over all particles (``integrators.blocks``: the explicit step's strut blocks)."""
        return tuple(
            StrutBlock(
                positions=self.positions,
                struts=jax.tree_util.tree_map(lambda a: a[lo:hi], self.struts),
                frames=self.frames[lo:hi],
                centres=self.centres[lo:hi],
                ends=self.ends[lo:hi],
                first=lo,
            )
            for lo, hi in zip(bounds[:-1], bounds[1:])
        )


class StrutBlock(AbstractSpecimen):
    """A contiguous range of a lattice's struts, acting on all of its particles: the
    same kinematics as ``LatticeSpecimen`` for struts ``first`` … ``first + struts.n - 1``.
    Its forces are those struts' share of the lattice's; the blocks' shares add up to
    the lattice's forces.  Made by ``LatticeSpecimen.split``."""

    positions: jnp.ndarray
    struts: StrutGeometry
    frames: jnp.ndarray
    centres: jnp.ndarray
    ends: np.ndarray
    first: int = eqx.field(static=True)

    def strain(self, u, theta):
        return strut_strains(u, theta, self.ends, self.positions, self.centres, self.frames, self.struts.l)

    def forces(self, stress):
        return strut_forces(
            stress, self.struts.area, self.ends, self.positions, self.centres, self.frames, self.positions.shape[0]
        )

    def table(self, rows, material) -> dict:
        raise TypeError("a StrutBlock is a part of a LatticeSpecimen's step, not a specimen to run")

    def describe(self) -> dict:
        return {
            "kind": "strut-block",
            "first_strut": self.first,
            "struts": self.struts.n,
            "particles": int(self.positions.shape[0]),
        }
