"""Cost of the creep laws: strut steps per second of Maxwell, MS (exponential algorithm)
and MS (diffrax kernels), jit-compiled, float64, and a 10⁴-day creep history of one strut
with each MS solver; all in one run, with ratios to Maxwell.

    python benchmarks/creep_laws.py [--sizes 1000 100000] [--json FILE]

One "strut step" is one law update of one strut (a batch of random struts in all
directions, part-way into loading, a 60 s step at age 28 days).  The MS kernels are
shared by all struts, so the diffrax solver's cost is amortised over the batch.
"""

from __future__ import annotations

import argparse
import time

import jax
import jax.numpy as jnp
import record
from strut_laws import _time, random_batch

import cslbench
import materials
from cslbench import protocols
from integrators import StrutControl

DAY = 86400.0


def laws(ps):
    return {
        ("maxwell", "exact"): materials.Maxwell.from_ms(ps, 180.0),
        ("ms", "exponential"): materials.MS.from_parameters(ps, (1.0, 1e4 * DAY), solver="exponential"),
        ("ms", "diffrax"): materials.MS.from_parameters(ps, (1.0, 1e4 * DAY), solver="diffrax"),
    }


def bench_batch(key, law, n):
    struts, old, new = random_batch(n)
    old, new = 0.3 * old, 0.3 * new  # mostly pre-peak: creep matters there
    state = law.init_state(struts)
    _, state = law.update(state, jnp.asarray(old), 60.0, 60.0, struts)
    step = jax.jit(lambda st, e: law.update(st, e, 120.0, 60.0, struts))
    e = jnp.asarray(new)
    sec = _time(lambda: jax.block_until_ready(step(state, e)), min_repeats=3, min_seconds=0.3)
    return {"law": key[0], "solver": key[1], "struts": n, "strut_steps_per_s": n / sec}


def bench_history(key, ps, per_decade=20):
    pr = protocols.creep(2.0, 1e4 * DAY, per_decade=per_decade)
    law = cslbench.registry.build_law(key[0], ps, pr, solver=key[1])
    strut = cslbench.SingleStrut()
    cslbench.run(strut, law, StrutControl(), pr)  # compile
    t = time.perf_counter()
    res = cslbench.run(strut, law, StrutControl(), pr)
    sec = time.perf_counter() - t
    return {
        "law": key[0],
        "solver": key[1],
        "struts": 1,
        "history": "creep 1e4 days",
        "steps": pr.n_steps,
        "wall_s": sec,
        "strut_steps_per_s": pr.n_steps / sec,
        "final_compliance_per_MPa": float(res.data["strain_N"].iloc[-1] / 2.0),
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", type=int, nargs="+", default=[1_000, 100_000])
    ap.add_argument("--per-decade", type=int, default=20, help="steps per decade of the creep history")
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    ps = materials.load_parameters()
    records = [bench_batch(k, law, n) for n in args.sizes for k, law in laws(ps).items()]
    records += [bench_history(k, ps, args.per_decade) for k in [("ms", "exponential"), ("ms", "diffrax")]]
    base = {r["struts"]: r["strut_steps_per_s"] for r in records if r["law"] == "maxwell"}
    print(f"{'law':<8}{'solver':<13}{'struts':>8}{'steps/s':>12}{'vs maxwell':>12}")
    for r in records:
        ratio = r["strut_steps_per_s"] / base[r["struts"]] if r["struts"] in base else float("nan")
        r["ratio_to_maxwell"] = ratio
        extra = f"  ({r['history']}: {r['steps']} steps, {r['wall_s']:.2f} s)" if "history" in r else ""
        print(f"{r['law']:<8}{r['solver']:<13}{r['struts']:>8}{r['strut_steps_per_s']:>12.3e}{ratio:>12.3f}{extra}")
    if args.json:
        records = record.write(args.json, records)
    return records


if __name__ == "__main__":
    main()
