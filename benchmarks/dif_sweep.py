"""Scale-out of the DIF study: wall time with 1 and 2 local Dask workers (fresh caches),
the scale-out efficiency t1 / (2 t2), and the size of the cache.

    python benchmarks/dif_sweep.py [--mode compression] [--rates 5] [--size small] [--json FILE]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import record

from cslbench.studies import dif_study


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--mode", default="compression", choices=["compression", "tension"])
    ap.add_argument("--rates", type=int, default=5)
    ap.add_argument("--size", default="small", choices=["small", "paper"])
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    records = []
    for w in args.workers:
        with tempfile.TemporaryDirectory() as tmp:
            t = time.perf_counter()
            res = dif_study(mode=args.mode, n_rates=args.rates, size=args.size, workers=w, out=Path(tmp))
            wall = time.perf_counter() - t
            records.append(
                {
                    "workers": w,
                    "wall_s": wall,
                    "runs": len(res["records"]),
                    "failed": len(res["failed"]),
                    "cache_bytes": res["cache_bytes"],
                    "mode": args.mode,
                    "rates": args.rates,
                    "size": args.size,
                }
            )
        print(
            f"workers {w}: {wall:.1f} s for {len(res['records'])} runs, cache {res['cache_bytes'] / 1e6:.2f} MB",
            flush=True,
        )
    base = records[0]["wall_s"] * records[0]["workers"]
    for r in records:
        r["efficiency"] = base / (r["wall_s"] * r["workers"])
        print(f"workers {r['workers']}: scale-out efficiency {r['efficiency']:.2f}")
    if args.json:
        records = record.write(args.json, records)
    return records


if __name__ == "__main__":
    main()
