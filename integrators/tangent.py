"""The consistent tangent of a lattice's load step and the sparse solves with it: Newton's
corrections and the direct differentiation of a converged step (``LoadStepping``)."""

from __future__ import annotations

import warnings

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import scipy.sparse.linalg as spla

from .base import tangent_count
from .explicit import internal_forces


@eqx.filter_jit
def strut_tangent(material, specimen, state, q, t, dt):
    """(n, 3, 3) consistent tangent dσ/dε of every strut (three forward-mode passes)."""
    strain = specimen.strain(q[:, :3], q[:, 3:])

    def stress_of(e):
        return material.update(state, e, t, dt, specimen.struts)[0]

    cols = [jax.jvp(stress_of, (strain,), (jnp.zeros_like(strain).at[:, k].set(1.0),))[1] for k in range(3)]
    return jnp.stack(cols, axis=2)


@eqx.filter_jit
def _force_tangents(material, d_material, specimen, state, d_state, q, dq, t, dt):
    """Forward-mode derivatives of one force evaluation (``internal_forces`` from ``state`` at
    ``q``) along p parameter directions: the law's ``d_material``, the start state's
    ``d_state`` and the DOFs' ``dq`` (leading axis p each).  Returns (df (p, P, 6), the new
    state's derivative)."""

    def one(dm, ds, dqq):
        f = lambda m, st, qq: internal_forces(specimen, m, st, qq, t, dt)[:2]
        return eqx.filter_jvp(f, (material, state, q), (dm, ds, dqq))[1]

    return jax.vmap(one)(d_material, d_state, dq)


def step_sensitivity(traced, d_material, specimen, state, d_state, q, t1, dt, K, unknowns, p):
    """Direct differentiation of one converged load step: with the prescribed motion fixed,
    equilibrium r(q, state, law) = Bᵀ f = 0 (B the ``Unknowns`` basis) gives Bᵀ Kt B dx =
    −Bᵀ(∂f/∂state · d_state + ∂f/∂law · d_law), dq = B dx, Kt the consistent tangent at the
    step's end (the derivative of the same force evaluation).  Returns (dq (p, 6P), df (p,
    6P), the new state's derivative)."""
    n_p = tangent_count(d_material)
    qj = jnp.asarray(q.reshape(p, 6))
    zero = jnp.zeros((n_p, p, 6))
    df0, _ = _force_tangents(traced, d_material, specimen, state, d_state, qj, zero, t1, dt)
    kt = np.asarray(strut_tangent(traced, specimen, state, qj, t1, dt))
    # the regularisation Newton uses: struts at the peak of their boundary have zero tangent
    Kt = unknowns.matrix(specimen.stiffness_matrix(kt) + 1e-9 * K).tocsc()
    rhs = -np.stack([unknowns.reduce(d) for d in np.asarray(df0).reshape(n_p, -1)], axis=1)
    dx = spla.splu(Kt).solve(rhs).T
    dq = jnp.asarray(np.stack([unknowns.expand(d) for d in dx]).reshape(n_p, p, 6))
    df, d_new = _force_tangents(traced, d_material, specimen, state, d_state, qj, dq, t1, dt)
    return np.asarray(dq).reshape(n_p, -1), np.asarray(df).reshape(n_p, -1), d_new


def factorised(A):
    """The solve of a sparse symmetric positive-definite ``A`` (a stiffness of the unknowns) by
    its LU factors.  A symmetric fill-reducing ordering without pivoting leaves 30 % fewer
    nonzeros in L + U than the default COLAMD, and stepped relaxation's iterations are mostly
    this solve (docs/notes/performance-decisions.md)."""
    return spla.splu(
        A.tocsc(), permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options={"SymmetricMode": True}
    ).solve


def newton_correction(traced, specimen, state, trial, f, t1, dt, K, solve, unknowns, p, iterative=True, opening=None):
    """The Newton correction of the unknowns at ``trial`` (forces ``f``): −(Bᵀ Kt B)⁻¹ Bᵀ f with
    Kt assembled from the law's forward-mode tangent, regularised by 1e-9 K (struts at the peak
    of their boundary have zero tangent); the elastic (modified Newton) correction where Kt is
    singular beyond repair.  ``iterative``: try GMRES preconditioned by the elastic ``solve``
    first (``_tangent_solve``); else a direct sparse solve, the cheaper one where Kt is far
    from K (many softened struts).  With an ``Opening`` the drive is an unknown too: the
    bordered system [Bᵀ Kt B, Bᵀ Kt e; gᵀ B, gᵀ e] by elimination (two solves with Bᵀ Kt B)."""
    r_x = unknowns.reduce(f)
    kt = np.asarray(strut_tangent(traced, specimen, state, jnp.asarray(trial.reshape(p, 6)), t1, dt))
    Kt_full = specimen.stiffness_matrix(kt) + 1e-9 * K
    Kt = unknowns.matrix(Kt_full).tocsr()
    if opening is not None:
        rhs = np.stack([r_x, unknowns.reduce(Kt_full @ opening.drive)], axis=1)
        ab = _direct_solve(Kt, rhs)
        if not np.all(np.isfinite(ab)):
            moved = trial - unknowns.expand(solve(r_x))  # the elastic correction, then the control
            opening.project(moved)
            return moved - trial
        dq_a, dq_b = -unknowns.expand(ab[:, 0]), opening.drive - unknowns.expand(ab[:, 1])
        du = (opening.target - opening.g @ (trial + dq_a)) / (opening.g @ dq_b)
        return dq_a + du * dq_b
    dx = _tangent_solve(Kt, r_x, solve) if iterative else _direct_solve(Kt, r_x)
    return -unknowns.expand(dx if np.all(np.isfinite(dx)) else solve(r_x))


def _tangent_solve(Kt, rhs, elastic_solve):
    """Kt⁻¹ rhs: GMRES preconditioned by the factorised elastic stiffness, which takes a few
    iterations while Kt stays close to K (creep, little damage) and saves a fresh sparse LU per
    solve; else a direct solve; NaN where Kt is singular beyond repair."""
    n = rhs.size
    M = spla.LinearOperator((n, n), matvec=elastic_solve, dtype=float)
    dx, info = spla.gmres(Kt, rhs, M=M, rtol=1e-10, atol=0.0, restart=40, maxiter=3)
    if info == 0 and np.all(np.isfinite(dx)):
        return dx
    return _direct_solve(Kt, rhs)


def _direct_solve(Kt, rhs):
    """Kt⁻¹ rhs by a sparse LU; NaN where Kt is singular beyond repair."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", spla.MatrixRankWarning)
            return spla.spsolve(Kt.tocsc(), rhs)
    except RuntimeError:  # SuperLU: singular beyond repair
        return np.full(rhs.shape, np.nan)
