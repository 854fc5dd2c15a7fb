"""Load stepping without inertia: the loop over load steps shared by ``Newton`` and
``SteppedRelaxation``, which differ only in how each step's equilibrium is found."""

from __future__ import annotations

import abc
import math
import warnings
from typing import ClassVar

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import scipy.sparse.linalg as spla

from .base import (
    AbstractIntegrator,
    check_count,
    check_inputs,
    interruption_reason,
    recorded,
    tangent_count,
    with_tangents,
    zero_tangents,
)
from .errors import ConvergenceError, IntegrationError, NonFiniteStateError
from .explicit import ENERGIES, elastic_energy, internal_forces
from .interfaces import AbstractLatticeProtocol, AbstractLatticeSpecimen
from .progress import Progress
from .strut_control import _all_finite, as_traced


@eqx.filter_jit
def _residual(material, specimen, state, q, t, dt):
    f, new_state, strain, stress = internal_forces(specimen, material, state, q, t, dt)
    return f, new_state, stress, _all_finite((f, new_state))


_stored_energy = eqx.filter_jit(elastic_energy)
"""``elastic_energy`` compiled: of an accepted iterate's strut stresses, kept on the device
with its state (no second law evaluation)."""


@eqx.filter_jit
def _strut_tangent(material, specimen, state, q, t, dt):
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


def _step_sensitivity(traced, d_material, specimen, state, d_state, q, t1, dt, K, free, p):
    """Direct differentiation of one converged load step: with the prescribed DOFs fixed,
    equilibrium f_free(q, state, law) = 0 gives Kt_ff dq_f = −(∂f/∂state · d_state + ∂f/∂law ·
    d_law)_f, Kt the consistent tangent at the step's end (the derivative of the same force
    evaluation).  Returns (dq (p, 6P), df (p, 6P), the new state's derivative)."""
    n_p = tangent_count(d_material)
    qj = jnp.asarray(q.reshape(p, 6))
    zero = jnp.zeros((n_p, p, 6))
    df0, _ = _force_tangents(traced, d_material, specimen, state, d_state, qj, zero, t1, dt)
    kt = np.asarray(_strut_tangent(traced, specimen, state, qj, t1, dt))
    # the regularisation Newton uses: struts at the peak of their boundary have zero tangent
    Kt = (specimen.stiffness_matrix(kt) + 1e-9 * K).tocsc()[free][:, free]
    rhs = -np.asarray(df0).reshape(n_p, -1)[:, free].T
    dq = np.zeros((n_p, 6 * p))
    dq[:, free] = spla.splu(Kt).solve(rhs).T
    dq = jnp.asarray(dq.reshape(n_p, p, 6))
    df, d_new = _force_tangents(traced, d_material, specimen, state, d_state, qj, dq, t1, dt)
    return np.asarray(dq).reshape(n_p, -1), np.asarray(df).reshape(n_p, -1), d_new


class LoadStepping(AbstractIntegrator):
    """Displacement- (or load-) controlled equilibrium at every load step, no inertia: the
    load-step loop shared by ``Newton`` (Newton) and ``SteppedRelaxation``, which
    differ only in how they reach the equilibrium of one step (``_solve``).  The law sees
    the physical strain rate: each step's Δt is the real time it spans, and its state is
    committed only at the end of the step.  A step whose solve fails is cut in half, up
    to ``max_cuts`` times; then ``ConvergenceError`` says where.

    The specimen must offer ``stiffness_matrix(k)`` (the sparse K of a diagonal strut
    stiffness k (n, 3)); the protocol is the same as for ``ExplicitDynamics`` (masses unused).
    Two optional protocol attributes: ``times`` (the step times, s, from 0, e.g. log-spaced
    for creep; default ``steps`` equal steps over the duration) and ``control = (name,
    target)``: load control — the prescribed DOFs move as ``prescribed_velocity`` × u
    (u an unknown of each step, found by secant iterations) so that the observation
    ``name`` equals ``target(t)`` (see ``cslbench.lattice.loading.sustained``).

    Rows: the protocol's observations, ``iterations`` of each step and its
    ``residual_ratio`` = max |free-DOF force| / max |reaction| at the accepted state, and
    the energies of ``ExplicitDynamics`` (N·mm): external work Σ f̄·Δq over the prescribed
    DOFs and internal work Σ f̄·Δq over all DOFs (f̄ the mean of the step's end forces,
    exact for a response linear over the step), elastic energy Σ A l σ²/2k, dissipated =
    internal work − elastic; kinetic energy and damping work are 0 (no inertia).  So
    external − (elastic + dissipated) = −Σ f̄·Δq over the free DOFs: the work of the
    residual forces, a measure of how far the accepted steps are from equilibrium.

    ``material_tangents`` (a law tangent as for ``ExplicitDynamics``; displacement control
    only) adds ``tangents``: {observation: (rows, p)}, the observations' derivatives by direct
    differentiation of each accepted step's equilibrium (``_step_sensitivity``: one sparse
    solve with the consistent tangent per step, the law's partial derivatives by forward-mode
    JAX).  Exact for converged steps; for a step accepted above ``rtol`` (``SteppedRelaxation``
    where struts chatter) it is the derivative of the nearby equilibrium.
    """

    specimen_type: ClassVar[type] = AbstractLatticeSpecimen
    protocol_type: ClassVar[type] = AbstractLatticeProtocol

    steps: eqx.AbstractVar[int]
    rtol: eqx.AbstractVar[float]
    max_iter: eqx.AbstractVar[int]
    max_cuts: eqx.AbstractVar[int]
    load_rtol: eqx.AbstractVar[float]
    material_tangents: eqx.AbstractVar[object]

    def __check_init__(self):
        check_count("steps", self.steps)
        check_count("max_iter", self.max_iter)
        check_count("max_cuts", self.max_cuts, minimum=0)
        for name in ("rtol", "load_rtol"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} = {getattr(self, name)!r} must be > 0")

    @abc.abstractmethod
    def _solve(self, traced, specimen, state, trial, t1, dt, K, solve, free, pdof, p, peak_scale):
        """Equilibrium of the free DOFs with the prescribed ones fixed at ``trial`` (6p,),
        ``solve`` the factorised elastic K of the free DOFs, ``peak_scale`` the largest
        ``_load`` of the steps so far (N): (status "ok"|"nonfinite"|"stalled", q, f,
        (new state, strut stresses) as ``_evaluate`` gives them, iterations, max |free force|,
        max |reaction|)."""

    def _evaluate(self, traced, specimen, state, trial, t1, dt, free, pdof, p):
        """Forces at ``trial`` with the law from ``state`` over dt: (f (6p,) or None where
        non-finite, (new state, strut stresses), max |free force|, max |reaction|, converged
        to ``rtol``).  The stresses stay on the device until an iterate is accepted (its
        elastic energy)."""
        f, new_state, stress, finite = _residual(traced, specimen, state, jnp.asarray(trial.reshape(p, 6)), t1, dt)
        if not bool(finite):
            return None, None, math.nan, math.nan, False
        f = np.asarray(f).ravel()
        r = np.abs(f[free]).max()
        scale = max(np.abs(f[pdof]).max(), 1e-300)
        return f, (new_state, stress), r, scale, r <= self.rtol * scale + 1e-9

    def integrate(self, specimen, material, protocol, *, progress=None) -> dict:
        check_inputs(specimen, material, protocol, self.specimen_type, self.protocol_type)
        state = material.init_state(specimen.struts)
        traced = as_traced(material)
        K = specimen.stiffness_matrix(np.asarray(material.elastic_stiffness(specimen.struts))).tocsc()
        p = specimen.positions.shape[0]
        presc = np.asarray(protocol.prescribed)
        pdof = 6 * presc[:, 0] + presc[:, 1]
        free = np.setdiff1d(np.arange(6 * p), pdof)
        # K is symmetric positive definite: a symmetric fill-reducing ordering without pivoting
        # leaves 30 % fewer nonzeros in L + U than the default COLAMD, and stepped's iterations
        # are mostly this solve (docs/notes/performance-decisions.md)
        solve = spla.splu(
            K[free][:, free], permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options={"SymmetricMode": True}
        ).solve
        v_p = np.asarray(protocol.prescribed_velocity, dtype=float)
        names = list(protocol.observations)
        control = protocol.control
        if protocol.hinge is not None:
            raise ValueError(
                "a hinged platen needs the explicit or quasistatic integrator (its rotation is a free DOF of "
                "the platen's dynamics); load steps hold the driven face's nodes"
            )
        if protocol.jump is not None:
            raise ValueError(
                "a rate jump needs DynamicRelaxation (its drive's time scale switches); load steps have fixed times"
            )
        if control is not None and control[0] not in protocol.observations:
            raise ValueError(f"control observation {control[0]!r} must be one of {names}")
        d_material, d_state, d_rows = self.material_tangents, None, None
        if d_material is not None:
            if control is not None:
                raise ValueError(
                    "derivatives (material_tangents) need displacement control; the protocol is load-controlled"
                )
            d_state = zero_tangents(state, tangent_count(d_material))
            d_rows = {k: [np.zeros(tangent_count(d_material))] for k in names}
        rows = {
            "time_s": [0.0],
            **{k: [0.0] for k in names},
            "iterations": [0],
            "residual_ratio": [0.0],
            **{k: [0.0] for k in ENERGIES},
        }
        q = np.zeros(6 * p)
        k_el = material.elastic_stiffness(specimen.struts)
        f_old, *_ = _residual(traced, specimen, state, jnp.zeros((p, 6)), jnp.asarray(0.0), jnp.asarray(0.0))
        f_old = np.asarray(f_old).ravel()
        w_ext = w_int = 0.0
        t, T = 0.0, float(protocol.duration)
        grid = protocol.times
        grid = np.linspace(0.0, T, self.steps + 1) if grid is None else np.asarray(grid, dtype=float)
        n_steps = grid.size - 1
        bar = Progress(n_steps, type(self).__name__, progress, long=20)
        k_step, j = 0, 1  # accepted steps; index of the next grid time
        peak_scale = 0.0  # the largest load of the accepted steps, N
        u, slope = 0.0, None  # load control: displacement factor of the driven DOFs and dR/du
        observe = lambda name, f, qq: _observe(protocol.observations[name], f.reshape(p, 6), qq.reshape(p, 6))
        measure = None if control is None else (lambda res: observe(control[0], res[2], res[1]))
        if control is not None:  # the first secant slope: the elastic dR/du
            qe = np.zeros(6 * p)
            qe[pdof] = v_p
            qe[free] = -solve(K[free][:, pdof] @ v_p)
            slope = observe(control[0], K @ qe, qe)

        def equilibrium(u1, t1, dt):
            # times as arrays: filter_jit treats Python floats as static (a recompile per step)
            t1, dt = jnp.asarray(t1, dtype=float), jnp.asarray(dt, dtype=float)
            trial = q.copy()
            if control is not None and u != 0.0:
                # under load control the free DOFs scale with the platen (exactly so in a
                # linear viscoelastic lattice): the best first guess for creep steps
                trial[free] *= u1 / u
            trial[pdof] = v_p * u1
            # start from the previous increment's shape (elastic predictor on the free DOFs)
            f, *_ = _residual(traced, specimen, state, jnp.asarray(trial.reshape(p, 6)), t1, dt)
            trial[free] -= solve(np.asarray(f).ravel()[free])
            return self._solve(traced, specimen, state, trial, t1, dt, K, solve, free, pdof, p, peak_scale)

        interrupted = None
        try:
            while j <= n_steps:
                dt = grid[j] - t
                for _cut in range(self.max_cuts + 1):
                    t1 = t + dt
                    if control is None:
                        u1 = self._displacement_factor(t1, protocol)
                        res = equilibrium(u1, t1, dt)
                    else:
                        res, u1, slope1 = self._load_step(
                            lambda v: equilibrium(v, t1, dt), measure, control[1](t1), u, slope
                        )
                    status, trial, f, committed, it, r, scale = res
                    if status == "ok":
                        break
                    dt *= 0.5
                else:
                    if status == "nonfinite":
                        raise NonFiniteStateError(
                            f"non-finite lattice state at t = {t + dt:.6g} s (step {k_step + 1}) "
                            f"after {self.max_cuts} cut-backs",
                            {k: np.asarray(v) for k, v in rows.items()},
                        )
                    what = (
                        ""
                        if control is None
                        else (
                            f" (load control: {control[0]} = {control[1](t + dt):.6g} not reached; beyond the "
                            f"specimen's strength or a creep rupture)"
                        )
                    )
                    raise ConvergenceError(
                        f"quasi-static step {k_step + 1} did not converge at t = {t + dt:.6g} s after {self.max_cuts} "
                        f"cut-backs: residual {r:.3e} N vs reaction {scale:.3e} N{what}",
                        {k: np.asarray(v) for k, v in rows.items()},
                    )
                work = 0.5 * (f_old + f) * (trial - q)
                w_ext, w_int = w_ext + work[pdof].sum(), w_int + work.sum()
                new_state, stress = committed
                if d_material is not None:
                    dq, df, d_state = _step_sensitivity(
                        traced,
                        d_material,
                        specimen,
                        state,
                        d_state,
                        trial,
                        jnp.asarray(t1),
                        jnp.asarray(dt),
                        K,
                        free,
                        p,
                    )
                    for name in names:
                        d_rows[name].append(np.array([observe(name, df[i], dq[i]) for i in range(len(dq))]))
                e_el = float(_stored_energy(specimen, stress, k_el))
                q, state, t, u, f_old = trial, new_state, t1, u1, f
                peak_scale = max(peak_scale, _load(f, pdof))
                if control is not None:
                    slope = slope1
                k_step += 1
                if t >= grid[j] * (1 - 1e-12):
                    t, j = grid[j], j + 1
                    bar.update(1)
                rows["time_s"].append(t)
                rows["iterations"].append(it)
                rows["residual_ratio"].append(r / scale)
                for name, e in zip(ENERGIES, (w_ext, e_el, 0.0, w_int - e_el, 0.0)):
                    rows[name].append(e)
                for name in names:
                    rows[name].append(observe(name, f, q))
                if protocol.stop is not None and protocol.stop(rows):
                    break
        except KeyboardInterrupt as exc:  # stop here and keep every complete row
            interrupted = interruption_reason(exc)
        except IntegrationError as err:  # the derivatives of the rows it carries go with them
            if d_rows is not None and err.partial:
                with_tangents(err.partial, d_rows)
            raise
        finally:
            bar.close()
        out = with_tangents(recorded(rows, interrupted), d_rows)
        out["final_q"] = q.reshape(p, 6)
        out["final_state"] = state
        return out

    def _load_step(self, equilibrium, measure, target, u, slope):
        """Load control: the displacement factor u1 of the driven DOFs whose equilibrium
        gives the controlled observation ``target``, by secant iterations from the last
        step's u and slope dR/du (first step: the elastic slope).  The response
        is affine in u while the lattice is linear over the step, so two equilibria suffice
        there; past the specimen's strength no u reaches the target and the step stalls.
        Returns (equilibrium result, u1, slope)."""
        tol = self.load_rtol * max(abs(target), 1e-300)
        res_a = equilibrium(u)
        if res_a[0] != "ok":
            return res_a, u, slope
        R_a = measure(res_a)
        for _ in range(self.max_iter):
            if abs(R_a - target) <= tol:
                return res_a, u, slope
            if not (np.isfinite(slope) and slope != 0.0):
                break
            u_b = u + (target - R_a) / slope
            res_b = equilibrium(u_b)
            if res_b[0] != "ok":
                return res_b, u_b, slope
            R_b = measure(res_b)
            if u_b != u:
                slope = (R_b - R_a) / (u_b - u)
            u, R_a, res_a = u_b, R_b, res_b
        return ("stalled", *res_a[1:]), u, slope

    @staticmethod
    def _displacement_factor(t, protocol):
        """∫0^t of the prescribed velocity profile (half-cosine ramp over ``ramp``), s."""
        tr = float(protocol.ramp)
        if tr <= 0 or t >= tr:
            return t - 0.5 * tr if tr > 0 else t
        return 0.5 * (t - tr / math.pi * math.sin(math.pi * t / tr))


def _load(f, pdof) -> float:
    """Half the summed |reaction forces| on the prescribed translations (N, moments left
    out): the load carried from the driven to the held end."""
    return 0.5 * float(np.abs(f[pdof[pdof % 6 < 3]]).sum())


def _observe(obs, f, q) -> float:
    """Σ w f over the observation's force entries + Σ w q over its displacement entries."""
    fi, fw, qi, qw = obs
    return (
        float(np.sum(f[fi[:, 0], fi[:, 1]] * fw) + np.sum(q[qi[:, 0], qi[:, 1]] * qw)) if (len(fi) or len(qi)) else 0.0
    )


def _tangent_solve(Kt, rhs, elastic_solve):
    """Kt⁻¹ rhs: GMRES preconditioned by the factorised elastic stiffness, which takes a few
    iterations while Kt stays close to K (creep, little damage) and saves a fresh sparse LU per
    solve; else a direct solve; NaN where Kt is singular beyond repair."""
    n = rhs.size
    M = spla.LinearOperator((n, n), matvec=elastic_solve, dtype=float)
    dx, info = spla.gmres(Kt, rhs, M=M, rtol=1e-10, atol=0.0, restart=40, maxiter=3)
    if info == 0 and np.all(np.isfinite(dx)):
        return dx
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", spla.MatrixRankWarning)
            return spla.spsolve(Kt.tocsc(), rhs)
    except RuntimeError:  # SuperLU: singular beyond repair
        return np.full(n, np.nan)
