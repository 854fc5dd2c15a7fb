"""Time of each lattice-build stage (placement, Delaunay, tessellation, masses) for
about 10³, 10⁴ and 10⁵ particles of the Dilger mix in cubes, with the growth exponent
of each stage fitted over the sizes (time ∝ particles^k).

    python benchmarks/lattice_build.py [--particles 1000 10000 100000] [--json FILE]
"""

from __future__ import annotations

import argparse

import numpy as np
import record
from lattice_step import cube_side

from cslbench.lattice import MixDesign, Shape, build_lattice

STAGES = ("placement", "delaunay", "tessellation", "masses_and_frames")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--particles", type=int, nargs="+", default=[1_000, 10_000, 100_000])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    mix = MixDesign.from_toml()
    records, sizes = [], []
    for n in args.particles:
        side = cube_side(n, mix)
        data = build_lattice(Shape((side, side, side)), mix, seed=args.seed)
        sizes.append(data.n_aggregate)
        for stage in STAGES:
            records.append(
                {
                    "stage": stage,
                    "particles": data.n_aggregate,
                    "seconds": data.timings_s[stage],
                    "struts": int(len(data.ends)),
                    "side_mm": side,
                }
            )
    print(f"{'stage':<20}" + "".join(f"{n:>12}" for n in sizes) + f"{'exponent':>10}")
    for stage in STAGES:
        t = [r["seconds"] for r in records if r["stage"] == stage]
        k = float(np.polyfit(np.log(sizes), np.log(np.maximum(t, 1e-9)), 1)[0]) if len(sizes) > 1 else float("nan")
        for r in records:
            if r["stage"] == stage:
                r["growth_exponent"] = k
        print(f"{stage:<20}" + "".join(f"{v:>11.3f}s" for v in t) + f"{k:>10.2f}")
    if args.json:
        records = record.write(args.json, records)
    return records


if __name__ == "__main__":
    main()
