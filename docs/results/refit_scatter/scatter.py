"""The refit's targets at one seed against the next seed and against a change of σ_s
(docs/known-issues.md, "At one seed the targets scatter more than the fit's steps move them").

The runs, each with the calibration's own settings for its target (the start set
``dilger-calibrated``, ``quasistatic``), into DIR/NAME:

    P="cslbench lattice run --specimen prism --mode compression --rate 3.3e-5 --params dilger-calibrated \
       --integrator quasistatic --particles-scale 0.15 --max-strain 5e-3 --stop-post-peak 0.8 --snapshots 0"
    N="cslbench lattice run --specimen notched --mode tension --rate 1e-6 --platen hinged --control opening \
       --params dilger-calibrated --integrator quasistatic --particles-scale 0.3 --max-strain 1e-2 \
       --stop-post-peak 0.01 --snapshots 0"
    for s in 0 1 2; do $P --seed $s --out DIR/prism_seed$s; done
    for s in 0 1; do $N --seed $s --out DIR/notched_seed$s; done
    for t in prism notched; do
        [ $t = prism ] && C=$P || C=$N
        $C --seed 0 --set csl.sigma_s=16.26552174414124 --out DIR/${t}_sigma_s_1.05
        $C --seed 0 --set csl.sigma_s=12.392778471726658 --out DIR/${t}_sigma_s_0.8
    done

Then ``python docs/results/refit_scatter/scatter.py DIR`` measures each run as the calibration
does (``cslbench.calibration.quantities.measure``) and writes scatter.csv and scatter.png
beside this script.  A missing folder is left out.
"""

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from cslbench.calibration.quantities import COLUMNS, RunRows, measure  # noqa: E402
from cslbench.specimens import Notched, Prism  # noqa: E402

RUNS = {
    "prism": ("seed0", "seed1", "seed2", "sigma_s_1.05", "sigma_s_0.8"),
    "notched": ("seed0", "seed1", "sigma_s_1.05", "sigma_s_0.8"),
}
SHAPES = {"prism": Prism().scaled(0.15), "notched": Notched().scaled(0.3)}
QUANTITY = {"prism": ("strength", "f_c (MPa)"), "notched": ("work_of_fracture_N_per_m", "W (N/m)")}


def main(root: Path) -> None:
    here = Path(__file__).resolve().parent
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    table = []
    for ax, (specimen, names) in zip(axes, RUNS.items()):
        shape, (quantity, label) = SHAPES[specimen], QUANTITY[specimen]
        for name in names:
            folder = root / f"{specimen}_{name}"
            if not (folder / "results.csv").is_file():
                continue
            data = pd.read_csv(folder / "results.csv")
            cols = {k: data[k].to_numpy() for k in COLUMNS if k in data}
            rows = RunRows(
                cols, None, shape.loaded_area_mm2, shape.gauge_mm, getattr(shape, "ligament_area_mm2", np.nan)
            )
            value = measure(quantity, [rows])[0]
            table.append({"specimen": specimen, "run": name, "quantity": quantity, "value": value})
            load = np.abs(cols["sigma_A_MPa"])
            if specimen == "prism":
                ax.plot(1e3 * np.abs(cols["gauge_strain"]), load, label=f"{name}: {value:.2f} MPa")
            else:  # load (N) against the opening over the gauge (µm)
                ax.plot(1e3 * shape.gauge_mm * cols["gauge_strain"], load * shape.loaded_area_mm2,
                        label=f"{name}: {value:.1f} N/m")  # fmt: skip
        ax.set_title(f"{specimen}: {label}")
        ax.legend(fontsize=8)
    axes[0].set(xlabel="gauge strain (1e-3)", ylabel="|σ_A| (MPa)", xlim=(0.8, None), ylim=(15, None))
    axes[1].set(xlabel="opening over the gauge (µm)", ylabel="load (N)", xlim=(0, 60))
    fig.tight_layout()
    fig.savefig(here / "scatter.png", dpi=110)
    pd.DataFrame(table).to_csv(here / "scatter.csv", index=False)
    print(pd.DataFrame(table).to_string(index=False))


if __name__ == "__main__":
    main(Path(sys.argv[1]))
