"""Fracture of the Dilger prism in compression and tension at Dilger's three strain rates.

    python docs/results/prism_fracture.py --out DIR            # quick: a scaled-down prism, one rate
    python docs/results/prism_fracture.py --full --out DIR     # the paper's prism: 3 rates x 2 modes (~1.5 h)

Each run goes to half the peak on the descending branch with the rate-dependent CSL law.
Without inertia (``stepped``: ``SteppedRelaxation``, equilibrium at every load step with the
law at that step's rate, the strain steps of ``cslbench.studies.dif.STATIC``) at every rate;
with inertia (``explicit``) at 0.2/s, the rate where inertia could matter, to measure how
much it does; a second seed at 3.3e-3/s for the scatter.  A stepped run whose step fails the
acceptance after its cut-backs keeps the rows before it; the table's ``end_fraction_of_peak``
and ``stopped`` say so.  Writes DIR/fracture.csv (strength, E, strain at peak per run, and the
difference from the paper's ≈ 22 MPa design strength), DIR/fracture.png and each run's own
directory.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import pandas as pd

from cslbench.jobs import lattice_run
from cslbench.studies.dif import STATIC
from integrators import ConvergenceError

PAPER_DESIGN_STRENGTH_MPA = 22.0
"""Quasi-static design (compressive) strength of the paper's concrete, MPa (§6)."""
RATES = (3.3e-5, 3.3e-3, 0.2)
"""Dilger's nominal strain rates, 1/s."""
MAX_STRAIN = {"compression": 6e-3, "tension": 5e-4}
STATIC_INTEGRATOR = "stepped-relaxation"
"""The inertia-free integrator (the DIF study's default, with its load steps)."""


def summary(df: pd.DataFrame, sign: float) -> dict:
    """Peak |σ_A| (MPa), strain at peak, and E: the secant of σ_A vs gauge strain between
    10 % and 40 % of the peak on the ascending branch (MPa)."""
    a, e = sign * df["sigma_A_MPa"].to_numpy(), sign * df["gauge_strain"].to_numpy()
    k = int(np.argmax(a))
    up = slice(0, k + 1)
    lo, hi = np.interp([0.1 * a[k], 0.4 * a[k]], a[up], e[up])
    return {
        "strength_MPa": a[k],
        "strain_at_peak": e[k],
        "E_MPa": 0.3 * a[k] / (hi - lo),
        "end_fraction_of_peak": a[-1] / a[k],
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True)
    ap.add_argument("--full", action="store_true", help="the paper's prism, all rates and modes")
    ap.add_argument("--modes", nargs="+", default=None, choices=["compression", "tension"])
    args = ap.parse_args(argv)
    out = Path(args.out)
    if args.full:
        scale = 1.0
        qs = STATIC_INTEGRATOR
        runs = [(m, r, qs, 0) for m in ("compression", "tension") for r in RATES]
        runs += [(m, 0.2, "explicit", 0) for m in ("compression", "tension")]
        runs += [(m, 3.3e-3, qs, 1) for m in ("compression", "tension")]
    else:
        scale = 0.15
        runs = [("tension", 3.3e-3, STATIC_INTEGRATOR, 0)]
    if args.modes:
        runs = [r for r in runs if r[0] in args.modes]
    rows, curves = [], []
    for mode, rate, integ, seed in runs:
        t0 = time.perf_counter()
        name = f"{mode}_{rate:g}_{integ}_seed{seed}"
        steps = STATIC[integ]["steps"][mode] if integ == "stepped-relaxation" else 200
        try:
            res, stopped = (
                lattice_run(
                    specimen="prism",
                    mode=mode,
                    rate=rate,
                    integrator=integ,
                    seed=seed,
                    particles_scale=scale,
                    max_strain=MAX_STRAIN[mode],
                    stop_fraction=0.5,
                    steps=steps,
                    snapshots=3,
                    out=out / name,
                ),
                "",
            )
        except ConvergenceError as err:  # the rows up to the step that failed are the run's result
            res, stopped = err.result, str(err).split(":")[0]
        sign = -1.0 if mode == "compression" else 1.0
        row = {
            "mode": mode,
            "rate_per_s": rate,
            "integrator": integ,
            "seed": seed,
            **summary(res.data, sign),
            "wall_s": time.perf_counter() - t0,
            "stopped": stopped,
        }
        rows.append(row)
        curves.append((name, sign * res.data["gauge_strain"], sign * res.data["sigma_A_MPa"]))
        print(
            f"{name:<40} peak {row['strength_MPa']:7.3f} MPa at {row['strain_at_peak']:.3e}, E {row['E_MPa']:8.0f} "
            f"MPa, ended at {row['end_fraction_of_peak']:.2f} of peak, {row['wall_s']:.0f} s {stopped}",
            flush=True,
        )
    table = pd.DataFrame(rows)
    comp = table["mode"] == "compression"
    table["vs_paper_22MPa"] = np.where(comp, table["strength_MPa"] / PAPER_DESIGN_STRENGTH_MPA - 1.0, np.nan)
    table.to_csv(out / "fracture.csv", index=False, float_format="%.6g")
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4), constrained_layout=True)
    for name, e, s in curves:
        ax = axes[0] if name.startswith("compression") else axes[1]
        ax.plot(e * 1e3, s, label=name.replace("_", " "))
    for ax, title in zip(axes, ("compression", "tension")):
        ax.set_xlabel("|gauge strain| (‰)")
        ax.set_ylabel("|σ_A| (MPa)")
        ax.set_title(f"prism {title}, csl-rate")
        ax.grid(alpha=0.3)
        if ax.lines:
            ax.legend(fontsize=7)
    axes[0].axhline(PAPER_DESIGN_STRENGTH_MPA, color="k", ls=":", lw=1)
    fig.savefig(out / "fracture.png", dpi=120)
    print(table.to_string(index=False))
    return table


if __name__ == "__main__":
    main()
