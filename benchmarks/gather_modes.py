"""Do XLA's index modes speed up the lattice step's gathers and scatter-adds?

    python benchmarks/gather_modes.py [--json FILE]

Times a 20-step ``lax.scan`` of the bare gather ``u[j]`` and scatter-add
``zeros.at[j].add(t)`` at the 2·10⁴-particle lattice's size (186 137 struts, 20 000
particles, random end indices), float64, with the default index mode and with
``mode="promise_in_bounds"`` and ``"clip"`` (which drop the out-of-bounds handling).
Best of 7 per variant, one run; only ratios within a run mean anything on a shared machine.
"""

from __future__ import annotations

import argparse
import json
import time

import jax
import jax.numpy as jnp
import numpy as np

jax.config.update("jax_enable_x64", True)

MODES = (None, "promise_in_bounds", "clip")


def scan_of(kind, mode, j, p, steps=20):
    def body(c, _):
        u, t = c
        if kind == "gather":
            return (u, u[j] if mode is None else u.at[j].get(mode=mode)), None
        f = jnp.zeros((p, 3))
        f = f.at[j].add(t) if mode is None else f.at[j].add(t, mode=mode)
        return (f + u, t), None

    return jax.jit(lambda c: jax.lax.scan(body, c, None, length=steps)[0])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--particles", type=int, default=20_000)
    ap.add_argument("--struts", type=int, default=186_137)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    rng = np.random.default_rng(0)
    p, n, steps = args.particles, args.struts, 20
    j = jnp.asarray(rng.integers(0, p, n))
    carry = (jnp.asarray(rng.normal(size=(p, 3))), jnp.asarray(rng.normal(size=(n, 3))))
    rows = []
    for kind in ("gather", "scatter-add"):
        for mode in MODES:
            f = scan_of(kind, mode, j, p, steps)
            jax.block_until_ready(f(carry))
            best = np.inf
            for _ in range(7):
                t0 = time.perf_counter()
                jax.block_until_ready(f(carry))
                best = min(best, time.perf_counter() - t0)
            rows.append({"op": kind, "mode": mode or "default", "ms_per_step": 1e3 * best / steps})
            print(f"{kind:<12} {mode or 'default':<18} {rows[-1]['ms_per_step']:.3f} ms", flush=True)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=2)
    return rows


if __name__ == "__main__":
    main()
