"""Load-stepped relaxation: each load step's equilibrium by dynamic relaxation with the elastic stiffness as mass (no inertia)."""

from __future__ import annotations

from typing import ClassVar

import jax.numpy as jnp
import numpy as np

from .base import check_count
from .equilibrium import load as load_of
from .equilibrium import net_free_force
from .load_stepping import LoadStepping
from .tangent import factorised, newton_correction, strut_tangent


class SteppedRelaxation(LoadStepping):
    """``LoadStepping`` by dynamic relaxation preconditioned with the elastic stiffness:
    within each load step, pseudo-dynamics with the factorised elastic K as its mass
    matrix, unit pseudo-time step and velocity damping, i.e. the heavy-ball iteration
    v ← ``momentum`` · v − K⁻¹ r(q), q ← q + v (modified Newton with momentum; every
    elastic mode then has pseudo-frequency 1, so the iteration needs no stable-step
    estimate and converges in tens of iterations where a lumped-mass relaxation needs
    thousands).  The law is evaluated from the state at the start of the step with the
    step's Δt at every iterate, as Newton evaluates it, so it sees each load step's Δε/Δt
    and never the iteration's own motion.  Where a strut softens, no tangent is needed;
    where localised tension snaps back, the pseudo-dynamics carries the lattice to the
    next equilibrium instead of failing, so the run follows the descending branch.

    Why it exists: ``DynamicRelaxation`` lets the law see the rates of its fictitious
    ringing, which lowers the rate-dependent law's inertia-free peaks by a few per cent
    (docs/integrators.md); Newton sees the step rates but stops at the first snap-back.

    Convergence: max |free-DOF force| <= ``rtol`` · max |reaction| (+ 1e-9 N), Newton's
    test.  With the rate-dependent law a strut whose step Δε is near 0 has a stress
    min(σ_old + E0 Δε, F(|Δε|/Δt) σ_b) whose slope in Δε is unbounded (F of Eq 10 is
    logarithmic in the rate down to c0/l, ~1e-6/s) and negative for small Δε < 0; there the
    iteration chatters and a step may never reach ``rtol``.  Then, after ``max_iter``
    iterations (or ``patience`` iterations without a better iterate, once one is
    acceptable), the best iterate is accepted if the net force on the free DOFs (the
    imbalance of the two ends' reactions) is at most ``accept`` × the load and its largest
    free-DOF force at most ``accept_local`` × the load (the load: half the summed |reaction
    forces|, N, the largest of the run so far, since the chattering struts' forces do not
    fall with the load after the peak); otherwise the step is cut in half.  A chattering
    strut leaves the net force unchanged (its error acts on its two particles, equal and
    opposite); a snap-back in progress does not, so it runs on.  The row's
    ``residual_ratio`` (against the largest reaction, as ``rtol``) says how far an accepted
    step is from convergence.

    With ``stiffen``, a step that stalls so (or whose iterates run wild) is relaxed once more
    from its best iterate (from its start) with
    the preconditioner stiffened where the law's tangent exceeds the elastic one: each strut's
    stiffness max(k_el, |dσ/dε|) (the diagonal of its consistent tangent there), factorised
    afresh.  The rate-dependent law needs it at high rates: a strut on its boundary with a
    small Δε has the tangent c1 σ_b l / (c0 Δt) from F (Eq 10), which exceeds E0 once Δt is
    short (a notched specimen at 0.1 mm/s, docs/integrators.md), and the iteration preconditioned with
    E0 overshoots there without end; a cut-back, shortening Δt, only stiffens it further.

    Arguments:
        steps: load steps over the protocol's duration (before any cut-back).
        rtol: convergence as above (default 1e-5).
        max_iter: iterations per step at most (default 300).
        patience: iterations without a better iterate before an acceptable step stops (60).
        momentum: heavy-ball factor in [0, 1) (default 0.5; 0 is modified Newton).
        accept: largest net free-DOF force (σ_A − σ_R, as a force) accepted for a step that
            stops above ``rtol``, as a fraction of the load (default 0.01).
        accept_local: largest single free-DOF force accepted then, same fraction (0.05).
        max_cuts: halvings allowed per step; load_rtol: as for ``Newton``.
        stiffen: relax a stalled step again with the stiffened preconditioner (default False).
    The defaults were chosen on the tests' bar with the rate-dependent law: momentum 0 … 0.9
    and patience 30 … 300 all peak within 0.3 %, and the defaults match Newton to 1e-4
    where Newton stops (docs/integrators.md).
    """

    kind: ClassVar[str] = "quasi-static-stepped-relaxation"

    steps: int = 200
    rtol: float = 1e-5
    max_iter: int = 300
    patience: int = 60
    momentum: float = 0.5
    accept: float = 0.01
    accept_local: float = 0.05
    max_cuts: int = 4
    load_rtol: float = 1e-5
    material_tangents: object = None
    max_load_change: float | None = None
    refine: int = 1
    snapshot_times: tuple = ()
    newton_iter: int = 0
    stiffen: bool = False

    def __check_init__(self):
        if not (0.0 <= self.momentum < 1.0):
            raise ValueError(f"momentum = {self.momentum!r} must be in [0, 1)")
        for name in ("accept", "accept_local"):
            if not (0.0 < getattr(self, name) < 1.0):
                raise ValueError(f"{name} = {getattr(self, name)!r} must be in (0, 1)")
        check_count("patience", self.patience)
        check_count("newton_iter", self.newton_iter, minimum=0)

    def describe(self) -> dict:
        return {
            "kind": self.kind,
            **self._settings(),
            "patience": self.patience,
            "momentum": self.momentum,
            "accept": self.accept,
            "accept_local": self.accept_local,
            "newton_iter": self.newton_iter,
            "stiffen": self.stiffen,
        }

    def _solve(self, traced, specimen, state, trial, t1, dt, K, solve, unknowns, p, peak_scale, opening=None):
        start = trial.copy()
        res = self._relax(traced, specimen, state, trial, t1, dt, K, solve, unknowns, p, peak_scale, opening)
        if res[0] == "ok" or not self.stiffen:
            return res
        # from the best iterate of a stall, then from the step's start (where the iterates ran
        # wild, or the best of them was: its reaction as far out of scale as its residual)
        its = res[4]
        for q in ([res[1]] if res[0] == "stalled" else []) + [start]:
            stiff = self._stiffened(traced, specimen, state, q, t1, dt, unknowns, p)
            if stiff is None:  # no strut stiffer than elastic there
                continue
            again = self._relax(traced, specimen, state, q.copy(), t1, dt, K, stiff, unknowns, p, peak_scale, opening)
            its += again[4]
            if again[0] == "ok":
                return (*again[:4], its, *again[5:])
        return (*res[:4], its, *res[5:])

    @staticmethod
    def _stiffened(traced, specimen, state, q, t1, dt, unknowns, p):
        """The solve of the unknowns' stiffness with each strut's max(k_el, |diagonal of its
        consistent tangent at ``q``|), or None where no strut is stiffer than elastic."""
        kt = np.asarray(strut_tangent(traced, specimen, state, jnp.asarray(q.reshape(p, 6)), t1, dt))
        k_el = np.asarray(traced.elastic_stiffness(specimen.struts))
        k = np.maximum(k_el, np.abs(np.diagonal(kt, axis1=1, axis2=2)))
        if not np.any(k > k_el):
            return None
        return factorised(unknowns.matrix(specimen.stiffness_matrix(k)))

    def _relax(self, traced, specimen, state, trial, t1, dt, K, solve, unknowns, p, peak_scale, opening=None):
        """The heavy-ball relaxation of one step with the preconditioner ``solve`` (results as
        ``_solve``)."""
        v = np.zeros(unknowns.n)
        best = None  # (misfit, q, f, state, iteration, r, scale)
        polished = False  # the Newton finish tried once on a stall; once more at the end
        it = 0
        for it in range(self.max_iter + 1):
            f, committed, r, scale, converged = self._evaluate(traced, specimen, state, trial, t1, dt, unknowns, p)
            if f is None:
                return "nonfinite", trial, None, None, it, r, scale
            if converged:
                return "ok", trial, f, committed, it, r, scale
            m = self._misfit(f, r, unknowns, peak_scale)
            if best is None or m < best[0]:
                best = (m, trial.copy(), f, committed, it, r, scale)
            elif it - best[4] >= self.patience:
                if not polished:  # a stall: softened struts or chatter; Newton tells which
                    polished = True
                    done, best = self._polish(
                        best, traced, specimen, state, t1, dt, K, solve, unknowns, p, peak_scale, opening
                    )
                    if done:
                        return "ok", *best[1:4], it + best[4], *best[5:]
                if best[0] <= 1.0 and m <= 1.0:
                    # chatter at an acceptable level; a snap-back in progress (its iterates
                    # moving out of balance, m > 1) runs on
                    break
            if it == self.max_iter:
                break  # the next iterate would not be evaluated: no solve for it
            v = self.momentum * v - solve(unknowns.reduce(f))
            trial += unknowns.expand(v)
            if opening is not None:
                opening.project(trial)
        done, best = self._polish(best, traced, specimen, state, t1, dt, K, solve, unknowns, p, peak_scale, opening)
        m, q, f, committed, k, r, scale = best
        return ("ok" if done or m <= 1.0 else "stalled"), q, f, committed, it + k, r, scale

    def _polish(self, best, traced, specimen, state, t1, dt, K, solve, unknowns, p, peak_scale, opening=None):
        """Newton on the consistent tangent from the best iterate, for as long as each iteration
        halves the misfit: the relaxation converges slowly where struts have softened far (their
        tangent ≪ the elastic K it is preconditioned with), while where struts chatter their
        tangent is no better than K, and one iteration says so.  Returns (converged, the best
        iterate, its iteration the Newton iterations it took)."""
        q, f = best[1].copy(), best[2]
        best = (*best[:4], 0, *best[5:])
        for k in range(1, self.newton_iter + 1):
            q += newton_correction(
                traced, specimen, state, q, f, t1, dt, K, solve, unknowns, p, iterative=False, opening=opening
            )
            f, committed, r, scale, converged = self._evaluate(traced, specimen, state, q, t1, dt, unknowns, p)
            if f is None:
                break
            m = self._misfit(f, r, unknowns, peak_scale)
            if converged:
                return True, (m, q, f, committed, k, r, scale)
            m_best = best[0]
            if m < m_best:
                best = (m, q.copy(), f, committed, k, r, scale)
            if m > 0.5 * m_best:
                break
        return False, best

    def _misfit(self, f, r, unknowns, peak_scale) -> float:
        """max(net force on the free DOFs / (accept · load), max |free force| / (accept_local ·
        load)): <= 1 where a step that stops above ``rtol`` may be accepted.  The net force is
        the imbalance of the two ends' reactions (internal forces sum to zero), which a
        chattering strut does not change (its error acts on its two particles, equal and
        opposite) but a snap-back in progress does."""
        load = max(load_of(f, unknowns.pdof), peak_scale, 1e-300)
        net = net_free_force(f, unknowns.free)
        return max(net / (self.accept * load), r / (self.accept_local * load))


class Equilibrium(SteppedRelaxation):
    """``SteppedRelaxation`` with the settings under which every row is an equilibrium
    (``quasistatic`` on the command line): the step control on (``max_load_change`` 1 %, up to
    6 halvings, snap-backs recorded as events), acceptance of a chattering step at a net
    imbalance of 0.1 % and a largest residual of 0.5 % of the largest load, and the Newton
    finish of a stalled step (8 iterations at most), relaxed again with a stiffened preconditioner
    if it still stalls (``stiffen``).  Its settings are fields as
    ``SteppedRelaxation``'s; only their defaults differ (docs/integrators.md)."""

    kind: ClassVar[str] = "quasi-static-equilibrium"

    def progress_label(self) -> str:
        return "quasistatic"  # its name on the command line and in the docs

    accept: float = 1e-3
    accept_local: float = 5e-3
    max_cuts: int = 6
    max_load_change: float | None = 0.01
    newton_iter: int = 8
    stiffen: bool = True
