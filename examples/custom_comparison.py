"""A model-comparison script from the public API: the same cyclic tension-shear history
with three laws, one table of peaks and dissipated work, one overlay figure.

Copy it and swap a law, a direction or a parameter.

    python examples/custom_comparison.py [--out custom]
"""

import argparse
from pathlib import Path

import materials
from cslbench import SingleStrut, protocols
from cslbench.jobs.compare import Case, comparison_figure, run_cases


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="custom")
    args = ap.parse_args(argv)
    ps = materials.load_parameters()
    # a weaker, more rate-sensitive variant, from the same file with two overrides
    variant = materials.load_parameters(**{"csl.sigma_t": 4.5, "csl.c1": 0.1})
    pr = protocols.cyclic("tension-shear", 1e-3, [1e-4, 2e-4, 4e-4], unload_to=2e-5, alpha=ps.csl.alpha)
    cases = [
        Case("csl", materials.CSL(ps.csl), "tension-shear", 1e-3, pr),
        Case("csl-rate", materials.RateCSL(ps.csl), "tension-shear", 1e-3, pr),
        Case("csl-rate (variant)", materials.RateCSL(variant.csl), "tension-shear", 1e-3, pr),
    ]
    curves, summary, _ = run_cases(cases, SingleStrut())
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    summary.to_csv(out / "summary.csv", index=False)
    comparison_figure(curves, summary, ps.csl, 10.0, out / "comparison.png")
    print(summary[["label", "peak_effective_stress_MPa", "work_density_MPa"]].to_string(index=False))
    print(f"wrote {out / 'summary.csv'}, {out / 'comparison.png'}")


if __name__ == "__main__":
    main()
