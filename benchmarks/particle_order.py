"""Does the particle numbering matter? The explicit lattice step (JAX and NumPy) on the cube as
built and with its particles renumbered along a Morton (Z-order) curve, struts sorted by their ends.

    python benchmarks/particle_order.py [--particles 20000] [--rounds 4] [--json FILE]

Both numberings are timed alternately ``--rounds`` times (fastest kept), as in ``lattice_step``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import lattice_step as ls  # noqa: E402

import materials  # noqa: E402
from cslbench.lattice import LatticeSpecimen  # noqa: E402


def morton_codes(positions, bits=10):
    """Z-order codes of (p, 3) positions quantised to 2**bits cells per axis."""
    lo, hi = positions.min(0), positions.max(0)
    q = ((positions - lo) / (hi - lo + 1e-12) * (2**bits - 1)).astype(np.int64)
    code = np.zeros(len(positions), dtype=np.int64)
    for b in range(bits):
        for a in range(3):
            code |= ((q[:, a] >> b) & 1) << (3 * b + a)
    return code


def renumbered(data):
    """``data`` with aggregates and surface nodes each renumbered in Morton order (aggregates stay
    first, as ``LatticeData`` requires) and the struts sorted by (lower end, upper end)."""
    na = data.n_aggregate
    code = morton_codes(data.positions)
    perm = np.concatenate([np.argsort(code[:na], kind="stable"), na + np.argsort(code[na:], kind="stable")])
    inv = np.empty_like(perm)
    inv[perm] = np.arange(len(perm))
    ends = inv[data.ends]
    order = np.lexsort((ends.max(1), ends.min(1)))
    return dataclasses.replace(data, positions=data.positions[perm], diameters=data.diameters[perm],
                               mass=data.mass[perm], inertia=data.inertia[perm], ends=ends[order],
                               length=data.length[order], area=data.area[order], l1=data.l1[order],
                               frames=data.frames[order], centres=data.centres[order])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--particles", type=int, default=20000)
    ap.add_argument("--rounds", type=int, default=4)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    data = ls.cube(args.particles)
    p = materials.load_parameters()
    law = materials.RateCSL(p.csl)
    cases = {}
    for name, d in (("as built", data), ("morton", renumbered(data))):
        spec = LatticeSpecimen.from_data(d)
        dt = ls.explicit_dt(spec, law, d)
        run = ls.chunk_call(spec, law, d, dt, args.steps)[0]
        run()  # compile
        cases[name] = (run, d, ls.pull(d, 1.0), dt)
    best = {(side, name): np.inf for name in cases for side in ("jax", "numpy")}
    for _ in range(args.rounds):
        for name, (run, d, load, dt) in cases.items():
            best["jax", name] = min(best["jax", name], ls.jax_step_time(run, args.steps, repeats=2))
            best["numpy", name] = min(best["numpy", name], ls.numpy_step_time(d, load, p.csl, dt, 20))
    print(f"{'numbering':<10}{'JAX s/step':>12}{'NumPy s/step':>14}")
    records = []
    for name in cases:
        print(f"{name:<10}{best['jax', name]:>12.3e}{best['numpy', name]:>14.3e}")
        records.append({"numbering": name, "particles": data.n_particles, "struts": len(data.ends),
                        "jax_s_per_step": best["jax", name], "numpy_s_per_step": best["numpy", name],
                        "device": ls.device_name()})
    if args.json:
        Path(args.json).write_text(json.dumps(records, indent=2) + "\n")
    return records


if __name__ == "__main__":
    main()
