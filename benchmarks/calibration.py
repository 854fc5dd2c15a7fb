"""What a calibration costs at 0.15 scale (the Dilger prism, ~900 particles, compression at
the quasi-static rate to 80 % past the peak): a forward run of each inertia-free integrator and
the same run with the derivatives along p = 3 parameters (forward-mode JAX through every chunk
or load step), their ratio (goal <= 1 + p), and, with ``--whole``, a whole 3-parameter
calibration against the paper's targets of ``dilger-calibrated`` (free G_s, G_t, c0 from
``cusatis2011-si``; the shipped set frees four, docs/calibration.md) (goal <= 15 min on 2 cores).

    python benchmarks/calibration.py [--particles-scale 0.15] [--whole] [--json FILE]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from importlib import resources

import record

from cslbench.calibration import calibrate
from cslbench.jobs.lattice import lattice_run

FREE = ("csl.E_a", "csl.G_s", "csl.c0")
RUN = {"specimen": "prism", "mode": "compression", "rate": 3.3e-5, "stop_fraction": 0.8, "snapshots": 0}


def _timed(**kw) -> float:
    start = time.perf_counter()
    lattice_run(params="cusatis2011-si", **RUN, **kw)
    return time.perf_counter() - start


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--particles-scale", type=float, default=0.15)
    ap.add_argument("--whole", action="store_true", help="also time the whole calibration (about 15 min)")
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    s = args.particles_scale
    records = []
    for integrator in ("dynamic-relaxation", "stepped-relaxation"):
        # a first run of each kind compiles; the timed ones reuse the compiled steps
        _timed(integrator=integrator, particles_scale=s)
        _timed(integrator=integrator, particles_scale=s, differentiate=FREE)
        forward = _timed(integrator=integrator, particles_scale=s)
        jac = _timed(integrator=integrator, particles_scale=s, differentiate=FREE)
        records += [
            {"case": f"forward, {integrator}", "particles_scale": s, "seconds": forward},
            {
                "case": f"forward + Jacobian (p = {len(FREE)}), {integrator}",
                "particles_scale": s,
                "seconds": jac,
                "ratio_to_forward": jac / forward,
                "goal_ratio": 1 + len(FREE),
            },
        ]
    if args.whole:
        targets = resources.files("materials").joinpath("data", "dilger-calibrated", "targets.toml")
        with tempfile.TemporaryDirectory() as out:
            start = time.perf_counter()
            res = calibrate(
                targets=str(targets),
                free=("csl.G_s", "csl.c0", "csl.G_t"),
                particles_scale=s,
                params="cusatis2011-si",
                max_iter=12,
                out=out,
            )
            records.append(
                {
                    "case": "whole calibration, dilger targets, p = 3",
                    "particles_scale": s,
                    "seconds": time.perf_counter() - start,
                    "evaluations": len(res["evaluations"]),
                    "stop": res["reason"],
                    "goal_seconds": 900,
                }
            )
    print(f"{'case':<52}{'seconds':>10}{'ratio':>8}")
    for r in records:
        print(f"{r['case']:<52}{r['seconds']:>10.1f}{r.get('ratio_to_forward', float('nan')):>8.2f}")
    if args.json:
        records = record.write(args.json, records)
    return records


if __name__ == "__main__":
    main()
