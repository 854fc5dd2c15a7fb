"""Newton equilibrium at every load step (no inertia)."""

from __future__ import annotations

import math

import jax.numpy as jnp
import numpy as np

from .base import check_count
from .load_stepping import LoadStepping, _strut_tangent, _tangent_solve


class Newton(LoadStepping):
    """``LoadStepping`` by Newton: modified Newton with the factorised sparse elastic
    stiffness (cheap, robust while the lattice is nearly elastic); after ``switch_after``
    iterations full Newton on the consistent tangent (assembled from the law's
    forward-mode derivative), which follows softening; a step that still fails after
    ``max_iter`` iterations is cut in half.  Exact equilibrium, but where localised
    tension snaps back no nearby equilibrium exists and it stops (``ConvergenceError``).

    Arguments:
        steps: load steps over the protocol's duration (before any cut-back).
        rtol: convergence when max |residual| <= rtol · max |reaction| (+ 1e-9 N).
        max_iter: iterations before a cut-back; max_cuts: halvings allowed per step.
        switch_after: modified-Newton iterations before the consistent tangent.
        load_rtol: load control converged when |observation − target| <= load_rtol·|target|.
    """

    steps: int = 200
    rtol: float = 1e-6
    max_iter: int = 60
    switch_after: int = 15
    max_cuts: int = 6
    load_rtol: float = 1e-5
    material_tangents: object = None

    def __check_init__(self):
        check_count("switch_after", self.switch_after)

    def describe(self) -> dict:
        return {
            "kind": "quasi-static-newton",
            "steps": self.steps,
            "rtol": self.rtol,
            "max_iter": self.max_iter,
            "switch_after": self.switch_after,
            "max_cuts": self.max_cuts,
            "load_rtol": self.load_rtol,
        }

    def _solve(self, traced, specimen, state, trial, t1, dt, K, solve, free, pdof, p, peak_scale):
        r = scale = math.nan
        it = 0
        for it in range(1, self.max_iter + 1):
            f, committed, r1, scale1, converged = self._evaluate(traced, specimen, state, trial, t1, dt, free, pdof, p)
            if f is None:
                # a wild iterate, not a state: cut the step (an error after max_cuts)
                return "nonfinite", trial, None, None, it, r, scale
            r, scale = r1, scale1
            if converged:
                return "ok", trial, f, committed, it, r, scale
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
