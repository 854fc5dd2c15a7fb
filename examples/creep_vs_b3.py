"""Creep of one strut under a constant normal stress, loaded at 7, 28 and 365 days, with
the full MS law (exponential algorithm), against the strut-level B3 compliance.

    python examples/creep_vs_b3.py [--out creep_vs_b3.png]
"""

import argparse

import numpy as np

from cslbench.jobs.strut_creep import compliance_figure, creep_test


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="creep_vs_b3.png")
    args = ap.parse_args(argv)
    results = []
    for t0 in (7.0, 28.0, 365.0):
        r = creep_test("ms", stress_MPa=2.0, age_days=t0, duration_days=1e4)
        err = np.max(np.abs(r.data["compliance_per_MPa"] / r.data["b3_compliance_per_MPa"] - 1))
        print(
            f"t0 = {t0:5g} d: compliance at 1e4 d {r.data['compliance_per_MPa'].iloc[-1]:.4e} /MPa, "
            f"max deviation from B3 over 1e-6..1e4 d: {100 * err:.3f} %"
        )
        results.append(r)
    fig = compliance_figure(results)
    for r in results[1:]:
        fig.axes[0].semilogx(
            r.data["time_after_loading_d"], r.data["b3_compliance_per_MPa"] * 1e6, color="0.2", lw=3, alpha=0.35
        )
    fig.savefig(args.out, dpi=120)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
