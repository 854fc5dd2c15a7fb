"""Strut updates per second of each law, JAX (jit, float64) against plain NumPy.

    python benchmarks/strut_laws.py [--sizes 1000 100000 1000000] [--json FILE]

For each law and size: a batch of random struts (4-16 mm particles, all loading
directions, a state part-way into softening) is updated once per call; the time
per call is the median over repeats (at least 5, at least ~0.4 s), after a warm-up
call that compiles.  Both implementations compute the same step (a test checks
they agree), so the ratio is a like-for-like speed-up measured in one run.
"""

from __future__ import annotations

import argparse
import platform
import time

import jax
import jax.numpy as jnp
import numpy as np
import numpy_laws
import record

import materials
from cslbench import registry


def random_batch(n, seed=0):
    """Geometry, an old strain/stress state and a new strain for ``n`` struts."""
    rng = np.random.default_rng(seed)
    d1, d2 = rng.uniform(4, 16, n), rng.uniform(4, 16, n)
    l_a = 0.5 * (d1 + d2)
    l = l_a * rng.uniform(1.05, 1.6, n)
    struts = materials.StrutGeometry.from_diameters(l, d1, d2)
    direction = rng.normal(size=(n, 3))
    direction /= np.linalg.norm(direction, axis=1)[:, None]
    old = direction * rng.uniform(0, 4e-4, n)[:, None]
    new = old + rng.normal(scale=2e-5, size=(n, 3))
    return struts, old, new


def _time(fn, min_repeats=5, min_seconds=0.4):
    fn()  # warm-up (and compile)
    times = []
    start = time.perf_counter()
    while len(times) < min_repeats or time.perf_counter() - start < min_seconds:
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return float(np.median(times))


def bench(law_name, n, params):
    struts, old, new = random_batch(n)
    l, l_a, l_c = (np.asarray(a) for a in (struts.l, struts.l_a, struts.l_c))
    dt = 1e-2
    law = registry.laws.get(law_name)(params)
    state = law.init_state(struts)
    if law_name != "elastic":
        _, state = law.update(state, jnp.asarray(old), 0.0, dt, struts)
        sigma_old = np.asarray(state.sigma)
    new_j = jnp.asarray(new)
    step = jax.jit(lambda st, e: law.update(st, e, 0.0, dt, struts))
    jax_s = _time(lambda: jax.block_until_ready(step(state, new_j)))
    if law_name == "elastic":
        np_fn = lambda: numpy_laws.elastic(new, l, l_a, l_c, params)
    else:
        rate = law_name == "csl-rate"
        eps_old = numpy_laws.effective(old, params)
        np_fn = lambda: numpy_laws.csl(new, eps_old, sigma_old, dt, l, l_a, l_c, params, rate)
    np_s = _time(np_fn)
    return {
        "law": law_name,
        "struts": n,
        "strut_updates_per_s": n / jax_s,
        "baseline_strut_updates_per_s": n / np_s,
        "speedup": np_s / jax_s,
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", type=int, nargs="+", default=[1_000, 100_000, 1_000_000])
    ap.add_argument("--laws", nargs="+", default=["elastic", "csl", "csl-rate"])
    ap.add_argument("--json", default=None, help="write the records to this JSON file")
    args = ap.parse_args(argv)
    params = materials.load_parameters().csl
    records = [bench(law, n, params) for law in args.laws for n in args.sizes]
    print(f"{'law':<10}{'struts':>10}{'jax upd/s':>14}{'numpy upd/s':>14}{'ratio':>8}")
    for r in records:
        print(
            f"{r['law']:<10}{r['struts']:>10}{r['strut_updates_per_s']:>14.3e}"
            f"{r['baseline_strut_updates_per_s']:>14.3e}{r['speedup']:>8.2f}"
        )
    print(
        f"device: {jax.devices()[0].device_kind}, jax {jax.__version__}, numpy {np.__version__}, "
        f"{platform.processor() or platform.machine()}"
    )
    if args.json:
        records = record.write(args.json, records)
    return records


if __name__ == "__main__":
    main()
