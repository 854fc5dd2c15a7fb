"""Quasi-static equilibrium of a lattice at every load step (no inertia)."""

from __future__ import annotations

import math
import sys
import warnings

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import scipy.sparse.linalg as spla
from tqdm.auto import tqdm

from .base import Integrator, check_count
from .errors import ConvergenceError, NonFiniteStateError
from .explicit import internal_forces
from .strut import _all_finite, as_traced


@eqx.filter_jit
def _residual(material, specimen, state, q, t, dt):
    f, new_state, strain, stress = internal_forces(specimen, material, state, q, t, dt)
    return f, new_state, stress, _all_finite((f, new_state))


@eqx.filter_jit
def _strut_tangent(material, specimen, state, q, t, dt):
    """(n, 3, 3) consistent tangent dσ/dε of every strut (three forward-mode passes)."""
    strain = specimen.strain(q[:, :3], q[:, 3:])

    def stress_of(e):
        return material.update(state, e, t, dt, specimen.struts)[0]

    cols = [jax.jvp(stress_of, (strain,), (jnp.zeros_like(strain).at[:, k].set(1.0),))[1] for k in range(3)]
    return jnp.stack(cols, axis=2)


class QuasiStatic(Integrator):
    """Displacement-controlled equilibrium at every load step: modified Newton with the
    factorised sparse elastic stiffness (cheap, robust while the lattice is nearly
    elastic); after ``switch_after`` iterations it switches to full Newton on the
    consistent tangent (assembled from the law's forward-mode derivative), which follows
    softening; a step that still fails after ``max_iter`` iterations is cut in half.
    The law sees the physical strain rate: each step's Δt is the real time it spans.

    The specimen must offer ``stiffness_matrix(k)`` (the sparse K of a diagonal strut
    stiffness k (n, 3)); the protocol is the same as for ``ExplicitDynamics`` (masses unused).
    Two optional protocol attributes: ``times`` (the step times, s, from 0, e.g. log-spaced
    for creep; default ``steps`` equal steps over the duration) and ``control = (name,
    target)``: load control — the prescribed DOFs move as ``prescribed_velocity`` × u
    (u an unknown of each step, found by secant iterations) so that the observation
    ``name`` equals ``target(t)`` (see ``cslbench.lattice.loading.sustained``).

    Arguments:
        steps: load steps over the protocol's duration (before any cut-back).
        rtol: convergence when max |residual| <= rtol · max |reaction| (+ 1e-9 N).
        max_iter: iterations before a cut-back; max_cuts: halvings allowed per step.
        load_rtol: load control converged when |observation − target| <= load_rtol·|target|.
    """

    steps: int = 200
    rtol: float = 1e-6
    max_iter: int = 60
    switch_after: int = 15
    max_cuts: int = 6
    load_rtol: float = 1e-5

    def __check_init__(self):
        check_count("steps", self.steps)
        check_count("max_iter", self.max_iter)
        check_count("switch_after", self.switch_after)
        check_count("max_cuts", self.max_cuts, minimum=0)
        for name in ("rtol", "load_rtol"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} = {getattr(self, name)!r} must be > 0")

    def describe(self) -> dict:
        return {"kind": "quasi-static-newton", "steps": self.steps, "rtol": self.rtol,
                "max_iter": self.max_iter, "switch_after": self.switch_after, "max_cuts": self.max_cuts,
                "load_rtol": self.load_rtol}

    def integrate(self, specimen, material, protocol, *, progress=None) -> dict:
        state = material.init_state(specimen.struts)
        traced = as_traced(material)
        K = specimen.stiffness_matrix(np.asarray(material.elastic_stiffness(specimen.struts))).tocsc()
        p = specimen.positions.shape[0]
        presc = np.asarray(protocol.prescribed)
        pdof = 6 * presc[:, 0] + presc[:, 1]
        free = np.setdiff1d(np.arange(6 * p), pdof)
        solve = spla.splu(K[free][:, free]).solve
        v_p = np.asarray(protocol.prescribed_velocity, dtype=float)
        names = list(protocol.observations)
        control = getattr(protocol, "control", None)
        if control is not None and control[0] not in protocol.observations:
            raise ValueError(f"control observation {control[0]!r} must be one of {names}")
        rows = {"time_s": [0.0], **{k: [0.0] for k in names}, "iterations": [0]}
        q = np.zeros(6 * p)
        t, T = 0.0, float(protocol.duration)
        grid = getattr(protocol, "times", None)
        grid = np.linspace(0.0, T, self.steps + 1) if grid is None else np.asarray(grid, dtype=float)
        n_steps = grid.size - 1
        show = (n_steps > 20 and sys.stderr.isatty()) if progress is None else progress
        bar = tqdm(total=n_steps, unit="step", disable=not show, leave=False)
        k_step, j = 0, 1  # accepted steps; index of the next grid time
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
            return self._newton(traced, specimen, state, trial, t1, dt, K, solve, free, pdof, p)

        try:
            while j <= n_steps:
                dt = grid[j] - t
                for cut in range(self.max_cuts + 1):
                    t1 = t + dt
                    if control is None:
                        u1 = self._displacement_factor(t1, protocol)
                        res = equilibrium(u1, t1, dt)
                    else:
                        res, u1, slope1 = self._load_step(lambda v: equilibrium(v, t1, dt), measure,
                                                          control[1](t1), u, slope)
                    status, trial, f, new_state, it, r, scale = res
                    if status == "ok":
                        break
                    dt *= 0.5
                else:
                    if status == "nonfinite":
                        raise NonFiniteStateError(f"non-finite lattice state at t = {t + dt:.6g} s (step {k_step + 1}) "
                                                  f"after {self.max_cuts} cut-backs", {k: np.asarray(v) for k, v in rows.items()})
                    what = "" if control is None else (
                        f" (load control: {control[0]} = {control[1](t + dt):.6g} not reached; beyond the "
                        f"specimen's strength or a creep rupture)")
                    raise ConvergenceError(
                        f"quasi-static step {k_step + 1} did not converge at t = {t + dt:.6g} s after {self.max_cuts} "
                        f"cut-backs: residual {r:.3e} N vs reaction {scale:.3e} N{what}",
                        {k: np.asarray(v) for k, v in rows.items()})
                q, state, t, u = trial, new_state, t1, u1
                if control is not None:
                    slope = slope1
                k_step += 1
                if t >= grid[j] * (1 - 1e-12):
                    t, j = grid[j], j + 1
                    bar.update(1)
                rows["time_s"].append(t)
                rows["iterations"].append(it)
                for name in names:
                    rows[name].append(observe(name, f, q))
                stop = getattr(protocol, "stop", None)
                if stop is not None and stop(rows):
                    break
        except KeyboardInterrupt:
            pass
        finally:
            bar.close()
        out = {k: np.asarray(v) for k, v in rows.items()}
        out["final_q"] = q.reshape(p, 6)
        out["final_state"] = state
        return out

    def _newton(self, traced, specimen, state, trial, t1, dt, K, solve, free, pdof, p):
        """Equilibrium of the free DOFs with the prescribed ones fixed at ``trial``:
        (status "ok"|"nonfinite"|"stalled", q, f, new state, iterations, residual, reaction)."""
        r = scale = math.nan
        it = 0
        for it in range(1, self.max_iter + 1):
            f, new_state, stress, finite = _residual(traced, specimen, state, jnp.asarray(trial.reshape(p, 6)), t1, dt)
            if not bool(finite):
                # a wild iterate, not a state: cut the step (an error after max_cuts)
                return "nonfinite", trial, None, None, it, r, scale
            f = np.asarray(f).ravel()
            r = np.abs(f[free]).max()
            scale = max(np.abs(f[pdof]).max(), 1e-300)
            if r <= self.rtol * scale + 1e-9:
                return "ok", trial, f, new_state, it, r, scale
            if it < self.switch_after:
                trial[free] -= solve(f[free])
            else:
                kt = np.asarray(_strut_tangent(traced, specimen, state, jnp.asarray(trial.reshape(p, 6)), t1, dt))
                # 1e-9 of the elastic K keeps struts at their peak (zero tangent) from making Kt singular
                Kt = (specimen.stiffness_matrix(kt) + 1e-9 * K).tocsr()[free][:, free]
                dx = _tangent_solve(Kt, f[free], solve)
                # struts at the peak of their boundary have no tangent: a singular
                # Kt falls back to the elastic (modified Newton) correction
                trial[free] -= dx if np.all(np.isfinite(dx)) else solve(f[free])
        return "stalled", trial, None, None, it, r, scale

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


def _observe(obs, f, q) -> float:
    """Σ w f over the observation's force entries + Σ w q over its displacement entries."""
    fi, fw, qi, qw = obs
    return float(np.sum(f[fi[:, 0], fi[:, 1]] * fw) + np.sum(q[qi[:, 0], qi[:, 1]] * qw)) if (len(fi) or len(qi)) else 0.0


def _tangent_solve(Kt, rhs, elastic_solve):
    """Kt⁻¹ rhs: GMRES preconditioned by the factorised elastic stiffness (a few
    iterations while Kt stays close to K, e.g. creep or little damage: 0.155 s against
    0.28 s for a fresh sparse LU per solve, measured on a 300-particle prism under creep),
    else a direct solve; NaN where Kt is singular beyond repair."""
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
