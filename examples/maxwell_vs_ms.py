"""How far is the Maxwell simplification (paper §5) from the full MS law it approximates?
For each Dilger loading duration (180 s, 1.8 s, 0.03 s): constant-rate compression of one
strut lasting t_load, Maxwell tangent to the MS compliance at t_load/2 against MS.

    python examples/maxwell_vs_ms.py [--out maxwell_vs_ms.png]
"""

import argparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import cslbench
import materials
from cslbench import protocols
from integrators import StrutControl


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="maxwell_vs_ms.png")
    args = ap.parse_args(argv)
    ps = materials.load_parameters()
    strut = cslbench.SingleStrut()
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(11, 4), constrained_layout=True)
    for t_load in (180.0, 1.8, 0.03):
        pr = protocols.constant_rate("compression", t_load, 1.2e-3, alpha=ps.csl.alpha, strain_step=1e-5)
        ms = cslbench.run(strut, materials.MS.from_parameters(ps, (t_load / 200, t_load)), StrutControl(), pr).data
        mx = cslbench.run(strut, materials.Maxwell.from_ms(ps, t_load), StrutControl(), pr).data
        rel = np.abs(mx["effective_stress_MPa"] - ms["effective_stress_MPa"])[1:] / ms["effective_stress_MPa"][1:]
        e_star, eta = materials.maxwell_equivalent(t_load, ps.ms)
        print(
            f"t_load = {t_load:6g} s: E*_c = {e_star:.0f} MPa, eta*_c = {eta:.3e} MPa s; Maxwell vs MS: "
            f"max {100 * rel.max():.2f} %, mean {100 * rel.mean():.2f} %, at the end {100 * rel.iloc[-1]:.3f} %"
        )
        (line,) = ax.plot(ms["effective_strain"] * 1e3, ms["effective_stress_MPa"], label=f"MS, {t_load:g} s")
        ax.plot(
            mx["effective_strain"] * 1e3,
            mx["effective_stress_MPa"],
            "--",
            color=line.get_color(),
            label=f"Maxwell, {t_load:g} s",
        )
        ax2.semilogy(ms["effective_strain"][1:] * 1e3, 100 * rel, color=line.get_color(), label=f"{t_load:g} s")
    ax.set_xlabel("effective strain (‰)")
    ax.set_ylabel("effective stress (MPa)")
    ax.set_title("constant-rate compression, one strut")
    ax2.set_xlabel("effective strain (‰)")
    ax2.set_ylabel("|Maxwell − MS| / MS (%)")
    ax2.set_title("difference of the simplification")
    for a in (ax, ax2):
        a.grid(alpha=0.3, which="both")
        a.legend(fontsize=8)
    fig.savefig(args.out, dpi=120)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
