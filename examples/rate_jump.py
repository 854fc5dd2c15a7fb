"""Rate jump at strut level: a 1000x faster loading on the descending branch turns
softening back into hardening (the strut-level root of the seed paper's notched-specimen
experiment), while a 1000x slower one drops the stress onto the slow curve.

    python examples/rate_jump.py [--out rate_jump.png]
"""

import argparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

import cslbench
import materials
from cslbench import protocols
from integrators import StrutControl


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="rate_jump.png")
    args = ap.parse_args(argv)

    ps = materials.load_parameters()
    law = materials.RateCSL(ps.csl)
    strut = cslbench.SingleStrut()
    kw = dict(max_strain=1.5e-3, alpha=ps.csl.alpha, strain_step=1e-6)
    cases = {
        "1e-5/s": protocols.monotonic("tension", 1e-5, **kw),
        "1e-2/s": protocols.monotonic("tension", 1e-2, **kw),
        "1e-5 -> 1e-2/s at 2e-4": protocols.rate_jump("tension", 1e-5, 1000.0, 2e-4, **kw),
        "1e-2 -> 1e-5/s at 2e-4": protocols.rate_jump("tension", 1e-2, 1e-3, 2e-4, **kw),
    }
    fig, ax = plt.subplots(figsize=(6, 4), constrained_layout=True)
    # the two constant-rate references, each a style of its own so that the legend tells them apart
    reference = {"1e-5/s": ("--", "0.35"), "1e-2/s": (":", "0.6")}
    for label, pr in cases.items():
        df = cslbench.run(strut, law, StrutControl(), pr).data
        jump = "->" in label
        style, color = reference.get(label, ("-", None))
        ax.plot(
            df["strain_N"] * 1e3,
            df["stress_N_MPa"],
            style,
            lw=1.2 if jump else 2.2,
            color=color,
            zorder=1 if not jump else 2,
            label=label,
        )
        print(f"{label:>24}: peak {df['stress_N_MPa'].max():.3f} MPa")
    ax.set_xlabel("ε_N (‰)")
    ax.set_ylabel("σ_N (MPa)")
    ax.set_title("rate-dependent CSL strut, pure tension")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.savefig(args.out, dpi=120)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
