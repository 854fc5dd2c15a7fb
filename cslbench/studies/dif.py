"""The dynamic-increase-factor (DIF) study of the paper's §6–7: the Dilger prism at
log-spaced strain rates, with inertia (explicit dynamics) and without (the paper's σ*:
load-stepped relaxation, or dynamic relaxation), against the code reference curves.

Built only from the public pieces (``lattice_run`` = specimen + law + integrator +
uniaxial loading) and ``cslbench.jobs.sweep`` (Dask, cache).  Copy it and change a piece.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np
import pandas as pd

from ..driver import versions
from ..jobs.sweep import cache_size, check_params, refined, sweep_options
from ..spec import LatticeTest
from . import references

RANGES = {"compression": (1e-6, 10.0), "tension": (1e-9, 10.0)}
"""The paper's rate ranges, 1/s."""
SIZES = {"small": 0.15, "paper": 1.0}
"""particles_scale per size: small ≈ 900 particles (tests, a quick look), paper = the
60 x 60 x 240 mm prism (≈ 3 900 particles)."""
MAX_STRAIN = {"compression": 6e-3, "tension": 5e-4}
MAX_EXPLICIT_STEPS = 200_000
"""Above this many explicit steps (at dt ≈ 3e-7 s: rates below ~1e-1/s in compression) the
with-inertia value is the inertia-free run's: inertia does not raise the peak there
(at 0.2/s on the paper's prism the explicit peaks are 4.5 % / 3.0 % below the
inertia-free ones in compression / tension, docs/integrators.md).  The CSV says which ran."""
STATIC = {
    "quasistatic": {"stop_fraction": 0.8},
    "stepped-relaxation": {"steps": {"compression": 1200, "tension": 200}, "stop_fraction": 0.8},
    "dynamic-relaxation": {"stop_fraction": 0.5},
}
"""The inertia-free integrators the study can use and their settings; each run ends at 0.8 ×
the peak (0.5 for dynamic relaxation), as the DIF needs only the peak.  ``quasistatic``
(``Equilibrium``, the default): load steps relaxed to equilibrium, cut where the load bends,
the law at each step's rate.  ``stepped-relaxation`` (``SteppedRelaxation``): a fixed grid of
strain steps of 5e-6 (compression) and 2.5e-6 (tension) with a looser acceptance, the
earlier default.  ``dynamic-relaxation`` (``DynamicRelaxation``): damped pseudo-dynamics,
whose rate-law peaks are off by a few per cent (docs/integrators.md)."""
PAPER = {
    "compression": "with inertia 1-1.6, without ≈ 1-1.4 over 1e-6-10/s; quasi-static design strength ≈ 22 MPa",
    "tension": "with inertia 1-5, without ≈ 1-1.4 over 1e-9-10/s (close to compression's)",
}
"""What the paper reports (docs/equations.md)."""


def rates(mode: str, n: int) -> np.ndarray:
    """``n`` log-spaced rates over the paper's range for ``mode`` (1/s)."""
    if mode not in RANGES:
        raise ValueError(f"mode = {mode!r} must be one of {sorted(RANGES)}")
    if isinstance(n, bool) or not isinstance(n, int) or n < 2:
        raise ValueError(f"rates = {n!r} must be an integer >= 2")
    lo, hi = RANGES[mode]
    return np.logspace(math.log10(lo), math.log10(hi), n)


def _explicit_steps(rate, mode):
    # stable dt of the Dilger mix lattices ≈ 4e-7 s x 0.8 (measured), about size-independent
    return MAX_STRAIN[mode] / rate / 3.2e-7


def dif_study(
    *,
    mode="compression",
    n_rates=5,
    seeds=1,
    size="small",
    law="maxwell",
    params=None,
    scheduler=None,
    workers=1,
    processes=True,
    rate_list=None,
    static="quasistatic",
    refine=1,
    out,
) -> dict:
    """Run the DIF study into ``out``: ``dif.csv`` (rate_per_s, seed, peaks, dif_inertia,
    dif_no_inertia, and the design codes' DIFs at the same rates divided by theirs at the
    reference rate: ``references.column(name)``, e.g. dif_fib_mc2010), ``dif.png``, ``stress_strain.png``, ``report.md``; the runs are cached
    under ``out/cache``.  The law is the paper's §6 combination by default (``maxwell``:
    rate-dependent cohesion with the Maxwell creep simplification, E*_c and η*_c from each
    rate's own loading duration).  The DIF denominator is the inertia-free strength at the
    slowest rate that ran (a failed slowest run is reported and the next rate taken), per seed.
    ``params``: None (the paper's set), a shipped set's name or a parameter file, or a dict of
    overrides of the paper's set, e.g. ``{"csl.long_strut_margin": 0.99}``, passed to every run
    (and part of the cache key).
    ``static``: the inertia-free integrator, a key of ``STATIC``."""
    start = time.perf_counter()
    if size not in SIZES:
        raise ValueError(f"size = {size!r} must be one of {sorted(SIZES)}")
    if isinstance(seeds, bool) or not isinstance(seeds, int) or seeds < 1:
        raise ValueError(f"seeds = {seeds!r} must be an integer >= 1")
    rs = rates(mode, n_rates) if rate_list is None else np.asarray(rate_list, dtype=float)
    if params is not None and not isinstance(params, (dict, str)):
        raise ValueError(f"params = {params!r} must be None, a set's name or file, or a dict of parameter overrides")
    check_params(params)
    if static not in STATIC:
        raise ValueError(f"static = {static!r} must be one of {sorted(STATIC)}")
    scale = SIZES[size]
    out = Path(out)
    base = {
        "specimen": "prism",
        "mode": mode,
        "law": law,
        "particles_scale": scale,
        "max_strain": MAX_STRAIN[mode],
        "stop_fraction": 0.5,
        "snapshots": 2,
    }
    base = refined(base, refine)
    if params:  # only when given, so that the caches of earlier studies stay valid
        base["params"] = dict(params) if isinstance(params, dict) else str(params)
    settings = {k: (v[mode] if isinstance(v, dict) else v) for k, v in STATIC[static].items()}
    static_run = lambda seed, r: {**base, **settings, "rate": r, "seed": seed, "integrator": static}
    runs, plan = [], []
    for seed in range(seeds):
        for r in rs:
            qs = static_run(seed, float(r))
            runs.append(qs)
            explicit = _explicit_steps(r, mode) <= MAX_EXPLICIT_STEPS
            if explicit:
                runs.append({**base, "rate": float(r), "seed": seed, "integrator": "explicit"})
            plan.append((seed, float(r), explicit))
    records = sweep_options(
        LatticeTest,
        runs,
        out / "cache",
        scheduler=scheduler,
        workers=workers,
        processes=processes,
    )
    by_inputs = {json.dumps(rec["inputs"], sort_keys=True): rec for rec in records}

    def peak(inputs):
        rec = by_inputs[json.dumps(inputs, sort_keys=True)]
        if rec["status"] == "failed":
            return math.nan, None, rec
        d = pd.read_csv(Path(rec["directory"]) / "results.csv")
        sign = -1.0 if mode == "compression" else 1.0
        return float((sign * d["sigma_A_MPa"]).max()), d, rec

    rows, curves = [], []
    for seed, r, explicit in plan:
        p_qs, d_qs, rec_qs = peak(static_run(seed, r))
        p_ex, d_ex, rec_ex = (
            peak({**base, "rate": r, "seed": seed, "integrator": "explicit"}) if explicit else (p_qs, d_qs, rec_qs)
        )
        rows.append(
            {
                "rate_per_s": r,
                "seed": seed,
                "peak_inertia_MPa": p_ex,
                "peak_no_inertia_MPa": p_qs,
                "inertia_integrator": "explicit" if explicit else f"{static} (inertia negligible)",
                "static_integrator": static,
                # (the with-inertia record is the inertia-free one where no explicit run was made)
                "failed": ";".join(
                    x["error"] for x in ((rec_qs, rec_ex) if explicit else (rec_qs,)) if x.get("status") == "failed"
                ),
            }
        )
        curves.append((seed, r, d_ex if explicit else None, d_qs))
    table = _with_difs(pd.DataFrame(rows), mode)
    out.mkdir(parents=True, exist_ok=True)
    table.to_csv(out / "dif.csv", index=False, float_format="%.6g")
    _figures(table, curves, mode, out)
    failed = [rec for rec in records if rec["status"] == "failed"]
    result = {
        "table": table,
        "records": records,
        "failed": failed,
        "wall_time_s": time.perf_counter() - start,
        "cache_bytes": cache_size(out / "cache"),
        "computed": sum(rec["status"] == "done" for rec in records),
    }
    _report(result, mode, size, law, seeds, params, static, out)
    return result


def _figures(table, curves, mode, out):
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.5, 4.5), constrained_layout=True)
    g = table.groupby("rate_per_s")
    x = np.log10(np.array(list(g.groups)))
    for col, label, style in (
        ("dif_inertia", "bench, with inertia (σ_A)", "o-"),
        ("dif_no_inertia", "bench, without inertia (σ*)", "s--"),
    ):
        mean, lo, hi = g[col].mean(), g[col].min(), g[col].max()
        ax.plot(x, mean.to_numpy(), style, label=label)
        if table["seed"].nunique() > 1:
            ax.fill_between(x, lo.to_numpy(), hi.to_numpy(), alpha=0.2)
    fine = np.logspace(*np.log10(RANGES[mode]), 200)
    reference = table["dif_reference_rate_per_s"].min()
    if np.isfinite(reference):
        codes = references.rereferenced(mode, fine, reference)
        for name in references.COMPRESSION if mode == "compression" else references.TENSION:
            ax.plot(np.log10(fine), codes[references.column(name)], ":", label=name)
    ax.set_xlabel("log10 nominal strain rate (1/s)")
    ax.set_ylabel("DIF")
    ax.set_title(f"Dilger prism, {mode}: dynamic increase factor")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.savefig(out / "dif.png", dpi=120)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(6.5, 4.5), constrained_layout=True)
    sign = -1.0 if mode == "compression" else 1.0
    for seed, r, d_ex, d_qs in curves:
        if seed:
            continue
        if d_ex is not None:
            (line,) = ax.plot(sign * d_ex["gauge_strain"] * 1e3, sign * d_ex["sigma_A_MPa"], label=f"σ_A {r:.1e}/s")
            ax.plot(sign * d_ex["gauge_strain"] * 1e3, sign * d_ex["sigma_R_MPa"], ":", color=line.get_color())
            ax.plot(sign * d_qs["gauge_strain"] * 1e3, sign * d_qs["sigma_A_MPa"], "--", color=line.get_color())
        elif d_qs is not None:
            ax.plot(sign * d_qs["gauge_strain"] * 1e3, sign * d_qs["sigma_A_MPa"], "--", label=f"σ* {r:.1e}/s")
    ax.set_xlabel("|gauge strain| (‰)")
    ax.set_ylabel("|nominal stress| (MPa)")
    ax.set_title("σ_A (solid), σ_R (dotted), σ* without inertia (dashed)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.savefig(out / "stress_strain.png", dpi=120)
    plt.close(fig)


def _with_difs(table, mode) -> pd.DataFrame:
    """The table with its DIF columns: each seed's denominator is the slowest rate whose
    inertia-free run finished (a failed slowest run, reported, moves it up one rate instead of
    voiding the study), and the design codes' DIF at each row's rate is divided by theirs at
    that reference rate (NaN where no run of the seed finished)."""
    ran = table[np.isfinite(table["peak_no_inertia_MPa"])].sort_values("rate_per_s")
    first = ran.groupby("seed").head(1).set_index("seed")
    reference = table["seed"].map(first["peak_no_inertia_MPa"])
    table["dif_reference_rate_per_s"] = table["seed"].map(first["rate_per_s"])
    table["dif_inertia"] = table["peak_inertia_MPa"] / reference
    table["dif_no_inertia"] = table["peak_no_inertia_MPa"] / reference
    ok = np.isfinite(table["dif_reference_rate_per_s"]).to_numpy()
    ref = np.where(ok, table["dif_reference_rate_per_s"], 1.0)
    for col, values in references.rereferenced(mode, table["rate_per_s"].to_numpy(), ref).items():
        table[col] = np.where(ok, values, np.nan)
    return table


def _references(t):
    """The DIF denominator's row of each seed."""
    return t[t["rate_per_s"] == t["dif_reference_rate_per_s"]]


def _params_words(params) -> str:
    if isinstance(params, str):
        return f"`{params}`"
    return "the paper's set" + (", overrides " + json.dumps(params, sort_keys=True) if params else "")


STATIC_WORDS = {
    "quasistatic": "load steps relaxed to equilibrium, the law at each step's physical rate",
    "stepped-relaxation": "load-stepped relaxation on a fixed grid, the law at each step's physical rate",
    "dynamic-relaxation": "dynamic relaxation with the law at the physical rate",
}


def _report(result, mode, size, law, seeds, params, static, out):
    t = result["table"]
    names = list(references.COMPRESSION if mode == "compression" else references.TENSION)
    codes = [references.column(n) for n in names]
    g = t.groupby("rate_per_s")[["peak_inertia_MPa", "peak_no_inertia_MPa", "dif_inertia", "dif_no_inertia", *codes]]
    g = g.mean()
    slowest = g.index.min()
    ran = t.groupby("rate_per_s")["peak_no_inertia_MPa"].count()  # means are over these seeds
    lines = [
        f"# DIF study: Dilger prism in {mode}",
        "",
        "![DIF vs strain rate](dif.png)",
        "",
        f"*DIF of the {mode} strength vs nominal strain rate, with inertia (explicit dynamics, σ_A at the "
        f"driven end) and without ({STATIC_WORDS[static]}, σ*), "
        f"{seeds} seed(s){' (band: min-max over seeds)' if seeds > 1 else ''}, law `{law}`, size `{size}` "
        f"(particles_scale {SIZES[size]}); dotted: the design codes' curves (docs/equations.md, Design-code "
        f"DIF curves), divided by their value at the bench's reference rate.  The DIF denominator is the "
        f"inertia-free strength at the slowest rate that ran, per seed.  Parameters: "
        f"{_params_words(params)}.*",
        "",
        "![stress-strain](stress_strain.png)",
        "",
        "Quasi-static strength (the DIF denominator) per seed: "
        + "; ".join(
            f"seed {int(r.seed)}: {r.peak_no_inertia_MPa:.2f} MPa at {r.rate_per_s:.2g}/s"
            + ("" if r.rate_per_s == slowest else " (the slowest rate that ran; the run at the slowest failed, below)")
            for r in _references(t).itertuples()
        )
        + ".",
        "",
        "| rate (1/s) | seeds that ran | peak with inertia (MPa) | peak without (MPa) | DIF with inertia "
        "| DIF without inertia | " + " | ".join(names) + " |",
        "|---:|---:|---:|---:|---:|---:|" + "---:|" * len(names),
        *[
            f"| {r:.3g} | {int(ran[r])} | {row.peak_inertia_MPa:.2f} | {row.peak_no_inertia_MPa:.2f} "
            f"| {row.dif_inertia:.3f} | {row.dif_no_inertia:.3f} | " + " | ".join(f"{row[c]:.3f}" for c in codes) + " |"
            for r, row in g.iterrows()
        ],
        "",
        f"**Paper (docs/equations.md):** {PAPER[mode]}.",
        f"**Bench:** with inertia {np.nanmin(g['dif_inertia']):.2f}-{np.nanmax(g['dif_inertia']):.2f}, without "
        f"{np.nanmin(g['dif_no_inertia']):.2f}-{np.nanmax(g['dif_no_inertia']):.2f} over "
        f"{g.index[np.isfinite(g['dif_no_inertia'])].min():.2g}-{g.index[np.isfinite(g['dif_no_inertia'])].max():.2g}/s.",
        "",
        f"Rates where the explicit run would exceed {MAX_EXPLICIT_STEPS} steps take the inertia-free value for "
        "the with-inertia curve (column `inertia_integrator` of dif.csv).",
        "",
        f"Runs: {len(result['records'])} ({result['computed']} computed now, the rest from the cache, "
        f"{len(result['failed'])} failed); cache {result['cache_bytes'] / 1e6:.1f} MB; wall time "
        f"{result['wall_time_s']:.0f} s.",
        *[f"- failed: `{json.dumps(rec['inputs'])}`: {rec['error']}" for rec in result["failed"]],
        "",
        f"Versions: `{json.dumps(versions())}`",
        "",
    ]
    (out / "report.md").write_text("\n".join(lines))
