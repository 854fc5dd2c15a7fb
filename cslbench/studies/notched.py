"""The notched direct-tension study of the paper's §7: two loading rates 1000× apart,
and the two rate jumps (1000× up, 1000× down) on the descending branch.

Built from ``lattice_run`` (notched specimen, quasistatic integrator, rate-dependent law)
and ``cslbench.jobs.sweep``.  Work of fracture = ∫ P dδ / ligament area, δ the opening over the
50 mm gauge across the notches, integrated over the complete separation: each run goes on to
1 % of its peak (``fracture_energy``), and the report breaks the work down into the struts'
dissipation, the energy released at snap-backs and the elastic energy left.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pandas as pd

from ..constants import NOTCHED_MAX_STRAIN, WORK_OF_FRACTURE_END
from ..driver import versions
from ..jobs.sweep import cache_size, check_params, refined, sweep_options
from ..spec import LatticeTest
from ..specimens.shapes import Notched

SIZES = {"small": 0.3, "paper": 1.0}
"""particles_scale per size: small ≈ 800 particles; paper = 100 x 40 x 100 mm (≈ 2 000)."""
RATES_MM_PER_S = (1e-4, 1e-1)
"""The paper's slow and fast displacement rates, mm/s (over the specimen height)."""
JUMP_AT = 0.9
"""The jumps happen once the load has fallen to this fraction of its peak."""
END_FRACTION = WORK_OF_FRACTURE_END
MAX_STRAIN = NOTCHED_MAX_STRAIN
STOPPED_ABOVE = 0.1
"""A run that stopped (no equilibrium within its cut-backs) with its load still above this
fraction of its peak is reported as failed; below it, its work of fracture is the rows' and
the extrapolated tail's (``tail_extrapolated``), the stop named in the table."""
PAPER = {"peak_load_N": (5088.0, 5728.0), "fracture_energy_N_per_m": (47.46, 52.05)}
"""Slow and fast values the paper reports (docs/equations.md, What the paper reports)."""


def _cases(scale, law, params=None, platen="fixed", refine=1):
    h = Notched().scaled(scale).size_mm[2]
    slow, fast = (v / h for v in RATES_MM_PER_S)
    base = {
        "specimen": "notched",
        "mode": "tension",
        "law": law,
        "integrator": "quasistatic",
        "control": "opening",
        "particles_scale": scale,
        "max_strain": MAX_STRAIN,
        "stop_fraction": END_FRACTION,
        "snapshots": 2,
    }
    # only when not the defaults, so that the caches of earlier studies stay valid
    if params is not None:
        base["params"] = params
    if platen != "fixed":
        base["platen"] = platen
    base = refined(base, refine)
    return {
        "slow": {**base, "rate": slow},
        "fast": {**base, "rate": fast},
        "jump_up": {**base, "rate": slow, "jump": [JUMP_AT, 1000.0]},
        "jump_down": {**base, "rate": fast, "jump": [JUMP_AT, 1e-3]},
    }


def notched_study(
    *,
    size="small",
    law="csl-rate",
    params=None,
    platen="fixed",
    refine=1,
    scheduler=None,
    workers=1,
    processes=True,
    out,
) -> dict:
    """Run the four cases into ``out``: ``notched.csv`` (case, peak_load_N,
    fracture_energy_N_per_m, ...), ``notched.png`` and ``report.md``; runs cached under
    ``out/cache``.  ``params``: a set's name or file (default the paper's); ``platen``:
    ``"fixed"`` (default) or ``"hinged"``, the paper's top boundary (``lattice_run``); ``refine``:
    the runs' ``lattice_run(refine=...)``."""
    start = time.perf_counter()
    if size not in SIZES:
        raise ValueError(f"size = {size!r} must be one of {sorted(SIZES)}")
    scale = SIZES[size]
    if platen not in ("fixed", "hinged"):
        raise ValueError(f"platen = {platen!r} must be 'fixed' or 'hinged'")
    check_params(params)
    cases = _cases(scale, law, params, platen, refine)
    out = Path(out)
    records = sweep_options(
        LatticeTest,
        list(cases.values()),
        out / "cache",
        scheduler=scheduler,
        workers=workers,
        processes=processes,
        # a step that finds no equilibrium far down the tail keeps the rows to there: the work
        # of fracture's tail is then extrapolated and marked (fracture_energy)
        keep_stopped=True,
    )
    shape = Notched().scaled(scale)
    area = shape.ligament_area_mm2
    rows, curves = [], {}
    for (name, inputs), rec in zip(cases.items(), records):
        if rec["status"] == "failed":
            rows.append(
                {"case": name, "peak_load_N": np.nan, "fracture_energy_N_per_m": np.nan, "failed": rec["error"]}
            )
            continue
        d = pd.read_csv(Path(rec["directory"]) / "results.csv")
        P, u = d["load_N"].to_numpy(), d["displacement_mm"].to_numpy()
        k = int(np.argmax(P))
        stopped = json.loads((Path(rec["directory"]) / "meta.json").read_text()).get("stopped") or ""
        if stopped and P[-1] > STOPPED_ABOVE * P[k]:  # stopped at or near its peak: no work of fracture
            rows.append({"case": name, "peak_load_N": np.nan, "fracture_energy_N_per_m": np.nan, "failed": stopped})
            continue
        row = {
            "case": name,
            "peak_load_N": P[k],
            "displacement_at_peak_mm": u[k],
            **fracture_energy(d, area),
            "ligament_mm2": area,
            "rate_mm_per_s": inputs["rate"] * shape.size_mm[2],
            "failed": "",
            "stopped": stopped,
        }
        if "jump" in inputs:
            # the row where the time scale changed: the first after the jump's time
            t_jump = _jump_time(d)
            j = int(np.searchsorted(d["time_s"].to_numpy(), t_jump))
            row.update(
                {
                    "jump_row": j,
                    "load_at_jump_N": P[j],
                    "max_load_after_jump_N": P[j + 1 :].max() if j + 1 < len(P) else np.nan,
                }
            )
        rows.append(row)
        curves[name] = (u, P)
    table = pd.DataFrame(rows)
    if "slow" in curves and "jump_down" in curves:
        # how far the slowed-down curve ends from the slow one, at the last opening both reached
        (u_s, P_s), (u_d, P_d) = curves["slow"], curves["jump_down"]
        u_end = min(u_d[-1], u_s[-1])
        # over the slow peak, not the local load: both curves end near 1 % of their peaks, where
        # a ratio of the two loads says nothing about whether they have met
        gap = (np.interp(u_end, u_d, P_d) - np.interp(u_end, u_s, P_s)) / np.max(P_s)
        table.loc[table["case"] == "jump_down", "end_gap_to_slow"] = gap
    out.mkdir(parents=True, exist_ok=True)
    table.to_csv(out / "notched.csv", index=False, float_format="%.6g")
    _figure(curves, out)
    result = {
        "table": table,
        "records": records,
        "wall_time_s": time.perf_counter() - start,
        "cache_bytes": cache_size(out / "cache"),
        "computed": sum(r["status"] == "done" for r in records),
    }
    _report(result, size, law, out)
    return result


def _work_cell(r) -> str:
    """The work of fracture of a table row; an extrapolated tail shown apart from the rows' work
    (a model's share is not a measurement)."""
    if not r.get("tail_extrapolated", False):
        return f"{r.fracture_energy_N_per_m:.2f}"
    tail = r.get("tail_N_per_m", np.nan)
    return f"{r.fracture_energy_N_per_m:.2f} = {r.fracture_energy_N_per_m - tail:.2f} in the rows + {tail:.2f} extrapolated"


def fracture_energy(d: pd.DataFrame, ligament_mm2: float) -> dict:
    """The work of fracture of a notched run's rows ``d`` (``load_N``, ``displacement_mm`` the
    gauge opening, the energies in N·mm) over the ligament, N/m, with its breakdown:

    - ``fracture_energy_N_per_m``: ∫ P dδ over the rows, plus the tail beyond the last row
      where the run ended above ``END_FRACTION`` of its peak (then ``tail_extrapolated``):
      the load decaying exponentially, P = P_end exp(−(δ − δ_end)/δ_c), δ_c fitted to the rows
      since the load last was twice P_end (the tail then adds P_end δ_c);
    - ``strut_dissipation_N_per_m``, ``released_N_per_m`` (at snap-backs), ``elastic_left_N_per_m``
      and ``drag_N_per_m`` (damping work, dynamic relaxation only), each at the last row: the
      external work of the platen split as the integrator recorded it;
    - ``end_fraction_of_peak``; ``worst_imbalance_after_peak``, the largest net force out of
      balance over the peak load on the rows after the peak (``imbalance_ratio``)."""
    P, u = d["load_N"].to_numpy(), d["displacement_mm"].to_numpy()
    k = int(np.argmax(P))
    work = float(np.sum(0.5 * (P[1:] + P[:-1]) * np.diff(u)))
    end = P[-1] / P[k]
    tail = 0.0
    if end > END_FRACTION and P[-1] > 0:
        since = np.flatnonzero(P[k:] > 2.0 * P[-1])
        first = k + (int(since[-1]) + 1 if since.size else 0)
        x, y = u[first:], np.log(np.maximum(P[first:], 1e-300))
        slope = np.polyfit(x, y, 1)[0] if x.size >= 3 and np.ptp(x) > 0 else 0.0
        tail = P[-1] / -slope if slope < 0 else np.nan  # a load that does not fall has no finite tail
    last = d.iloc[-1]
    per_m = lambda nmm: 1e3 * float(nmm) / ligament_mm2
    column = lambda name: per_m(last[name]) if name in d else 0.0
    imb = d["imbalance_ratio"].to_numpy()[k:] if "imbalance_ratio" in d else np.full(1, np.nan)
    return {
        "fracture_energy_N_per_m": per_m(work + tail),
        "tail_extrapolated": bool(tail > 0 or not np.isfinite(tail)),
        "tail_N_per_m": per_m(tail),
        "strut_dissipation_N_per_m": column("dissipated_energy_Nmm"),
        "released_N_per_m": column("released_energy_Nmm"),
        "elastic_left_N_per_m": column("elastic_energy_Nmm"),
        "drag_N_per_m": column("damping_energy_Nmm"),
        "end_fraction_of_peak": end,
        "worst_imbalance_after_peak": float(np.max(imb)),
    }


def _jump_time(d):
    """Physical time of the jump: where the recorded time step changes by the factor."""
    dt = np.diff(d["time_s"].to_numpy())
    ratio = dt[1:] / dt[:-1]
    k = int(np.argmax(np.abs(np.log(ratio))))
    return float(d["time_s"].iloc[k + 1])


def _figure(curves, out):
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.5, 4.5), constrained_layout=True)
    styles = {"slow": "-", "fast": "-", "jump_up": "--", "jump_down": "--"}
    for name, (u, P) in curves.items():
        ax.plot(u * 1e3, P, styles[name], label=name.replace("_", " "))
    ax.set_xlabel("opening over the 50 mm gauge (µm)")
    ax.set_ylabel("load (N)")
    ax.set_title("notched tension: slow, fast (1000×) and rate jumps")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.savefig(out / "notched.png", dpi=120)
    plt.close(fig)


def _report(result, size, law, out):
    t = result["table"].set_index("case")
    ratio = lambda col: t.loc["fast", col] / t.loc["slow", col] - 1.0
    up = t.loc["jump_up"] if "jump_up" in t.index else None
    down = t.loc["jump_down"] if "jump_down" in t.index else None
    (P_lo, P_hi), (G_lo, G_hi) = PAPER["peak_load_N"], PAPER["fracture_energy_N_per_m"]
    lines = [
        "# Notched direct tension: rate effect and rate jumps",
        "",
        "![load-displacement](notched.png)",
        "",
        f"*Load vs opening across the notches of the notched tension specimen (size `{size}`, law `{law}`, "
        f"quasistatic), slow {RATES_MM_PER_S[0]:g} mm/s and fast {RATES_MM_PER_S[1]:g} mm/s; dashed: the "
        f"rate multiplied by 1000 (jump up, from slow) or divided by 1000 (jump down, from fast) once the "
        f"load fell to {JUMP_AT:g} of its peak.  Work of fracture to {END_FRACTION:g} of the peak (complete "
        "separation).*",
        "",
        "| case | peak load (N) | work of fracture (N/m) | struts' dissipation | released at snap-backs | "
        "elastic left | drag | end / peak | worst imbalance after the peak |",
        "|---|---:|---:|---:|---:|---:|---:|---:|---:|",
        *[
            f"| {c} | {r.peak_load_N:.1f} | {_work_cell(r)} | "
            f"{r.get('strut_dissipation_N_per_m', np.nan):.2f} | {r.get('released_N_per_m', np.nan):.2f} | "
            f"{r.get('elastic_left_N_per_m', np.nan):.2f} | {r.get('drag_N_per_m', np.nan):.2f} | "
            f"{r.get('end_fraction_of_peak', np.nan):.3f} | {r.get('worst_imbalance_after_peak', np.nan):.1e} |"
            for c, r in t.iterrows()
        ],
        "",
        "Energies per ligament area, N/m, at each run's last row: the work of fracture is ∫ P dδ over the "
        "gauge opening; the breakdown splits the platen's work as the integrator recorded it (its difference "
        "from the work of fracture is the work outside the gauge and the residual forces' work).",
        "",
        f"**Paper (docs/equations.md):** peak {P_lo:g} → {P_hi:g} N ({P_hi / P_lo - 1:+.1%}), work of fracture "
        f"{G_lo:g} → {G_hi:g} N/m ({G_hi / G_lo - 1:+.1%}); "
        "after a 1000× increase softening reverses into hardening with a second peak; after a 1000× decrease "
        "the branch steepens until it rejoins the slow response.",
        f"**Bench:** peak {ratio('peak_load_N'):+.1%}, work of fracture {ratio('fracture_energy_N_per_m'):+.1%} "
        "(fast vs slow).",
    ]
    for c, r in t.iterrows():  # what did not run to its end, and why
        said = lambda key: isinstance(r.get(key), str) and r.get(key)  # NaN where a row lacks it
        if said("stopped"):
            lines.append(f"{c}: stopped where no equilibrium was found, the tail extrapolated: {r.stopped}")
        if said("failed"):
            lines.append(f"{c}: failed: {r.failed}")
    if up is not None and np.isfinite(up.get("max_load_after_jump_N", np.nan)):
        lines.append(
            f"Jump up: load {up.load_at_jump_N:.0f} N at the jump, {up.max_load_after_jump_N:.0f} N at most "
            f"after it ({'rises again' if up.max_load_after_jump_N > up.load_at_jump_N else 'no second rise'})."
        )
    if down is not None and np.isfinite(down.get("load_at_jump_N", np.nan)):
        lines.append(
            f"Jump down: load {down.load_at_jump_N:.0f} N at the jump; at the last opening both reached the "
            f"load differs from the slow curve's by {down.get('end_gap_to_slow', np.nan):+.1%} of the slow peak."
        )
    lines += [
        "",
        f"Runs: {len(result['records'])} ({result['computed']} computed now); cache "
        f"{result['cache_bytes'] / 1e6:.1f} MB; wall time {result['wall_time_s']:.0f} s.",
        "",
        f"Versions: `{json.dumps(versions())}`",
        "",
    ]
    (out / "report.md").write_text("\n".join(lines))
