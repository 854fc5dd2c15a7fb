"""What a calibration writes: the fitted parameter set, the history of every evaluation, the
report (targets, parameters, sensitivities, what the targets do not pin, how well the
derivatives predicted each step) and the figures."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from .evaluation import Evaluation
from .problem import AT_BOUND, Problem

PINNED = 1e-2
"""A direction in log-parameter space whose singular value is below this fraction of the
largest is one the targets do not pin."""


def history_table(problem: Problem, evals) -> pd.DataFrame:
    rows = []
    for n, (kind, ev) in enumerate(evals, 1):
        row = {"evaluation": n, "kind": kind, "objective": float(np.sum(problem.residuals(ev.values) ** 2))}
        row.update({name: float(v) for name, v in zip(problem.free, np.exp(ev.x))})
        row.update({t.label: float(v) for t, v in zip(problem.targets, ev.values)})
        row.update({"wall_s": ev.wall_s, "error": ev.error or ""})
        rows.append(row)
    return pd.DataFrame(rows)


def write_history(problem: Problem, evals, out) -> Path:
    path = Path(out) / "history.csv"
    history_table(problem, evals).to_csv(path, index=False, float_format="%.8g")
    return path


def unpinned(problem: Problem, jac_r: np.ndarray) -> tuple[float, list[str]]:
    """(condition number of the residuals' Jacobian in log-parameters, a description of each
    direction the targets do not pin: its singular value below ``PINNED`` of the largest, or
    fewer targets than parameters)."""
    u, s, vt = np.linalg.svd(jac_r, full_matrices=True)
    p = len(problem.free)
    sv = np.zeros(p)
    sv[: s.size] = s
    cond = float(sv[0] / sv[-1]) if sv[-1] > 0 else float("inf")
    notes = []
    for i in range(p):
        if sv[i] < PINNED * max(sv[0], 1e-300):
            v = vt[i] if i < vt.shape[0] else np.eye(p)[i]
            order = np.argsort(-np.abs(v))
            combo = " ".join(f"{v[j]:+.2f}·log {problem.free[j]}" for j in order if abs(v[j]) >= 0.1)
            notes.append(f"{combo} (singular value {sv[i]:.2e} vs largest {sv[0]:.2e})")
    return cond, notes


def _path_check(problem: Problem, evals) -> list[str]:
    """Rows comparing, for each step from a point with derivatives to the next evaluated
    point, the change the derivatives predicted with the change measured."""
    lines = []
    for i, (kind, a) in enumerate(evals):
        if kind != "jacobian" or a.jacobian is None:
            continue
        later = [b for k, b in evals[i + 1 :] if k == "values" and b.error is None and not np.allclose(b.x, a.x)]
        if not later:
            continue
        b = later[0]
        dx = b.x - a.x
        pred = a.jacobian @ dx
        meas = b.values - a.values
        for t, pr, me in zip(problem.targets, pred, meas):
            ratio = me / pr if pr != 0 else float("nan")
            lines.append(f"| {t.label} | {np.linalg.norm(dx):.3g} | {pr:+.4g} | {me:+.4g} | {ratio:.2f} |")
    return lines


def _sensitivity_rows(problem, ev: Evaluation) -> list[str]:
    rows = []
    sources = ev.sources or ["?"] * len(problem.targets)
    for t, v, g, src in zip(problem.targets, ev.values, ev.jacobian, sources):
        cells = " | ".join(f"{gi:+.4g} ({gi / v:+.3f})" for gi in g)
        rows.append(f"| {t.label} ({t.unit}) | {cells} | {src} |")
    return rows


def seeds_text(problem: Problem) -> str:
    """The lattices of a fit, in words: its seed, or its seeds and that each target is their mean."""
    if len(problem.seeds) == 1:
        return f"seed {problem.seed}"
    return f"seeds {', '.join(map(str, problem.seeds))} (each target their mean)"


def write_report(problem: Problem, best: Evaluation, first: Evaluation, evals, reason, out, *, method, wall_s):
    """``report.md`` in ``out``."""
    free = problem.free
    lines = [
        "# Calibration report",
        "",
        f"Stop: **{reason.rstrip('.')}**. Method: {method}; {len(evals)} evaluations, "
        f"{problem.lattice_runs} runs computed in this session"
        + (" (the rest from the cache)" if problem.lattice_runs < len(evals) else "")
        + f", {wall_s:.0f} s.",
        f"Lattice: particles_scale {problem.particles_scale:g}, {seeds_text(problem)}. "
        f"Start set: `{problem.start.source}`.",
        "",
        "## Targets",
        "",
        "| target | run | goal | tolerance | before | after | after / goal − 1 | met |",
        "|---|---|---|---|---|---|---|---|",
    ]
    se0, se1 = problem.scatter_of(first), problem.scatter_of(best)
    met = problem.met_each(best.values, best.scatter)
    for t, v0, v1, e0, e1, ok in zip(problem.targets, first.values, best.values, se0, se1, met):
        run = t.measured.describe_run(t)
        dev = v1 / t.value - 1.0
        before, after = (f"{v:.4g} ± {e:.2g}" if e > 0 else f"{v:.4g}" for v, e in ((v0, e0), (v1, e1)))
        lines.append(
            f"| {t.label} ({t.unit}) | {run} | {t.value:.4g} | {t.tolerance_text} | {before} | {after} | {100 * dev:+.3g}% | "
            f"{'yes' if ok else '**no**'} |"
        )
    if best.scatter is not None:
        lines += [
            "",
            "Each lattice target is the mean over its seeds, ± its standard error (s/√n); a target within its "
            "tolerance plus one standard error counts as met, and its residual is weighted by "
            "tol/√(tol² + (se/goal)²) with the start's standard error.",
        ]
    lines += [
        "",
        "## Parameters",
        "",
        "| parameter | before | after | lower bound | upper bound |",
        "|---|---|---|---|---|",
    ]
    for n, a, b, lo, hi in zip(free, np.exp(first.x), np.exp(best.x), np.exp(problem.lower), np.exp(problem.upper)):
        lines.append(f"| {n} | {a:.6g} | {b:.6g} | {lo:.4g} | {hi:.4g} |")
    if problem.admissible:
        lines += ["", "Bounds from the law's admissible region on the lattice (docs/calibration.md):", ""]
        lines += [f"- {b.name} {b.side} bound {b.value:.4g}: {b.condition}." for b in problem.admissible]
    jac_evals = [ev for k, ev in evals if k == "jacobian" and ev.jacobian is not None]
    if jac_evals:
        last = min(jac_evals, key=lambda ev: np.linalg.norm(ev.x - best.x))
        head = " | ".join(f"∂/∂log {n}" for n in free)
        lines += [
            "",
            "## Sensitivities",
            "",
            "∂target/∂log p in the target's unit (in brackets: ∂log target/∂log p). The last column "
            "says where each row came from: `jax`, forward mode through the runs (the elastic-branch "
            "targets, and the peak targets of load-stepped runs whose every step to the peak converged); "
            "or a difference over a 5 % step (`secant`, a secant across the strut failures), with the "
            "reason the forward-mode derivative does not hold there (docs/calibration.md).",
            "",
        ]
        for title, ev in (("at the start", jac_evals[0]), ("nearest the result", last)):
            lines += [
                f"{title} (p = {', '.join(f'{v:.4g}' for v in np.exp(ev.x))}):",
                "",
                f"| target | {head} | derivative |",
            ]
            lines += ["|---|" + "---|" * (len(free) + 1)] + _sensitivity_rows(problem, ev) + [""]
        jac_r = problem.residual_scale()[:, None] * last.jacobian
        cond, notes = unpinned(problem, jac_r)
        lines += [f"Condition number of the weighted residuals' Jacobian (log-parameters): {cond:.3g}."]
        lines += (
            ["Directions the targets do not pin:", ""] + [f"- {n}" for n in notes]
            if notes
            else ["The targets pin every free parameter."]
        )
        check = _path_check(problem, evals)
        if check:
            lines += [
                "",
                "## How well the derivatives predicted each step",
                "",
                "For each step from a point with derivatives to the next point evaluated: the change of each "
                "target the derivatives predicted (J Δlog p) and the change measured. A ratio far from 1 marks a "
                "derivative that does not describe the response over the step (strut failures about the peak, "
                "a snap-back).",
                "",
                "| target | ‖Δlog p‖ | predicted | measured | measured / predicted |",
                "|---|---|---|---|---|",
                *check,
            ]
    errors = [(n, ev.error) for n, (_, ev) in enumerate(evals, 1) if ev.error]
    if errors:
        lines += ["", "## Failed evaluations", ""] + [f"- evaluation {n}: {e}" for n, e in errors]
    lines += [
        "",
        "## Files",
        "",
        "- `params.toml`: the complete fitted set (`--params params.toml` in every command);",
        "- `history.csv`: every evaluation (parameters, objective, targets);",
        "- `convergence.png`, `curves.png`: the objective and targets per evaluation; the runs' curves before and after;",
        "- `cache/`: the evaluations, so that the same command resumes.",
    ]
    (Path(out) / "report.md").write_text("\n".join(lines) + "\n")


def write_figures(problem: Problem, first: Evaluation, best: Evaluation, evals, out) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    table = history_table(problem, evals)
    vals = table[table["kind"] == "values"]
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    ax[0].semilogy(vals["evaluation"], vals["objective"].clip(lower=1e-16), "o-")
    ax[0].set(xlabel="evaluation", ylabel="objective Σ w (v/V − 1)²", title="convergence")
    for t in problem.targets:
        line = ax[1].plot(vals["evaluation"], vals[t.label] / t.value, "o-", label=t.label)[0]
        ax[1].axhspan(1 - t.tolerance, 1 + t.tolerance, color=line.get_color(), alpha=0.1)
    ax[1].axhline(1.0, color="k", lw=0.8)
    ax[1].set(xlabel="evaluation", ylabel="target / goal", title="targets")
    ax[1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(Path(out) / "convergence.png", dpi=120)
    plt.close(fig)
    # the problem's runs that either point has a curve of: an entry an earlier version cached
    # may name its runs otherwise (its curves then not drawn), and a failed point has none
    keys = [k for k in problem.runs if k in best.curves or k in first.curves]
    if not keys:
        return ["convergence.png"]
    fig, axes = plt.subplots(1, len(keys), figsize=(4.5 * len(keys), 4), squeeze=False)
    for ax, k in zip(axes[0], keys):
        inputs = problem.runs[k]
        for ev, label, style in ((first, "before", "--"), (best, "after", "-")):
            if k in ev.curves:
                c = ev.curves[k]
                if "compliance" in c:  # a creep run: its compliance curve
                    ax.semilogx(np.asarray(c["time_d"])[1:], np.asarray(c["compliance"])[1:] * 1e6, style, label=label)
                else:
                    ax.plot(np.asarray(c["strain"]) * 1e3, c["stress"], style, label=label)
        if inputs["kind"] == "creep":
            ax.set(
                xlabel="time after loading (days)",
                ylabel="J (1e-6/MPa)",
                title=f"{inputs['law']} strut, loaded at {inputs['age_days']:g} d",
            )
        else:
            ax.set(
                xlabel="|gauge strain| (‰)",
                ylabel="|σ_A| (MPa)",
                title=f"{inputs['specimen']} {inputs['mode']} {inputs['rate']:.3g}/s",
            )
        ax.legend()
    fig.tight_layout()
    fig.savefig(Path(out) / "curves.png", dpi=120)
    plt.close(fig)
    return ["convergence.png", "curves.png"]


def missed(problem: Problem, best: Evaluation, evals, reason: str) -> list[str]:
    """One sentence per target the fit did not meet: its value against the goal and why the
    fit stopped there (a free parameter at a bound, evaluations the law refused, the budget,
    or none of these: the optimiser found no better point)."""
    why = []
    law_bounds = {(b.name, b.side): b for b in problem.admissible}
    for name, x, lo, hi in zip(problem.free, best.x, problem.lower, problem.upper):
        for side, bound in (("lower", lo), ("upper", hi)):
            if abs(x - bound) <= AT_BOUND:
                law = law_bounds.get((name, side))
                why.append(
                    law.sentence()
                    if law is not None
                    else f"{name} at its {side} bound {math.exp(bound):.4g} (the targets file's [bounds])"
                )
    refused = [ev.error for _, ev in evals if ev.error]
    if refused:
        hint = "; set csl.long_strut_margin to admit them" if any("long_strut_margin" in e for e in refused) else ""
        why.append(f"{len(refused)} evaluation(s) refused by the runs, the first: {refused[0][:160]}{hint}")
    if reason.startswith("budget"):
        why.append("the iteration limit (--max-iter)")
    if not why:
        why.append("the optimiser found no better point (the targets may be out of reach of these free parameters)")
    return [
        f"{t.label} = {v:.4g} {t.unit}, goal {t.value:g} ± {t.tolerance_text}: " + "; ".join(why)
        for t, v, ok in zip(problem.targets, best.values, problem.met_each(best.values, best.scatter))
        if not ok
    ]
