"""Single-strut law comparisons: many (law, protocol) cases into one tidy table and figure.

The main job (``cslbench demo``) is ``demo()``: the elastic, rate-independent CSL and
rate-dependent CSL laws (at the three Dilger strain rates) in pure tension, pure
shear, tension-shear and compression.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

import materials
from integrators import StrutControl
from integrators.base import interruption_reason

from .. import protocols
from ..driver import run, versions
from ..io.results import write_json
from ..specimens import SingleStrut

DILGER_RATES = (3.3e-5, 3.3e-3, 0.2)
"""Nominal strain rates of Dilger's prism tests (1/s), paper §6."""
DEMO_DIRECTIONS = ("tension", "shear", "tension-shear", "compression")


@dataclass(frozen=True)
class Case:
    """One run of a comparison: a label, a law, a direction name and a protocol."""

    law_name: str
    material: materials.AbstractMaterial
    direction: str
    rate_per_s: float
    protocol: protocols.StrutProtocol

    @property
    def label(self) -> str:
        if self.law_name == "csl-rate":
            return f"csl-rate {self.rate_per_s:g}/s"
        return self.law_name


def summarize(df: pd.DataFrame) -> dict:
    """Peak effective stress (MPa), effective strain at peak (-), and the work per unit
    volume W = ∫σ·dε (MPa = N·mm/mm³) of one run, trapezoidal over its rows."""
    k = int(np.argmax(df["effective_stress_MPa"].to_numpy()))
    strain = df[["strain_N", "strain_M", "strain_L"]].to_numpy()
    stress = df[["stress_N_MPa", "stress_M_MPa", "stress_L_MPa"]].to_numpy()
    work = float(np.sum(0.5 * (stress[1:] + stress[:-1]) * np.diff(strain, axis=0)))
    return {
        "peak_effective_stress_MPa": float(df["effective_stress_MPa"].iloc[k]),
        "effective_strain_at_peak": float(df["effective_strain"].iloc[k]),
        "work_density_MPa": work,
        "final_effective_stress_MPa": float(df["effective_stress_MPa"].iloc[-1]),
    }


def run_cases(cases, specimen, integrator=None, *, progress=None):
    """Run every case; returns (tidy curves, one summary row per finished case, per-run
    metadata).  An interrupted case ends the list there (its rows are in the curves, its
    metadata says ``"interrupted": true``, and it has no summary row); an
    interrupt between the integrator's steps (its compile, the summary of a finished case)
    keeps the cases finished so far, and the cut case's metadata (no rows) says so.
    Interrupted before any case finished, the interrupt goes on (``KeyboardInterrupt``)."""
    integrator = integrator or StrutControl()
    frames, rows, metas = [], [], []
    for case in cases:
        keys = {"law": case.law_name, "label": case.label, "direction": case.direction, "rate_per_s": case.rate_per_s}
        try:
            res = run(specimen, case.material, integrator, case.protocol, progress=progress, law_name=case.law_name)
        except KeyboardInterrupt as exc:
            if not metas:
                raise
            metas.append({**keys, "rows": 0, "interrupted": True, "interrupted_reason": interruption_reason(exc)})
            break
        frames.append(res.data.assign(**keys))
        metas.append({**keys, **res.meta})
        if res.meta["interrupted"]:  # its rows so far are kept; a curve cut short has no peak to report
            break
        rows.append({**keys, **summarize(res.data)})
    curves = pd.concat(frames, ignore_index=True)
    lead = ["law", "label", "direction", "rate_per_s"]
    curves = curves[lead + [c for c in curves.columns if c not in lead]]
    return curves, pd.DataFrame(rows), metas


def runs_meta(metas) -> dict:
    """A comparison's ``meta.json`` entries of its runs: each run's metadata, and whether (and
    why) one was interrupted."""
    interrupted = next((m["interrupted_reason"] for m in metas if m["interrupted"]), None)
    return {"runs": metas, "interrupted": bool(interrupted), "interrupted_reason": interrupted}


def run_compare_test(test, out, *, figure: bool = True):
    """Run the comparison ``test`` (``spec.CompareTest``) and write into ``out``
    ``results.csv`` (every curve, long format, column law), ``summary.csv``, ``meta.json``,
    ``spec.toml`` and (``figure``) ``comparison.png``.  Returns (summary, the names written,
    the interruption's reason or None)."""
    from integrators import StrutControl

    from .. import registry
    from ..io.output import staged
    from ..spec.build import direction_of
    from .strut import warn_coarse_step

    ps = test.parameters
    pr = protocols.monotonic(
        direction_of(test.direction),
        test.rate,
        max_strain=test.max_strain,
        alpha=ps.csl.alpha,
        strain_step=test.strain_step,
    )
    cases = [
        Case(n, registry.build_law(n, ps, pr, option="--laws entry", solver=test.solver), test.direction, test.rate, pr)
        for n in test.laws
    ]
    specimen = SingleStrut(test.strut_length, *test.diameters)
    warn_coarse_step(test.strain_step, ps, cases[0].material, specimen)
    curves, summary, metas = run_cases(cases, specimen, StrutControl(refine=test.refine))
    meta = {"command": "compare", "laws": list(test.laws), "parameters": ps.to_dict(), **runs_meta(metas)}
    interrupted = meta["interrupted_reason"]
    with staged(out) as d:
        write_comparison(d, curves, summary, meta)
        (d / "spec.toml").write_text(test.toml())
        if figure:
            comparison_figure(curves, summary, ps.csl, float(specimen.struts.l[0]), d / "comparison.png")
        written = sorted(p.name for p in d.iterdir())
    return summary, written, interrupted


def demo_cases(
    parameter_set=None,
    *,
    rates=DILGER_RATES,
    directions=DEMO_DIRECTIONS,
    max_strain=protocols.DEFAULT_MAX_STRAIN,
    strain_step=protocols.DEFAULT_STRAIN_STEP,
):
    """The main job's cases: elastic and CSL at the slowest rate, rate-CSL at each rate."""
    ps = parameter_set or materials.load_parameters()
    laws = [("elastic", materials.Elastic(ps.csl), min(rates)), ("csl", materials.CSL(ps.csl), min(rates))]
    laws += [("csl-rate", materials.RateCSL(ps.csl), r) for r in rates]
    cases = []
    for d in directions:
        for name, law, rate in laws:
            pr = protocols.monotonic(d, rate, max_strain=max_strain, alpha=ps.csl.alpha, strain_step=strain_step)
            cases.append(Case(name, law, d, rate, pr))
    return cases


def comparison_figure(
    curves: pd.DataFrame, summary: pd.DataFrame, params: materials.CSLParameters, strut_length: float, path=None
):
    """Top row: effective stress vs effective strain per direction.  Bottom row: the
    stress paths in the (σ_N, σ_T) plane over the strength domain σ0(ω); and the
    strut-level dynamic increase (peak of csl-rate / peak of csl) per direction against
    the rate factor F(ε̇) of Eq 10, which it should follow."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    directions = list(dict.fromkeys(curves["direction"]))
    labels = list(dict.fromkeys(curves["label"]))
    colors = dict(zip(labels, plt.rcParams["axes.prop_cycle"].by_key()["color"] * 4))
    ncol = max(len(directions), 2)
    fig = plt.figure(figsize=(4 * ncol, 7.4), constrained_layout=True)
    grid = fig.add_gridspec(2, ncol)
    for j, d in enumerate(directions):
        top = fig.add_subplot(grid[0, j])
        for lab in labels:
            sub = curves[(curves["direction"] == d) & (curves["label"] == lab)]
            top.plot(sub["effective_strain"] * 1e3, sub["effective_stress_MPa"], color=colors[lab], label=lab)
        # The elastic law has no strength: scale the axes to the inelastic laws.
        inelastic = curves[(curves["direction"] == d) & (curves["label"] != "elastic")]
        inelastic = inelastic if not inelastic.empty else curves[curves["direction"] == d]
        top.set_ylim(0, 1.3 * float(inelastic["effective_stress_MPa"].max()))
        top.set_title(d)
        top.set_xlabel("effective strain ε (‰)")
        top.set_ylabel("effective stress σ (MPa)")
        top.grid(alpha=0.3)
        if j == 0:
            top.legend(fontsize=8)

    dom = fig.add_subplot(grid[1, : ncol // 2])
    omega = np.linspace(-np.pi / 2, np.pi / 2, 721)
    s0 = np.asarray(materials.strength_limit(omega, params))
    dom.plot(
        s0 * np.sin(omega), np.sqrt(params.alpha) * s0 * np.cos(omega), color="0.5", ls="--", label="σ0(ω) (F = 1)"
    )
    for lab in labels:
        if lab == "elastic":
            continue
        sub = curves[curves["label"] == lab]
        for d in directions:
            run_ = sub[sub["direction"] == d]
            dom.plot(
                run_["stress_N_MPa"], run_["stress_T_MPa"], color=colors[lab], label=lab if d == directions[0] else None
            )
    dom.set_xlabel("σ_N (MPa)")
    dom.set_ylabel("σ_T = √(σ_M² + σ_L²) (MPa)")
    dom.set_title("stress paths and strength domain")
    dom.set_aspect("equal", adjustable="datalim")
    dom.grid(alpha=0.3)
    dom.legend(fontsize=8)

    dif = fig.add_subplot(grid[1, ncol // 2 :])
    rates = np.logspace(-7, 1, 200)
    dif.semilogx(
        rates,
        np.asarray(materials.rate_factor(rates, strut_length, params.c0, params.c1)),
        color="0.3",
        label=f"F(ε̇), Eq 10, l = {strut_length:g} mm",
    )
    ref = summary[summary["law"] == "csl"].set_index("direction")["peak_effective_stress_MPa"]
    rate_runs = summary[summary["law"] == "csl-rate"]
    markers = dict(zip(directions, "osD^v"))
    for d in directions:
        sub = rate_runs[rate_runs["direction"] == d]
        if d in ref and not sub.empty:
            dif.semilogx(
                sub["rate_per_s"],
                sub["peak_effective_stress_MPa"] / ref[d],
                markers[d],
                mfc="none",
                ms=9,
                label=f"{d}: peak / csl peak",
            )
    dif.set_xlabel("effective strain rate ε̇ (1/s)")
    dif.set_ylabel("strut-level strength increase (-)")
    dif.set_title("rate effect at strut level")
    dif.grid(alpha=0.3, which="both")
    dif.legend(fontsize=8)
    note = " (the elastic line leaves the top panels)" if "elastic" in labels else ""
    fig.suptitle(f"Single-strut law comparison, paper parameters{note}")
    if path is not None:
        fig.savefig(path, dpi=120)
        plt.close(fig)
    return fig


def write_comparison(out, curves: pd.DataFrame, summary: pd.DataFrame, meta: dict) -> dict:
    """Write ``results.csv`` (every curve, long format), ``summary.csv`` and ``meta.json``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = {"results": out / "results.csv", "summary": out / "summary.csv", "meta": out / "meta.json"}
    curves.to_csv(paths["results"], index=False)  # every float as its round-trip text (io.results)
    summary.to_csv(paths["summary"], index=False, float_format="%.6g")
    write_json(paths["meta"], meta)
    return paths


def demo(
    out="demo_out", *, parameter_set=None, figure=True, progress=None, refine=1, overwrite=False, **case_options
) -> dict:
    """The main job: run ``demo_cases`` (``StrutControl(refine=refine)``), write ``results.csv`` (every curve, tidy),
    ``summary.csv`` (one row per case), ``meta.json`` and ``comparison.png`` into ``out``.

    ``out`` is checked before the runs as ``Result.save`` checks its folder: one that holds
    anything is refused (``ValueError``) unless ``overwrite``.  Returns the paths written and
    the summary DataFrame.
    """
    from ..io.output import claim, staged

    start = time.perf_counter()
    out = claim(out, overwrite=overwrite, option="out")
    ps = parameter_set or materials.load_parameters()
    cases = demo_cases(ps, **case_options)
    specimen = SingleStrut()
    curves, summary, metas = run_cases(cases, specimen, StrutControl(refine=refine), progress=progress)
    meta = {
        "job": "single-strut law comparison",
        "parameters": ps.to_dict(),
        "specimen": specimen.describe(),
        "versions": versions(),
        **runs_meta(metas),
    }
    interrupted = meta["interrupted_reason"]
    with staged(out) as d:
        names = {k: p.name for k, p in write_comparison(d, curves, summary, meta).items()}
        if figure:
            names["figure"] = "comparison.png"
            comparison_figure(curves, summary, ps.csl, float(specimen.struts.l[0]), d / names["figure"])
        meta["wall_time_s"] = time.perf_counter() - start
        write_json(d / names["meta"], meta)
    paths = {k: out / n for k, n in names.items()}
    return {"paths": paths, "summary": summary, "interrupted": interrupted}
