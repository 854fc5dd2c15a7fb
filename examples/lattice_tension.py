"""Teaching example: a small lattice prism of the Dilger mix pulled apart with inertia, to
half of its peak on the descending branch, in well under a minute.

Builds a 40 x 40 x 80 mm lattice (about 270 particles), loads it at a nominal strain rate of
2/s with the rate-dependent CSL law and explicit dynamics, and plots σ_A (driven end) and σ_R
(fixed end) against the gauge strain, with the energy balance.

    python examples/lattice_tension.py [--out lattice_tension.png]
"""

import argparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import materials
from cslbench.lattice import MixDesign, Shape, build_lattice
from cslbench.protocols.lattice import uniaxial
from cslbench.specimens import LatticeSpecimen
from integrators import ExplicitDynamics
from integrators.explicit import ENERGIES


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="lattice_tension.png")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    data = build_lattice(Shape((40.0, 40.0, 80.0)), MixDesign.from_toml(), seed=args.seed)
    spec = LatticeSpecimen.from_data(data)
    law = materials.RateCSL(materials.load_parameters().csl)
    rate, end_strain = 2.0, 6e-4
    loading = uniaxial(data, rate, end_strain / rate, gauge=40.0, ramp=0.1 * end_strain / rate, stop_fraction=0.5)
    out = ExplicitDynamics(record_every=10).integrate(spec, law, loading)
    k = int(np.argmax(out["sigma_A_MPa"]))
    print(
        f"{data.n_aggregate} particles, {len(data.ends)} struts, dt = {out['dt_s']:.3g} s; peak sigma_A = "
        f"{out['sigma_A_MPa'][k]:.3f} MPa at gauge strain {out['gauge_strain'][k]:.3g}; stopped at "
        f"{out['sigma_A_MPa'][-1]:.3f} MPa"
    )
    W = out["external_work_Nmm"]
    stored = sum(out[k] for k in ENERGIES[1:])
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(11, 4), constrained_layout=True)
    ax.plot(out["gauge_strain"] * 1e3, out["sigma_A_MPa"], label="σ_A (driven end)")
    ax.plot(out["gauge_strain"] * 1e3, out["sigma_R_MPa"], "--", label="σ_R (fixed end)")
    ax.set_xlabel("gauge strain (‰)")
    ax.set_ylabel("nominal stress (MPa)")
    ax.legend()
    t = out["time_s"] * 1e6
    for key in ENERGIES[:4]:
        ax2.plot(t, out[key], label=key.replace("_Nmm", "").replace("_", " "))
    ax2.plot(t, stored, ":", color="k", label="elastic + kinetic + dissipated")
    ax2.set_xlabel("time (µs)")
    ax2.set_ylabel("energy (N·mm)")
    ax2.legend(fontsize=8)
    for a in (ax, ax2):
        a.grid(alpha=0.3)
    fig.savefig(args.out, dpi=120)
    print(
        f"energy balance error at the end: {abs(W[-1] - stored[-1]) / W[-1]:.2e} of the external work; wrote {args.out}"
    )


if __name__ == "__main__":
    main()
