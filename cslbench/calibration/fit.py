"""The fit: weighted relative residuals of the targets (``problem.Problem``), bounded least
squares in the logarithms of the free parameters (scipy ``least_squares`` fed the targets'
Jacobian: JAX forward mode where it is the derivative of the response, secants across the strut
failures where it is not, or Broyden's updates), or derivative-free Nelder-Mead."""

from __future__ import annotations

import math

import numpy as np

from integrators.progress import status

from .evaluation import Evaluation
from .problem import Problem

METHODS = ("gradient", "nelder-mead")
JACOBIANS = ("auto", "broyden")
"""How the gradient method gets its Jacobians: ``auto``, at every accepted point, forward-mode JAX
where it holds and secants elsewhere; ``broyden``, secants at the start only (no forward-mode
runs), then at each accepted point Broyden's rank-one update from the step just taken, which
costs no run (for runs so dear that a secant per free parameter per step is out of reach)."""


class TargetsMet(Exception):
    """Raised inside the optimiser's objective when every target is within its tolerance."""


class _Budget(Exception):
    """Raised inside the objective once ``max_iter`` evaluations have been made."""


def _report_line(problem: Problem, ev: Evaluation, n: int, kind: str) -> str:
    parts = [f"{t.label} {v:.4g} (goal {t.value:g})" for t, v in zip(problem.targets, ev.values)]
    obj = float(np.sum(problem.residuals(ev.values) ** 2))
    return f"calibrate: evaluation {n} ({kind}): objective {obj:.3e}; " + ", ".join(parts)


def check_jacobian(jacobian: str, method: str) -> None:
    """``jacobian`` one of ``JACOBIANS``, and other than ``auto`` only for the gradient method
    (Nelder-Mead takes no derivative)."""
    if jacobian not in JACOBIANS:
        raise ValueError(f"jacobian = {jacobian!r} must be one of {list(JACOBIANS)}")
    if jacobian != "auto" and method != "gradient":
        raise ValueError(f"jacobian = {jacobian!r} applies to method = 'gradient' only, not {method!r}")


def broyden_update(jac, dx, dv) -> np.ndarray:
    """Broyden's rank-one update of the Jacobian ``jac`` (m, p) after the step ``dx`` (p,) moved
    the values by ``dv`` (m,): the nearest matrix, in the Frobenius norm, that maps ``dx`` onto
    ``dv`` (the secant equation J dx = dv); every direction orthogonal to ``dx`` keeps ``jac``'s
    derivative.  Rows update independently, so a row measured otherwise can be left out."""
    jac, dx, dv = (np.asarray(a, float) for a in (jac, dx, dv))
    nn = float(dx @ dx)
    if not nn > 0.0:
        return jac.copy()
    return jac + np.outer(dv - jac @ dx, dx) / nn


def fit(problem: Problem, *, method: str = "gradient", max_iter: int = 20, history=None, jacobian: str = "auto"):
    """Fit ``problem``; returns (best Evaluation, evaluations [(kind, Evaluation)], stop reason).

    ``max_iter`` bounds the evaluations of the targets (each one lattice run per target's run;
    with derivatives, one more per run).  ``jacobian`` (``JACOBIANS``, gradient method only):
    ``"auto"`` or ``"broyden"``.  The stop reason is ``"targets met"`` (each within its
    tolerance), ``"budget"`` (``max_iter`` evaluations), the optimiser's own convergence
    message, or ``"interrupted"``; where the fit ends otherwise with every target within its
    tolerance plus its seeds' standard error, it starts "targets met within their standard
    errors".  ``history(evaluations)`` is called after every evaluation."""
    import scipy.optimize as so

    if method not in METHODS:
        raise ValueError(f"method = {method!r} must be one of {list(METHODS)}")
    check_jacobian(jacobian, method)
    if isinstance(max_iter, bool) or not isinstance(max_iter, int) or max_iter < 1:
        raise ValueError(f"max_iter = {max_iter!r} must be an integer >= 1")
    evals: list[tuple[str, Evaluation]] = []

    def record(kind, ev):
        evals.append((kind, ev))
        status(_report_line(problem, ev, len(evals), kind))
        if history is not None:
            history(evals)

    def values_at(x):
        if sum(k == "values" for k, _ in evals) >= max_iter:
            raise _Budget
        ev = problem.evaluate(x)
        problem.hold_scatter(ev)
        record("values", ev)
        # the fit goes on while a target is outside its own tolerance; within it plus a seed
        # ensemble's standard error counts as met only where the fit ends (below)
        if ev.error is None and problem.met(ev.values):
            raise TargetsMet
        return problem.residuals(ev.values)

    held: list[Evaluation] = []  # broyden: the Jacobian held from the last accepted point

    def jacobian_at(x):
        if sum(k == "values" for k, _ in evals) >= max_iter:
            raise _Budget  # no values evaluation may follow: a derivative here would be spent for nothing
        if jacobian == "broyden" and held and held[-1].jacobian is not None:
            ev = problem.evaluate(x)  # an accepted point: its values are cached
            if ev.error is None:
                last = held[-1]
                jac = broyden_update(last.jacobian, np.asarray(x) - last.x, ev.values - last.values)
                n = sum(k == "jacobian" for k, _ in evals)
                why = f"broyden: the secants of the start, updated by {n} step(s)"
                ev = Evaluation(ev.x, ev.values, jac, ev.curves, sources=[why] * len(ev.values), scatter=ev.scatter)
        else:
            ev = problem.evaluate(x, jacobian=True, forward=jacobian != "broyden")
        held.append(ev)
        record("jacobian", ev)
        if ev.jacobian is None:
            at = ", ".join(f"{n} = {v:.6g}" for n, v in zip(problem.free, np.exp(x)))
            # where the values' own runs failed at x, those are what failed, not their derivatives
            values_failed = any(k == "values" and e.error and np.array_equal(e.x, x) for k, e in evals)
            what = "runs" if jacobian == "broyden" or values_failed else "derivative runs"
            raise ValueError(f"the {what} failed at {at}: {ev.error}")
        return problem.residual_scale()[:, None] * ev.jacobian  # the residuals' own weighting

    reason = None
    try:
        if method == "gradient":
            sol = so.least_squares(
                values_at,
                problem.x0,
                jac=jacobian_at,
                bounds=(problem.lower, problem.upper),
                method="trf",
                x_scale=1.0,
                xtol=1e-4,
                ftol=1e-8,
                gtol=1e-10,
                max_nfev=10 * max_iter,
            )
        else:
            sol = so.minimize(
                lambda x: float(np.sum(values_at(x) ** 2)),
                problem.x0,
                method="Nelder-Mead",
                bounds=list(zip(problem.lower, problem.upper)),
                options={"maxfev": 10 * max_iter, "xatol": 1e-4, "fatol": 1e-10, "initial_simplex": _simplex(problem)},
            )
        # every evaluation that met the targets raised TargetsMet: the optimiser stopped short
        reason = f"optimiser stopped short of the targets: {sol.message}"
    except TargetsMet:
        reason = "targets met"
    except _Budget:
        reason = f"budget: {max_iter} evaluations (--max-iter)"
    except KeyboardInterrupt as exc:
        kept = "not, but the runs it finished on the Dask workers are" if problem.swept else "not"
        reason = (
            f"interrupted ({str(exc) or 'SIGINT'}): the finished evaluations are cached, the one under way is {kept}"
        )
        if not any(k == "values" and ev.error is None for k, ev in evals):
            raise  # nothing to report: the command says so and exits as interrupted
    vals = [ev for k, ev in evals if k == "values" and ev.error is None]
    if not vals:
        raise RuntimeError("no evaluation of the targets succeeded: " + (evals[-1][1].error if evals else "none ran"))
    best = min(vals, key=lambda ev: float(np.sum(problem.residuals(ev.values) ** 2)))
    if reason != "targets met" and not reason.startswith("interrupted") and problem.met(best.values, best.scatter):
        reason = f"targets met within their standard errors over the seeds (the fit stopped: {reason})"
    return best, evals, reason


def _simplex(problem: Problem) -> np.ndarray:
    """Nelder-Mead's first simplex: the start and, per parameter, a step of log(1.2) (20 %)
    towards the middle of its bounds."""
    p = problem.x0.size
    pts = [problem.x0]
    for i in range(p):
        x = problem.x0.copy()
        toward = 1.0 if problem.upper[i] - x[i] >= x[i] - problem.lower[i] else -1.0
        x[i] += toward * math.log(1.2)
        pts.append(x)
    return np.array(pts)
