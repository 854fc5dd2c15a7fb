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

    Arguments:
        steps: load steps over the protocol's duration (before any cut-back).
        rtol: convergence when max |residual| <= rtol · max |reaction| (+ 1e-9 N).
        max_iter: iterations before a cut-back; max_cuts: halvings allowed per step.
    """

    steps: int = 200
    rtol: float = 1e-6
    max_iter: int = 60
    switch_after: int = 15
    max_cuts: int = 6

    def __check_init__(self):
        check_count("steps", self.steps)
        check_count("max_iter", self.max_iter)
        check_count("switch_after", self.switch_after)
        check_count("max_cuts", self.max_cuts, minimum=0)
        if not self.rtol > 0:
            raise ValueError(f"rtol = {self.rtol!r} must be > 0")

    def describe(self) -> dict:
        return {"kind": "quasi-static-newton", "steps": self.steps, "rtol": self.rtol,
                "max_iter": self.max_iter, "switch_after": self.switch_after, "max_cuts": self.max_cuts}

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
        rows = {"time_s": [0.0], **{k: [0.0] for k in names}, "iterations": [0]}
        q = np.zeros(6 * p)
        t, T = 0.0, float(protocol.duration)
        dt0 = T / self.steps
        show = (self.steps > 20 and sys.stderr.isatty()) if progress is None else progress
        bar = tqdm(total=self.steps, unit="step", disable=not show, leave=False)
        k_step = 0
        try:
            while t < T * (1 - 1e-12):
                dt = min(dt0, T - t)
                for cut in range(self.max_cuts + 1):
                    t1 = t + dt
                    trial = q.copy()
                    trial[pdof] = v_p * self._displacement_factor(t1, protocol)
                    # start from the previous increment's shape (elastic predictor on the free DOFs)
                    f, *_ = _residual(traced, specimen, state, jnp.asarray(trial.reshape(p, 6)), t1, dt)
                    trial[free] -= solve(np.asarray(f).ravel()[free])
                    ok = nonfinite = False
                    r = scale = math.nan
                    for it in range(1, self.max_iter + 1):
                        f, new_state, stress, finite = _residual(traced, specimen, state,
                                                                 jnp.asarray(trial.reshape(p, 6)), t1, dt)
                        if not bool(finite):
                            # a wild iterate, not a state: cut the step (an error after max_cuts)
                            nonfinite = True
                            break
                        f = np.asarray(f).ravel()
                        r = np.abs(f[free]).max()
                        scale = max(np.abs(f[pdof]).max(), 1e-300)
                        if r <= self.rtol * scale + 1e-9:
                            ok = True
                            break
                        if it < self.switch_after:
                            trial[free] -= solve(f[free])
                        else:
                            kt = np.asarray(_strut_tangent(traced, specimen, state, jnp.asarray(trial.reshape(p, 6)),
                                                           t1, dt))
                            # 1e-9 of the elastic K keeps struts at their peak (zero tangent) from making Kt singular
                            Kt = (specimen.stiffness_matrix(kt) + 1e-9 * K).tocsc()[free][:, free]
                            try:
                                with warnings.catch_warnings():
                                    warnings.simplefilter("ignore", spla.MatrixRankWarning)
                                    dx = spla.spsolve(Kt, f[free])
                            except RuntimeError:  # SuperLU: singular beyond repair
                                dx = np.full(free.size, np.nan)
                            # struts at the peak of their boundary have no tangent: a singular
                            # Kt falls back to the elastic (modified Newton) correction
                            trial[free] -= dx if np.all(np.isfinite(dx)) else solve(f[free])
                    if ok:
                        break
                    dt *= 0.5
                else:
                    if nonfinite:
                        raise NonFiniteStateError(f"non-finite lattice state at t = {t + dt:.6g} s (step {k_step + 1}) "
                                                  f"after {self.max_cuts} cut-backs", {k: np.asarray(v) for k, v in rows.items()})
                    raise ConvergenceError(
                        f"quasi-static step {k_step + 1} did not converge at t = {t + dt:.6g} s after {self.max_cuts} "
                        f"cut-backs: residual {r:.3e} N vs reaction {scale:.3e} N", {k: np.asarray(v) for k, v in rows.items()})
                q, state, t = trial, new_state, t1
                k_step += 1
                rows["time_s"].append(t)
                rows["iterations"].append(it)
                fq = f.reshape(p, 6)
                qq = q.reshape(p, 6)
                for name in names:
                    fi, fw, qi, qw = protocol.observations[name]
                    val = float(np.sum(fq[fi[:, 0], fi[:, 1]] * fw) + np.sum(qq[qi[:, 0], qi[:, 1]] * qw)) if (
                        len(fi) or len(qi)) else 0.0
                    rows[name].append(val)
                bar.update(1)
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

    @staticmethod
    def _displacement_factor(t, protocol):
        """∫0^t of the prescribed velocity profile (half-cosine ramp over ``ramp``), s."""
        tr = float(protocol.ramp)
        if tr <= 0 or t >= tr:
            return t - 0.5 * tr if tr > 0 else t
        return 0.5 * (t - tr / math.pi * math.sin(math.pi * t / tr))
