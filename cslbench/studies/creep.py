"""The creep study: a lattice prism under sustained compression, a fraction of its own
strength, with the full MS law for 10³–10⁴ days; its macroscopic compliance against the
strut-level B3 curve (docs/equations.md, Microprestress–Solidification creep).

Three runs, each from the public pieces and cached by ``cslbench.jobs.sweep``:

1. the strength: ``lattice_run`` in compression at the Dilger slowest rate (3.3e-5/s,
   quasistatic) with the same law and age;
2. the creep test: ``lattice_creep`` at ``stress_fraction`` × that strength;
3. the same test on the lattice with every strut at the mean aggregate share l_a/l — the
   case where aging linear viscoelasticity predicts the strut's creep coefficient exactly,
   so the difference between 2 and 3 is the lattice's heterogeneity, not the solver.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np
import pandas as pd

from ..driver import versions
from ..jobs.lattice import FIRST_HELD_S, RAMP_S
from ..jobs.strut_creep import DAY
from ..jobs.sweep import cache_size, refined, sweep_options
from ..spec import LatticeCreepTest, LatticeTest
from .dif import STATIC

SIZES = {"small": 0.15, "paper": 1.0}
"""particles_scale per size: small ≈ 900 particles; paper = the 60 x 60 x 240 mm prism (≈ 3 900)."""
STRENGTH_RATE = 3.3e-5
"""1/s: the rate of the strength run (the slowest of the paper's Dilger rates)."""
STRENGTH_MAX_STRAIN = 4e-3
STRENGTH_STOP = 0.9
"""The strength run stops at this fraction of its peak on the descending branch."""
CHECK_TIMES_D = (1.0, 10.0, 100.0, 1000.0, 10000.0)
"""Times after loading (days) tabulated in the report."""


def creep_study(
    *,
    size="small",
    stress_fraction=0.3,
    duration_days=1e4,
    age_days=28.0,
    per_decade=5,
    seed=0,
    law="ms",
    refine=1,
    static="quasistatic",
    scheduler=None,
    workers=1,
    processes=True,
    out,
) -> dict:
    """Run the three runs into ``out`` (cache under ``out/cache``) and write ``creep.csv``
    (time_after_loading_d, compliance and creep coefficient of the lattice, of the
    uniform-ratio lattice and of the strut-level B3 curve), ``creep.png`` and ``report.md``.
    ``stress_fraction`` (0, 1): the held stress as a fraction of the strength measured
    with the same law at age ``age_days``; ``refine``: the strength run's
    ``lattice_run(refine=...)``; ``static``: its inertia-free integrator, a key of
    ``dif.STATIC`` (default ``quasistatic``; ``dynamic-relaxation`` is cheaper where the
    strength only sets the load, as in the tests)."""
    start = time.perf_counter()
    if size not in SIZES:
        raise ValueError(f"size = {size!r} must be one of {sorted(SIZES)}")
    if not (isinstance(stress_fraction, (int, float)) and 0 < stress_fraction < 1):
        raise ValueError(f"stress_fraction = {stress_fraction!r} must lie in (0, 1)")
    if static not in STATIC:
        raise ValueError(f"static = {static!r} must be one of {sorted(STATIC)}")
    scale = SIZES[size]
    out = Path(out)
    params = {"ms.age_at_loading_days": float(age_days)}
    strength_run = {
        "specimen": "prism",
        "mode": "compression",
        "rate": STRENGTH_RATE,
        "law": law,
        "integrator": static,
        "particles_scale": scale,
        "seed": seed,
        "max_strain": STRENGTH_MAX_STRAIN,
        "stop_fraction": STRENGTH_STOP,
        "snapshots": 0,
        "params": params,
    }
    strength_run = refined(strength_run, refine)
    (rec,) = sweep_options(
        LatticeTest,
        [strength_run],
        out / "cache",
        scheduler=scheduler,
        workers=workers,
        processes=processes,
    )
    if rec["status"] == "failed":
        raise RuntimeError(f"the strength run failed: {rec['error']}")
    strength = float(-pd.read_csv(Path(rec["directory"]) / "results.csv")["sigma_A_MPa"].min())
    stress = -stress_fraction * strength
    base = {
        "stress_MPa": stress,
        "duration_days": float(duration_days),
        "age_days": float(age_days),
        "per_decade": per_decade,
        "law": law,
        "seed": seed,
        "particles_scale": scale,
    }
    runs = [{**base, "uniform": False}, {**base, "uniform": True}]
    records = sweep_options(
        LatticeCreepTest,
        runs,
        out / "cache",
        scheduler=scheduler,
        workers=workers,
        processes=processes,
    )
    failed = [r for r in records if r["status"] == "failed"]
    if failed:
        raise RuntimeError("; ".join(f"creep run {json.dumps(r['inputs'])} failed: {r['error']}" for r in failed))
    lat, uni = (pd.read_csv(Path(r["directory"]) / "results.csv") for r in records)
    meta = json.loads((Path(records[0]["directory"]) / "meta.json").read_text())
    keep = lat["time_s"] > 0
    table = pd.DataFrame(
        {
            "time_after_loading_d": lat.loc[keep, "time_after_loading_d"],
            "stress_MPa": lat.loc[keep, "sigma_A_MPa"],
            "compliance_per_MPa": lat.loc[keep, "compliance_per_MPa"],
            "compliance_uniform_per_MPa": uni.loc[keep, "compliance_per_MPa"],
            "b3_compliance_per_MPa": lat.loc[keep, "b3_compliance_per_MPa"],
            "creep_coefficient": lat.loc[keep, "creep_coefficient"],
            "creep_coefficient_uniform": uni.loc[keep, "creep_coefficient"],
            "b3_creep_coefficient": lat.loc[keep, "b3_creep_coefficient"],
        }
    ).reset_index(drop=True)
    out.mkdir(parents=True, exist_ok=True)
    table.to_csv(out / "creep.csv", index=False, float_format="%.8g")
    _figure(table, out)
    result = {
        "table": table,
        "strength_MPa": strength,
        "strength_integrator": static,
        "stress_MPa": stress,
        "meta": meta,
        "records": [rec, *records],
        "wall_time_s": time.perf_counter() - start,
        "cache_bytes": cache_size(out / "cache"),
        "computed": sum(r["status"] == "done" for r in [rec, *records]),
    }
    _report(result, size, law, stress_fraction, age_days, seed, out)
    return result


def _figure(t, out):
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.2), constrained_layout=True)
    d = t["time_after_loading_d"]
    for ax, cols, unit in (
        (a, ("compliance_per_MPa", "compliance_uniform_per_MPa", "b3_compliance_per_MPa"), 1e6),
        (b, ("creep_coefficient", "creep_coefficient_uniform", "b3_creep_coefficient"), 1.0),
    ):
        ax.semilogx(d, t[cols[2]] * unit, color="0.2", lw=3, alpha=0.35, label="B3, strut at the mean l_a/l")
        ax.semilogx(d, t[cols[1]] * unit, "--", label="lattice, every strut at the mean l_a/l")
        ax.semilogx(d, t[cols[0]] * unit, label="lattice")
        ax.set_xlabel("time after loading (days)")
        ax.grid(alpha=0.3, which="both")
    a.set_ylabel("compliance ε/σ (10⁻⁶/MPa)")
    b.set_ylabel(f"creep coefficient J(t)/J({FIRST_HELD_S:g} s) − 1")
    a.legend()
    a.set_title("macroscopic compliance (gauge strain / stress)")
    b.set_title("creep coefficient")
    fig.savefig(out / "creep.png", dpi=120)
    plt.close(fig)


def _report(result, size, law, fraction, age, seed, out):
    t = result["table"]
    d = t["time_after_loading_d"].to_numpy()
    at = [c for c in CHECK_TIMES_D if c <= d[-1] * (1 + 1e-9)]
    val = lambda col, c: float(np.interp(np.log(c), np.log(d), t[col].to_numpy()))
    held = d >= FIRST_HELD_S / DAY * (1 - 1e-9)  # the ramp's end differs from B3's step load
    uni_err = float(np.max(np.abs(t["creep_coefficient_uniform"] - t["b3_creep_coefficient"])[held]))
    end = d[-1]
    lines = [
        "# Creep of a lattice prism under sustained compression",
        "",
        "![compliance and creep coefficient](creep.png)",
        "",
        f"*Macroscopic compliance (gauge strain over the held stress) and creep coefficient of the Dilger "
        f"prism (size `{size}`, seed {seed}, law `{law}`, the paper's parameter set) loaded at {age:g} days to {fraction:g} of its strength "
        f"({result['strength_MPa']:.2f} MPa, measured with the same law at {STRENGTH_RATE:g}/s, {result['strength_integrator']}): "
        f"{-result['stress_MPa']:.2f} MPa applied over {RAMP_S:g} s through the rigid top platen and held "
        f"{end:g} days (load-controlled quasi-static equilibrium).  Grey: the strut-level B3 compliance "
        f"(docs/equations.md, Microprestress–Solidification creep) at the lattice's mean aggregate share l_a/l = "
        f"{result['meta']['mean_aggregate_ratio']:.3f}; dashed: the same lattice with every strut at that "
        f"share, where aging linear viscoelasticity makes the lattice's creep coefficient equal the strut's.*",
        "",
        "| days after loading | J lattice (10⁻⁶/MPa) | J uniform | J B3 strut | φ lattice | φ uniform | φ B3 |",
        "|---:|---:|---:|---:|---:|---:|---:|",
        *[
            f"| {c:g} | {val('compliance_per_MPa', c) * 1e6:.3f} | {val('compliance_uniform_per_MPa', c) * 1e6:.3f} "
            f"| {val('b3_compliance_per_MPa', c) * 1e6:.3f} | {val('creep_coefficient', c):.4f} "
            f"| {val('creep_coefficient_uniform', c):.4f} | {val('b3_creep_coefficient', c):.4f} |"
            for c in at
        ],
        "",
        f"φ(t) = J(t)/J({FIRST_HELD_S:g} s) − 1.  **Check:** the uniform-share lattice follows B3's creep "
        f"coefficient to {uni_err:.1e} (max over the held times; the row at the ramp's end differs by the "
        f"ramp).  **Lattice vs strut:** at {end:g} days the "
        f"lattice's φ is {t['creep_coefficient'].iloc[-1]:.3f} against B3's {t['b3_creep_coefficient'].iloc[-1]:.3f} "
        f"({t['creep_coefficient'].iloc[-1] / t['b3_creep_coefficient'].iloc[-1] - 1:+.1%}): struts with more "
        "aggregate (less mortar) creep less and take over load as the others creep.  The absolute compliance "
        "differs from the strut's by the lattice's elastic structure (macroscopic E and Poisson effect).",
        "",
        "The paper reports no lattice creep curve; the comparison is with the strut-level B3 compliance only.",
        "",
        f"Runs: {len(result['records'])} ({result['computed']} computed now, the rest from the cache); cache "
        f"{result['cache_bytes'] / 1e6:.1f} MB; wall time {result['wall_time_s']:.0f} s.",
        "",
        f"Versions: `{json.dumps(versions())}`",
        "",
    ]
    (out / "report.md").write_text("\n".join(lines))
