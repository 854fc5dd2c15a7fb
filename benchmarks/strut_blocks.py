"""What splitting the struts into blocks is worth in an explicit lattice step.

    python benchmarks/strut_blocks.py [--particles 20000] [--blocks 1 2 4 8] [--steps 20]
                                      [--calls 30] [--seed 0] [--json FILE]

XLA's CPU backend runs each fused operation on one thread; ``integrators.blocks`` splits the
struts so that the step has independent chains of operations for its threads.  For each block
count, one ``--steps``-step chunk of ``ExplicitDynamics(blocks=k)`` (``lattice_step.chunk_call``,
the benchmark's cube pulled at 1/s) is compiled; then the counts take turns, one call each,
``--calls`` times, all in one process, so that the machine's drift (tens of per cent within an
hour on this project's shared 2-core machine) reaches all of them alike.  Reported per count:
the fastest and the median call (ms/step), their ratios to one block, and the largest
difference of the final displacements from one block's (rounding: only the order of each
particle's force sum changes).
"""

from __future__ import annotations

import argparse
import functools
import json
import sys
import time
from pathlib import Path

import equinox as eqx
import jax
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from lattice_step import chunk_call, cube, device_name, explicit_dt  # noqa: E402

import integrators.explicit as explicit  # noqa: E402
import materials  # noqa: E402
from cslbench.lattice import LatticeSpecimen  # noqa: E402


def alternate_calls(runs, finals, calls, steps):
    """Time the compiled chunks ``runs`` (key -> run) in turn, one call each, ``calls`` times, so
    that the machine's drift reaches all alike; one row per key (in order): fastest and median
    s/step, their ratios to the first key, and the largest difference of ``finals`` (key -> final
    displacements) from the first key's, relative to its largest."""
    times = {k: [] for k in runs}
    for _ in range(calls):
        for k, run in runs.items():
            t = time.perf_counter()
            run()
            times[k].append((time.perf_counter() - t) / steps)
    ref = next(iter(runs))
    rows = []
    for k in runs:
        a = np.asarray(times[k])
        rows.append({"fastest_s_per_step": float(a.min()), "median_s_per_step": float(np.median(a)),
                     "speedup_fastest": float(np.min(times[ref]) / a.min()),
                     "speedup_median": float(np.median(times[ref]) / np.median(a)),
                     "q_difference": float(np.abs(finals[k] - finals[ref]).max() / np.abs(finals[ref]).max())})
    return rows


def traced_forms(spec, law, data, dt, steps, blocks, forms):
    """(runs, finals) for ``alternate_calls``: for each name -> context manager factory of
    ``forms``, one ``steps``-step explicit chunk (``lattice_step.chunk_call``) traced while that
    context is active, and its final displacements.  Each form gets a fresh jit wrapper of
    ``integrators.explicit._chunk``: JAX caches traces per function, and a context that swaps
    module functions acts at trace time."""
    orig, runs, finals = explicit._chunk, {}, {}
    raw = orig.__wrapped__
    for name, form in forms.items():
        explicit._chunk = eqx.filter_jit(lambda *a, **k: raw(*a, **k))
        try:
            with form():
                run, chunk, args = chunk_call(spec, law, data, dt, steps, blocks)
                finals[name] = np.asarray(jax.block_until_ready(chunk(*args))[0][1])
        finally:
            explicit._chunk = orig
        runs[name] = run
    return runs, finals


def compare_forms(names, form, particles=20_000, steps=20, calls=20, blocks=None, seed=0):
    """The record of a form benchmark: the benchmark's cube of about ``particles`` pulled at
    1/s with the rate-dependent CSL law, one chunk traced under ``form(name)`` (a context
    manager factory) for each of ``names`` (``traced_forms``), timed by ``alternate_calls``;
    one row per form, in order, the first the reference."""
    law = materials.RateCSL(materials.load_parameters().csl)
    data = cube(particles, seed)
    spec = LatticeSpecimen.from_data(data)
    dt = explicit_dt(spec, law, data)
    runs, finals = traced_forms(spec, law, data, dt, steps, blocks, {k: functools.partial(form, k) for k in names})
    rows = [{"form": k, **r} for k, r in zip(names, alternate_calls(runs, finals, calls, steps))]
    return {"particles": int(data.n_aggregate), "struts": int(len(data.ends)), "steps": steps, "calls": calls,
            "blocks": blocks, "device": device_name(), "rows": rows}


def forms_main(doc, compare, argv=None, report=None):
    """The command line of a form benchmark (``angle_forms.py``, ``frame_products.py``):
    ``--particles --steps --calls --blocks --seed --json``; runs ``compare(particles, steps,
    calls, blocks, seed)``, prints its rows (one per form) and then ``report(rec)`` if given,
    writes the record to ``--json`` and returns it."""
    ap = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--particles", type=int, default=20_000)
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--calls", type=int, default=20)
    ap.add_argument("--blocks", type=int, default=None)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    for name in ("particles", "steps", "calls"):
        if getattr(args, name) < 1:
            ap.error(f"--{name} = {getattr(args, name)} must be >= 1")
    rec = compare(args.particles, args.steps, args.calls, args.blocks, args.seed)
    print(f"{rec['particles']} particles, {rec['struts']} struts, {rec['device']}, {args.calls} alternating calls "
          f"of {args.steps} steps, blocks {args.blocks or 'auto'}")
    print(f"{'form':>18}{'fastest ms':>12}{'median ms':>11}{'x fastest':>11}{'x median':>10}{'q diff':>10}")
    for r in rec["rows"]:
        print(f"{r['form']:>18}{r['fastest_s_per_step'] * 1e3:>12.2f}{r['median_s_per_step'] * 1e3:>11.2f}"
              f"{r['speedup_fastest']:>11.3f}{r['speedup_median']:>10.3f}{r['q_difference']:>10.1e}")
    if report is not None:
        report(rec)
    if args.json:
        Path(args.json).write_text(json.dumps(rec, indent=2) + "\n")
    return rec


def compare(particles=20_000, blocks=(1, 2, 4, 8), steps=20, calls=30, seed=0):
    law = materials.RateCSL(materials.load_parameters().csl)
    data = cube(particles, seed)
    spec = LatticeSpecimen.from_data(data)
    dt = explicit_dt(spec, law, data)
    runs, finals = {}, {}
    for k in blocks:
        run, chunk, args = chunk_call(spec, law, data, dt, steps, blocks=k)
        finals[k] = np.asarray(jax.block_until_ready(chunk(*args))[0][1])
        runs[k] = run
    rows = [{"blocks": k, **r} for k, r in zip(blocks, alternate_calls(runs, finals, calls, steps))]
    return {"particles": int(data.n_aggregate), "struts": int(len(data.ends)), "steps": steps, "calls": calls,
            "device": device_name(), "rows": rows}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--particles", type=int, default=20_000)
    ap.add_argument("--blocks", type=int, nargs="+", default=[1, 2, 4, 8])
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--calls", type=int, default=30)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    rec = compare(args.particles, tuple(args.blocks), args.steps, args.calls, args.seed)
    print(f"{rec['particles']} particles, {rec['struts']} struts, {rec['device']}, {args.calls} alternating calls "
          f"of {args.steps} steps")
    print(f"{'blocks':>7}{'fastest ms':>12}{'median ms':>11}{'x fastest':>11}{'x median':>10}{'q diff':>10}")
    for r in rec["rows"]:
        print(f"{r['blocks']:>7}{r['fastest_s_per_step'] * 1e3:>12.2f}{r['median_s_per_step'] * 1e3:>11.2f}"
              f"{r['speedup_fastest']:>11.2f}{r['speedup_median']:>10.2f}{r['q_difference']:>10.1e}")
    if args.json:
        Path(args.json).write_text(json.dumps(rec, indent=2) + "\n")
    return rec


if __name__ == "__main__":
    sys.exit(main() and 0)
