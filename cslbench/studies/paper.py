"""The paper's sections 6-7 rerun for two parameter sets side by side, the printed one and
another (by default the calibrated ``dilger-calibrated``), with one report that sets every
number the paper reports beside the bench's.

Composed of the other studies: ``dif_study`` in compression and in tension (with and without
inertia, at Dilger's rates and up to 10/s), ``notched_study`` (slow, fast and the two rate
jumps, hinged top platen as in the paper), and the quasi-static prism's E and Poisson's ratio
measured on the slowest compression run (``calibration.quantities``).
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pandas as pd

from ..driver import versions
from ..jobs.sweep import check_params
from . import references
from .dif import dif_study
from .notched import PAPER as NOTCHED_PAPER
from .notched import notched_study

RATES = (3.3e-5, 3.3e-3, 0.2, 1.0, 10.0)
"""Nominal strain rates (1/s): Dilger's three (3.3e-5 the quasi-static reference), then 1 and
10/s, the top of the paper's range."""
SIZES = ("small", "paper")
PRINTED = "cusatis2011"


def paper_study(
    *,
    params="dilger-calibrated",
    size="small",
    law="csl-rate",
    refine=1,
    convergence=False,
    scheduler=None,
    workers=1,
    out,
) -> dict:
    """Run the paper's studies for the printed set and ``params`` into ``out``/printed and
    ``out``/<name>; write ``out``/report.md (one table: paper | printed | ``params``),
    ``out``/paper.csv and the figures ``fig2a_stress_strain.png``, ``fig2c_dif_compression.png``,
    ``fig2f_dif_tension.png``, ``fig3b_notched.png``; ``refine``: every run's
    ``lattice_run(refine=...)``.  Cached: the same call resumes.

    ``convergence``: the whole study at ``refine`` K and at 2K (each in ``out``/refine-K, with its
    own report), and ``out``/paper.csv and report.md give every number at both with its relative
    change (``convergence_table``): a number that moves when the resolution is halved is not
    yet the model's."""
    if size not in SIZES:
        raise ValueError(f"size = {size!r} must be one of {list(SIZES)}")
    check_params(params)  # both sets, before the printed set's runs
    kw = {"params": params, "size": size, "law": law, "scheduler": scheduler, "workers": workers}
    if not convergence:
        return _single(refine=refine, out=Path(out), **kw)
    start = time.perf_counter()
    out = Path(out)
    runs = {k: _single(refine=k, out=out / f"refine-{k}", **kw) for k in (refine, 2 * refine)}
    table = convergence_table(runs[refine]["table"], runs[2 * refine]["table"], refine)
    table.to_csv(out / "paper.csv", index=False, float_format="%.6g")
    figures = [f"refine-{2 * refine}/{f}" for f in runs[2 * refine]["figures"]]
    wall = time.perf_counter() - start
    _report(table, {"printed": PRINTED, "calibrated": params}, size, law, figures, wall, out, refine=refine)
    return {"table": table, "runs": runs, "wall_time_s": wall, "figures": figures}


def convergence_table(coarse: pd.DataFrame, fine: pd.DataFrame, refine: int) -> pd.DataFrame:
    """The paper table at ``refine`` K (``coarse``) beside the same at 2K (``fine``): per set,
    its column at K, ``<set>_refine_2K`` and ``<set>_change`` = fine / coarse − 1 (NaN where
    either is missing or the coarse value is 0)."""
    if list(coarse["quantity"]) != list(fine["quantity"]):
        raise ValueError("the two tables must list the same quantities in the same order")
    out = coarse[["quantity", "paper"]].copy()
    for label in ("printed", "calibrated"):
        a, b = coarse[label].to_numpy(float), fine[label].to_numpy(float)
        out[label] = a
        out[f"{label}_refine_{2 * refine}"] = b
        with np.errstate(divide="ignore", invalid="ignore"):
            out[f"{label}_change"] = np.where(a != 0, b / a - 1.0, np.nan)
    return out


def _single(*, params, size, law, refine, scheduler, workers, out) -> dict:
    """The study at one ``refine``: its runs, table, figures and report in ``out``."""
    start = time.perf_counter()
    sets = {"printed": PRINTED, "calibrated": params}
    results = {}
    for label, name in sets.items():
        sub = out / label
        kw = {"size": size, "law": law, "params": name, "refine": refine, "scheduler": scheduler, "workers": workers}
        results[label] = {
            mode: dif_study(mode=mode, rate_list=RATES, static="quasistatic", out=sub / f"dif-{mode}", **kw)
            for mode in ("compression", "tension")
        }
        results[label]["notched"] = notched_study(platen="hinged", out=sub / "notched", **kw)
        results[label]["elastic"] = _elastic(results[label]["compression"])
    table = _table(results)
    out.mkdir(parents=True, exist_ok=True)
    table.to_csv(out / "paper.csv", index=False, float_format="%.6g")
    figures = _figures(results, sets, out)
    wall = time.perf_counter() - start
    _report(table, sets, size, law, figures, wall, out)
    return {"table": table, "results": results, "wall_time_s": wall, "figures": figures}


def _elastic(dif) -> dict:
    """E and Poisson's ratio of the slowest (quasi-static) compression run, on its 10-40 % rows."""
    from ..calibration.quantities import COLUMNS, RunRows, measure

    # the records run in the order of RATES: the first inertia-free one is the slowest
    rec = next(r for r in dif["records"] if r["inputs"]["integrator"] != "explicit" and r["status"] == "done")
    d = pd.read_csv(Path(rec["directory"]) / "results.csv")
    rows = RunRows({k: d[k].to_numpy() for k in COLUMNS}, None, 1.0, 1.0)
    return {q: measure(q, [rows])[0] for q in ("modulus", "poisson", "strain_at_peak")}


def _dif_at(dif, rate, col):
    t = dif["table"]
    row = t[np.isclose(t["rate_per_s"], rate)]
    return float(row[col].mean()) if len(row) else np.nan


def _table(results) -> pd.DataFrame:
    rows = []

    def add(quantity, paper, key):
        rows.append({"quantity": quantity, "paper": paper, **{label: key(r) for label, r in results.items()}})

    ref = RATES[0]
    add(
        "quasi-static compressive strength (MPa)",
        "≈ 22",
        lambda r: _dif_at(r["compression"], ref, "peak_no_inertia_MPa"),
    )
    add("E (GPa)", "— (≈ 20-25 for a 22 MPa concrete)", lambda r: r["elastic"]["modulus"] / 1e3)
    add("Poisson's ratio", "— (≈ 0.18 with alpha = 0.25)", lambda r: r["elastic"]["poisson"])
    add("strain at the compressive peak (‰)", "—", lambda r: 1e3 * r["elastic"]["strain_at_peak"])
    add(
        "quasi-static tensile strength (MPa)", "≈ f_c / 10", lambda r: _dif_at(r["tension"], ref, "peak_no_inertia_MPa")
    )
    for mode, with_paper, without_paper in (
        ("compression", "≈ 1.6", "≈ 1.4"),
        ("tension", "up to ≈ 5", "≈ 1.4"),
    ):
        add(f"{mode} DIF at 10/s, with inertia", with_paper, lambda r, m=mode: _dif_at(r[m], 10.0, "dif_inertia"))
        add(
            f"{mode} DIF at 10/s, without inertia",
            without_paper,
            lambda r, m=mode: _dif_at(r[m], 10.0, "dif_no_inertia"),
        )
        for name in references.COMPRESSION if mode == "compression" else references.TENSION:
            col = references.column(name)
            add(f"{mode} DIF at 10/s, {name} (design code)", "—", lambda r, m=mode, c=col: _dif_at(r[m], 10.0, c))
    (p_lo, p_hi), (g_lo, g_hi) = NOTCHED_PAPER["peak_load_N"], NOTCHED_PAPER["fracture_energy_N_per_m"]

    def notched(case, col):
        return lambda r: float(r["notched"]["table"].set_index("case").loc[case, col])

    add("notched peak load, slow (N)", f"{p_lo:g}", notched("slow", "peak_load_N"))
    add("notched peak load, fast (N)", f"{p_hi:g}", notched("fast", "peak_load_N"))
    add("notched work of fracture, slow (N/m)", f"{g_lo:g}", notched("slow", "fracture_energy_N_per_m"))
    add("notched work of fracture, fast (N/m)", f"{g_hi:g}", notched("fast", "fracture_energy_N_per_m"))
    add(
        "notched jump up: max load after / load at the jump",
        "> 1 (softening reverses into hardening)",
        lambda r: notched("jump_up", "max_load_after_jump_N")(r) / notched("jump_up", "load_at_jump_N")(r),
    )
    return pd.DataFrame(rows)


def _figures(results, sets, out) -> list[str]:
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    names = []
    for mode, fname, refs in (
        ("compression", "fig2c_dif_compression.png", references.COMPRESSION),
        ("tension", "fig2f_dif_tension.png", references.TENSION),
    ):
        fig, ax = plt.subplots(figsize=(6.5, 4.5), constrained_layout=True)
        for (label, name), style in zip(sets.items(), ("o", "s")):
            t = results[label][mode]["table"]
            x = np.log10(t["rate_per_s"])
            ax.plot(x, t["dif_inertia"], style + "-", label=f"{name}, with inertia")
            ax.plot(x, t["dif_no_inertia"], style + "--", label=f"{name}, without inertia")
        fine = np.logspace(np.log10(RATES[0]), 1, 100)
        codes = references.rereferenced(mode, fine, RATES[0])
        for rname in refs:
            ax.plot(np.log10(fine), codes[references.column(rname)], ":", label=rname)
        ax.set(xlabel="log10 nominal strain rate (1/s)", ylabel="DIF", title=f"{mode} DIF (paper Fig. 2c/f)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
        fig.savefig(out / fname, dpi=120)
        plt.close(fig)
        names.append(fname)

    def compression(ax, label, name):
        for rec in results[label]["compression"]["records"]:
            if rec["status"] != "done" or rec["inputs"]["rate"] > 0.2 + 1e-12:
                continue
            d = pd.read_csv(Path(rec["directory"]) / "results.csv")
            style = "-" if rec["inputs"]["integrator"] == "explicit" else "--"
            what = "σ_A" if style == "-" else "σ*"
            ax.plot(-d["gauge_strain"] * 1e3, -d["sigma_A_MPa"], style, label=f"{what} {rec['inputs']['rate']:.2g}/s")
        ax.set(xlabel="|gauge strain| (‰)", ylabel="|σ| (MPa)", title=f"{name}: compression (paper Fig. 2a)")

    def notched(ax, label, name):
        for rec, case in zip(results[label]["notched"]["records"], ("slow", "fast", "jump up", "jump down")):
            if rec["status"] != "done":
                continue
            d = pd.read_csv(Path(rec["directory"]) / "results.csv")
            ax.plot(d["displacement_mm"] * 1e3, d["load_N"], "-" if "jump" not in case else "--", label=case)
        ax.set(xlabel="opening over the gauge (µm)", ylabel="load (N)", title=f"{name}: notched, hinged (Fig. 3b)")

    for fname, draw in (("fig2a_stress_strain.png", compression), ("fig3b_notched.png", notched)):
        # one panel per parameter set
        fig, axes = plt.subplots(1, 2, figsize=(11, 4.5), constrained_layout=True)
        for ax, (label, name) in zip(axes, sets.items()):
            draw(ax, label, name)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=7)
        fig.savefig(out / fname, dpi=120)
        plt.close(fig)
        names.append(fname)
    return names


def _report(table, sets, size, law, figures, wall, out, refine=None):
    """``out``/report.md: the table (with ``refine`` K, each set at K, at 2K and the change)."""
    fmt = lambda v: "—" if not np.isfinite(v) else f"{v:.3g}"
    pct = lambda v: "—" if not np.isfinite(v) else f"{100 * v:+.1f} %"
    names = {label: f"{label} (`{name}`)" for label, name in sets.items()}
    if refine is None:
        head = f"| quantity | paper | {names['printed']} | {names['calibrated']} |"
        rows = [f"| {r.quantity} | {r.paper} | {fmt(r.printed)} | {fmt(r.calibrated)} |" for r in table.itertuples()]
        rule = "|---|---|---|---|"
        said = ""
    else:
        fine = 2 * refine
        cols = [f"{names[label]} {k}" for label in sets for k in (f"K={refine}", f"K={fine}", "change")]
        head = "| quantity | paper | " + " | ".join(cols) + " |"
        rule = "|---|---|" + "---:|" * len(cols)
        rows = []
        for r in table.to_dict("records"):
            cells = [
                cell
                for label in sets
                for cell in (fmt(r[label]), fmt(r[f"{label}_refine_{fine}"]), pct(r[f"{label}_change"]))
            ]
            rows.append(f"| {r['quantity']} | {r['paper']} | " + " | ".join(cells) + " |")
        said = (
            f" Every run at `--refine {refine}` and at `--refine {fine}` (half its load step and time step; "
            f"`refine-{refine}/`, `refine-{fine}/`): the change is the K={fine} value over the K={refine} "
            "one, less 1; the figures are the finer runs'."
        )
    lines = [
        "# The paper's results, side by side",
        "",
        f"Size `{size}`, law `{law}`; parameter sets: printed = `{sets['printed']}`, "
        f"calibrated = `{sets['calibrated']}`. Inertia-free runs: quasistatic (load steps relaxed to "
        "equilibrium); with inertia: explicit dynamics where affordable (dif.csv says which). DIF reference: "
        f"the inertia-free strength at {RATES[0]:g}/s. Notched: hinged top platen, the paper's boundary (§7).{said}",
        "",
        head,
        rule,
        *rows,
        "",
        *[f"![{f}]({f})" for f in figures],
        "",
        "Each set's own study reports: `printed/` and `calibrated/` (dif-compression, dif-tension, notched)"
        + ("." if refine is None else f", under `refine-{refine}/` and `refine-{2 * refine}/`."),
        "",
        f"Wall time {wall:.0f} s. Versions: `{json.dumps(versions())}`",
        "",
    ]
    (out / "report.md").write_text("\n".join(lines))
