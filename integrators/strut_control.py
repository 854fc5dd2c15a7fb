"""Strain-, stress- and mixed-controlled stepping of a single strut."""

from __future__ import annotations

import dataclasses
import math
from typing import ClassVar

import equinox as eqx
import jax
import jax.numpy as jnp
import jax.tree_util as jtu
import numpy as np

from materials.free import as_traced as as_traced

from .base import check_count
from .errors import ConvergenceError, NonFiniteStateError
from .interfaces import AbstractSpecimen, AbstractStrutProtocol
from .loop import AbstractStepper, Start, Step
from .rows import Rows


def tree_select(pred, on_true, on_false):
    """Leafwise ``where(pred, a, b)`` over two pytrees of the same structure."""
    return jtu.tree_map(lambda a, b: jnp.where(pred, a, b), on_true, on_false)


def _all_finite(tree):
    leaves = [jnp.all(jnp.isfinite(x)) for x in jtu.tree_leaves(tree) if jnp.issubdtype(x.dtype, jnp.floating)]
    return jnp.all(jnp.stack(leaves)) if leaves else jnp.array(True)


@eqx.filter_jit
def _run_chunk(settings, stress_mask, material, struts, carry, inputs):
    """One ``lax.scan`` over a fixed-length chunk of steps (static shapes: one compile
    per law, control mask and chunk length)."""
    rtol, atol, max_iter = settings
    sidx = np.flatnonzero(stress_mask)
    eidx = np.flatnonzero(~np.asarray(stress_mask))
    k_el = material.elastic_stiffness(struts)[0]

    def stress_of(x, state, t, dt):
        stress, new_state = material.update(state, x[None, :], t, dt, struts)
        return stress[0], new_state

    def step(carry, inp):
        state, x_prev, s_prev = carry
        t, dt, target, active = inp
        x0 = x_prev.at[eidx].set(target[eidx])
        it = jnp.array(0)
        rnorm = jnp.array(0.0)
        tol = jnp.array(0.0)
        if sidx.size:
            # Elastic predictor for the stress-controlled components, then Newton.
            x0 = x0.at[sidx].add((target[sidx] - s_prev[sidx]) / k_el[sidx])
            tol = atol + rtol * jnp.max(jnp.abs(target[sidx]))

            def resid(xs):
                r = stress_of(x0.at[sidx].set(xs), state, t, dt)[0][sidx] - target[sidx]
                return r, r

            def body(c):
                xs, r, it = c
                jac, r = jax.jacfwd(resid, has_aux=True)(xs)
                diag = jnp.diag(k_el[sidx])
                # A zero or non-finite tangent (fully damaged, or at a kink) would stall
                # Newton: fall back to the elastic stiffness, a secant-like iteration.
                ok = jnp.all(jnp.isfinite(jac)) & (jnp.abs(jnp.linalg.det(jac)) > 1e-12 * jnp.abs(jnp.linalg.det(diag)))
                jac = jnp.where(ok, jac, diag)
                xs = xs - jnp.linalg.solve(jac, r)
                return xs, resid(xs)[0], it + 1

            def cond(c):
                return (jnp.max(jnp.abs(c[1])) > tol) & (c[2] < max_iter)

            xs0 = x0[sidx]
            xs, r, it = jax.lax.while_loop(cond, body, (xs0, resid(xs0)[0], it))
            x0 = x0.at[sidx].set(xs)
            rnorm = jnp.max(jnp.abs(r))
        stress, new_state = stress_of(x0, state, t, dt)
        ok = (rnorm <= tol) | (sidx.size == 0)
        finite = _all_finite((stress, new_state))
        new = tree_select(active, (new_state, x0, stress), carry)
        return new, (x0, stress, it, rnorm, ok, finite)

    return jax.lax.scan(step, carry, inputs)


class _StrutSetup(eqx.Module):
    """What a strut run holds fixed: the control mask, the law, the strut, the step times and
    targets padded to whole chunks (``active`` False on the padding)."""

    mask: tuple
    traced: object
    struts: object
    times: np.ndarray
    t_end: np.ndarray
    dt: np.ndarray
    target: np.ndarray
    active: np.ndarray
    n: int
    n_chunks: int


class StrutState(eqx.Module):
    """A strut run after its last chunk: the scan's carry (law state, strain, stress), the
    chunks and steps done."""

    run: _StrutSetup
    carry: tuple
    chunk: int = 0
    done: int = 0


class StrutControl(AbstractStepper):
    """Steps one strut through a ``Protocol``; each of (N, M, L) is strain- or
    stress-controlled.  Stress-controlled components are found by Newton on the
    law's own tangent (``jax.jacfwd``), starting from an elastic predictor, with the
    elastic stiffness as fallback when the tangent is singular.

    Arguments:
        rtol, atol: Newton tolerance on the controlled stresses,
            |σ - σ_target| <= atol + rtol·|σ_target| (atol in MPa).
        max_iter: Newton iterations per step before ``ConvergenceError``.
        chunk: steps per compiled ``lax.scan`` chunk (between progress updates and
            non-finite checks).
        refine: K splits every protocol step into K equal substeps (times and targets
            interpolated linearly); the rows stay those of the protocol's times (default 1).
    """

    specimen_type: ClassVar[type] = AbstractSpecimen
    protocol_type: ClassVar[type] = AbstractStrutProtocol
    block_rows: ClassVar[bool] = True  # a chunk's rows at a time

    rtol: float = 1e-10
    atol: float = 1e-9
    max_iter: int = 50
    chunk: int = 1024
    refine: int = 1

    def __check_init__(self):
        check_count("refine", self.refine)
        for name in ("rtol", "atol"):
            if not getattr(self, name) >= 0:
                raise ValueError(f"{name} = {getattr(self, name)!r} must be >= 0")
        check_count("max_iter", self.max_iter)
        check_count("chunk", self.chunk)

    def describe(self) -> dict:
        return {
            "kind": "strut-control",
            "rtol": self.rtol,
            "atol_MPa": self.atol,
            "max_iter": self.max_iter,
            "chunk": self.chunk,
            "refine": self.refine,
        }

    def init(self, specimen, material, protocol) -> Start:
        struts = specimen.struts
        if struts.n != 1:
            raise ValueError(f"StrutControl drives one strut; the specimen has {struts.n}")
        state = material.init_state(struts)  # geometry checks raise here, before tracing
        material.check_times(protocol.time)
        times = np.asarray(protocol.time, dtype=float)
        values = np.asarray(protocol.value, dtype=float)
        K = self.refine
        if K > 1:  # K substeps per protocol step, every K-th row kept (``finish``)
            at = np.arange((len(times) - 1) * K + 1) / K
            grid = np.arange(len(times))
            values = np.stack([np.interp(at, grid, values[:, c]) for c in range(values.shape[1])], axis=1)
            times = np.interp(at, grid, times)
        n = len(times) - 1
        n_chunks = max(1, math.ceil(n / self.chunk))
        pad = n_chunks * self.chunk - n
        run = _StrutSetup(
            mask=tuple(bool(b) for b in protocol.stress_controlled),
            traced=as_traced(material),
            struts=struts,
            times=times,
            t_end=np.concatenate([times[1:], np.full(pad, times[-1])]),
            dt=np.concatenate([np.diff(times), np.zeros(pad)]),
            target=np.concatenate([values[1:], np.repeat(values[-1:], pad, axis=0)]),
            active=np.concatenate([np.ones(n, bool), np.zeros(pad, bool)]),
            n=n,
            n_chunks=n_chunks,
        )
        first = {
            "time_s": times[:1],
            "strain": np.zeros((1, 3)),
            "stress": np.zeros((1, 3)),
            "newton_iterations": np.zeros(1, int),
            "residual_MPa": np.zeros(1),
        }
        start = StrutState(run=run, carry=(state, jnp.zeros(3), jnp.zeros(3)))
        return Start(start, first, None, total=n, long=4 * self.chunk)

    def done(self, state) -> bool:
        return state.chunk >= state.run.n_chunks

    def step(self, state):
        """One chunk of steps: its rows up to the first that failed, and the failure."""
        run, c = state.run, state.chunk
        sl = slice(c * self.chunk, (c + 1) * self.chunk)
        inputs = tuple(jnp.asarray(a[sl]) for a in (run.t_end, run.dt, run.target, run.active))
        settings = (self.rtol, self.atol, self.max_iter)
        carry, out = _run_chunk(settings, run.mask, run.traced, run.struts, state.carry, inputs)
        x, s, it, rn, ok, finite = (np.asarray(o) for o in out)
        m = int(run.active[sl].sum())
        bad_finite, bad_conv = ~finite[:m], ~ok[:m]
        first_bad = min([int(np.argmax(b)) for b in (bad_finite, bad_conv) if b.any()], default=m)
        done = state.done
        row = {
            "time_s": run.times[done + 1 : done + 1 + first_bad],
            "strain": x[:first_bad],
            "stress": s[:first_bad],
            "newton_iterations": it[:first_bad],
            "residual_MPa": rn[:first_bad],
        }
        error = None
        if first_bad < m:
            k = done + first_bad + 1
            where = f"step {k} of {run.n} (t = {run.t_end[k - 1]:.6g} s, target {run.target[k - 1].tolist()})"
            if bad_finite[first_bad]:
                error = NonFiniteStateError(
                    f"non-finite stress or state at {where}; strain {x[first_bad].tolist()}, "
                    f"stress {s[first_bad].tolist()}"
                )
            else:
                error = ConvergenceError(
                    f"mixed control did not converge at {where}: residual {rn[first_bad]:.3e} MPa "
                    f"after {int(it[first_bad])} Newton iterations (the controlled stress may exceed "
                    "the strength, or the step may be too large)"
                )
        new = dataclasses.replace(state, carry=carry, chunk=c + 1, done=done + m)
        return new, Step(row, progress=m, error=error)

    def finish(self, state, rows: Rows) -> Rows:
        """The rows of the protocol's times (every ``refine``-th substep)."""
        return dataclasses.replace(rows, columns={k: v[:: self.refine] for k, v in rows.columns.items()})
