"""Relaxation of one strut held at a constant normal strain: full MS law (aging, log-time
relaxation over 1000 days) and the Maxwell law (an exact exponential of time constant τ).

    python examples/relaxation.py [--out relaxation.png]
"""

import argparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

import cslbench
import materials
from cslbench import protocols
from integrators import StrutControl

DAY = 86400.0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="relaxation.png")
    args = ap.parse_args(argv)
    ps = materials.load_parameters()
    strut = cslbench.SingleStrut()
    pr = protocols.relaxation(2e-5, 1e3 * DAY, per_decade=10)
    ms = cslbench.run(
        strut, materials.MS.from_parameters(ps, (protocols.DEFAULT_CREEP_START_S, 1e3 * DAY)), StrutControl(), pr
    ).data.iloc[1:]
    mx_law = materials.Maxwell.from_ms(ps, 180.0)
    mx = cslbench.run(strut, mx_law, StrutControl(), pr).data.iloc[1:]
    tau = float(mx_law.modulus_and_time(strut.struts)[1][0])
    fig, ax = plt.subplots(figsize=(6.4, 4.2), constrained_layout=True)
    ax.semilogx(ms["time_s"] / DAY, ms["stress_N_MPa"], label="MS (t0 = 28 d)")
    ax.semilogx(mx["time_s"] / DAY, mx["stress_N_MPa"], "--", label=f"Maxwell (180 s), τ = {tau / DAY:.3g} d")
    ax.set_xlabel("time after loading (days)")
    ax.set_ylabel("σ_N (MPa) at ε_N = 2e-5")
    ax.grid(alpha=0.3, which="both")
    ax.legend()
    fig.savefig(args.out, dpi=120)
    print(
        f"MS: {ms['stress_N_MPa'].iloc[0]:.3f} -> {ms['stress_N_MPa'].iloc[-1]:.3f} MPa over 1000 days; "
        f"Maxwell tau = {tau:.4g} s; wrote {args.out}"
    )


if __name__ == "__main__":
    main()
