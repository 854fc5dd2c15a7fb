"""Where an explicit lattice step spends its time: XLA's own op timings, per step.

    python benchmarks/lattice_step_profile.py [--particles 20000] [--steps 200] [--law csl-rate]
                                              [--blocks K] [--top 25] [--json FILE]

Builds the same cube as ``lattice_step.py`` (Dilger mix, pulled at 1/s), compiles one chunk of
``--steps`` steps of ``integrators.ExplicitDynamics`` (``lattice_step.chunk_call``; ``--blocks``
strut blocks, default the automatic count, so each block's ops appear once per step), times it,
runs it again under ``jax.profiler`` and prints, for the busiest XLA ops of that chunk, the
thread time per step (ms; ops that XLA splits over threads count once per thread, so the column
can sum to more than the wall time), how often the op ran per step, its output shape and the
JAX operation it came from (from the optimized HLO).  Only the chunk is traced, not the set-up.
Run it with ``taskset -c 0`` to see the single-core costs.
"""

from __future__ import annotations

import argparse
import collections
import glob
import json
import re
import sys
import tempfile
import time
from pathlib import Path

import jax

import materials
from cslbench.lattice import LatticeSpecimen

sys.path.insert(0, str(Path(__file__).resolve().parent))
from lattice_step import chunk_call, cube, explicit_dt  # noqa: E402


def _op_sources(hlo_text: str) -> dict:
    """Instruction name -> (output shape, JAX op name or the HLO opcode) from an optimized
    HLO module's text."""
    out = {}
    for m in re.finditer(r"^\s+(?:ROOT )?%([\w.\-]+) = (\S+) ([\w\-]+)\((.*)$", hlo_text, re.M):
        op = re.search(r'op_name="([^"]+)"', m.group(4))
        out[m.group(1)] = (m.group(2), op.group(1).split("closed_call/")[-1] if op else m.group(3))
    return out


def profile(particles=20_000, steps=200, law_name="csl-rate", seed=0, top=25, blocks=None):
    ps = materials.load_parameters()
    law = materials.LAWS[law_name](ps.csl)
    data = cube(particles, seed)
    spec = LatticeSpecimen.from_data(data)
    dt = explicit_dt(spec, law, data)
    run, chunk, args = chunk_call(spec, law, data, dt, steps, blocks)  # compiled; the same call integrate makes
    t = time.perf_counter()
    run()
    wall = (time.perf_counter() - t) / steps
    with tempfile.TemporaryDirectory() as tmp:
        jax.profiler.start_trace(tmp)
        run()
        jax.profiler.stop_trace()
        trace = sorted(glob.glob(f"{tmp}/**/*.xplane.pb", recursive=True))[-1]
        prof = jax.profiler.ProfileData.from_file(trace)
    hlo = chunk.lower(*args).compile().compiled.as_text()  # equinox wraps jax.stages
    total, count = collections.Counter(), collections.Counter()
    for plane in prof.planes:
        for line in plane.lines:
            if "python" in line.name.lower():
                continue
            for ev in line.events:
                # Python frames ($file:line), the executor's own spans and compilation are not ops
                if ev.name.startswith(("$", "ThunkExecutor")) or "ompile" in ev.name:
                    continue
                total[ev.name] += ev.duration_ns
                count[ev.name] += 1
    sources = _op_sources(hlo)
    rows = [{"op": name, "thread_ms_per_step": ns / 1e6 / steps, "calls_per_step": count[name] / steps,
             "shape": sources.get(name, ("", ""))[0], "from": sources.get(name, ("", ""))[1]}
            for name, ns in total.most_common(top)]
    return {"particles": int(data.n_aggregate), "struts": int(len(data.ends)), "law": law_name,
            "wall_s_per_step": wall, "thread_ms_per_step": sum(total.values()) / 1e6 / steps, "ops": rows}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--particles", type=int, default=20_000)
    ap.add_argument("--steps", type=int, default=200)
    ap.add_argument("--law", default="csl-rate", choices=sorted(materials.LAWS))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--top", type=int, default=25)
    ap.add_argument("--blocks", type=int, default=None, help="strut blocks (default: the automatic count)")
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    rec = profile(args.particles, args.steps, args.law, args.seed, args.top, args.blocks)
    print(f"{rec['particles']} particles, {rec['struts']} struts, {rec['law']}: wall {rec['wall_s_per_step'] * 1e3:.2f} "
          f"ms/step, XLA op thread time {rec['thread_ms_per_step']:.2f} ms/step")
    print(f"{'thread ms/step':>15}{'calls':>7}  {'op':<32}{'shape':<28}from")
    for r in rec["ops"]:
        print(f"{r['thread_ms_per_step']:>15.3f}{r['calls_per_step']:>7.1f}  {r['op']:<32}{r['shape'][:27]:<28}{r['from'][:60]}")
    if args.json:
        Path(args.json).write_text(json.dumps(rec, indent=2) + "\n")
    return rec


if __name__ == "__main__":
    sys.exit(main() and 0)
