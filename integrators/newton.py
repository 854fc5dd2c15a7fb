"""Newton equilibrium at every load step (no inertia)."""

from __future__ import annotations

import math

from .base import check_count
from .load_stepping import LoadStepping
from .tangent import newton_correction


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
    max_load_change: float | None = None
    refine: int = 1
    snapshot_times: tuple = ()

    def __check_init__(self):
        check_count("switch_after", self.switch_after)

    def describe(self) -> dict:
        return {"kind": "quasi-static-newton", **self._settings(), "switch_after": self.switch_after}

    def _solve(self, traced, specimen, state, trial, t1, dt, K, solve, unknowns, p, peak_scale, opening=None):
        r = scale = math.nan
        it = 0
        for it in range(1, self.max_iter + 1):
            f, committed, r1, scale1, converged = self._evaluate(traced, specimen, state, trial, t1, dt, unknowns, p)
            if f is None:
                # a wild iterate, not a state: cut the step (an error after max_cuts)
                return "nonfinite", trial, None, None, it, r, scale
            r, scale = r1, scale1
            if converged:
                return "ok", trial, f, committed, it, r, scale
            if it < self.switch_after:
                trial -= unknowns.expand(solve(unknowns.reduce(f)))
                if opening is not None:
                    opening.project(trial)
            else:
                trial += newton_correction(
                    traced, specimen, state, trial, f, t1, dt, K, solve, unknowns, p, opening=opening
                )
        return "stalled", trial, None, None, it, r, scale
