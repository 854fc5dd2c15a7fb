"""Does splitting the struts over two XLA host devices speed up a lattice step on the CPU?

    python benchmarks/host_devices.py [--particles 20000] [--steps 100] [--rounds 5] [--json FILE]

A simplified explicit step (kinematics, the rate-dependent CSL law, forces, the central-difference
update; no supports or energies) is run as one ``lax.scan`` of ``--steps`` steps, on one device
and with the struts split over two (``XLA_FLAGS=--xla_force_host_platform_device_count=2``,
``jax.shard_map`` over strut halves, ``psum`` of the particle forces).  The flag must be set before
JAX starts, so each timing runs in its own process (``--worker``); the two are alternated
``--rounds`` times and the paired ratios reported with the best of each.  Both must move the
particles alike (checked on the displacement increments of the chunk: the sums over the halves
only reorder the additions).

A measurement, not a library path: ``ExplicitDynamics`` runs on one device (README, Performance).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def worker(devices: int, particles: int, steps: int, out: str) -> None:
    """Time the simplified step on ``devices`` host devices; write seconds/step and final q to ``out``."""
    os.environ["XLA_FLAGS"] = f"--xla_force_host_platform_device_count={devices}"
    import jax
    import numpy as np
    from jax.sharding import Mesh
    from jax.sharding import PartitionSpec as P

    import materials
    from cslbench.kinematics import strut_forces, strut_strains
    from cslbench.lattice import LatticeSpecimen

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from lattice_step import cube

    law = materials.RateCSL(materials.load_parameters().csl)
    data = cube(particles)
    spec = LatticeSpecimen.from_data(data)
    # equal halves: the last strut is dropped when the count is odd, in both runs
    n = (len(data.ends) // 2) * 2
    p = data.n_particles
    geo = jax.tree_util.tree_map(lambda a: a[:n], spec.struts)
    ends, frames, centres, x = jax.numpy.asarray(data.ends[:n]), spec.frames[:n], spec.centres[:n], spec.positions
    dt = 1e-9  # s; only the cost matters here, the motion stays small

    def forces(q, state, ends, frames, centres, geo, t):
        strain = strut_strains(q[:, :3], q[:, 3:], ends, x, centres, frames, geo.l)
        stress, state = law.update(state, strain, t, dt, geo)
        f, m = strut_forces(stress, geo.area, ends, x, centres, frames, p)
        f = jax.numpy.concatenate([f, m], axis=1)
        return (jax.lax.psum(f, "s") if devices > 1 else f), state

    if devices > 1:
        mesh = Mesh(np.array(jax.devices()), ("s",))
        forces = jax.shard_map(forces, mesh=mesh, in_specs=(P(), P("s"), P("s"), P("s"), P("s"), P("s"), P()),
                               out_specs=(P(), P("s")), check_vma=False)

    @jax.jit
    def chunk(q, v, state, f):
        def step(c, _):
            q, v, state, f, t = c
            v = v - dt * f  # unit masses
            q = q + dt * v
            f, state = forces(q, state, ends, frames, centres, geo, t)
            return (q, v, state, f, t + dt), None

        return jax.lax.scan(step, (q, v, state, f, 0.0), None, length=steps)[0]

    q0 = jax.numpy.asarray(np.random.default_rng(0).normal(size=(p, 6)) * 1e-6)
    zero = jax.numpy.zeros((p, 6))
    args = (q0, zero, law.init_state(geo), zero)
    final = jax.block_until_ready(chunk(*args))  # compile
    best = np.inf
    for _ in range(3):
        t = time.perf_counter()
        jax.block_until_ready(chunk(*args))
        best = min(best, time.perf_counter() - t)
    np.savez(out, seconds_per_step=best / steps, dq=np.asarray(final[0] - q0), struts=n)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--particles", type=int, default=20_000)
    ap.add_argument("--steps", type=int, default=100)
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--json", default=None)
    ap.add_argument("--worker", type=int, default=None, help=argparse.SUPPRESS)
    ap.add_argument("--out", default=None, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    for name in ("particles", "steps", "rounds"):
        if getattr(args, name) < 1:
            ap.error(f"--{name} = {getattr(args, name)} must be >= 1")
    if args.worker is not None:
        return worker(args.worker, args.particles, args.steps, args.out)
    import numpy as np

    times = {1: [], 2: []}
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(args.rounds):
            for d in (1, 2):
                out = f"{tmp}/d{d}_{r}.npz"
                subprocess.run([sys.executable, __file__, "--worker", str(d), "--particles", str(args.particles),
                                "--steps", str(args.steps), "--out", out], check=True)
                times[d].append(float(np.load(out)["seconds_per_step"]))
        q1, q2 = np.load(f"{tmp}/d1_0.npz"), np.load(f"{tmp}/d2_0.npz")
        diff = float(np.max(np.abs(q1["dq"] - q2["dq"])) / np.max(np.abs(q1["dq"])))
        struts = int(q1["struts"])
    ratios = [a / b for a, b in zip(times[1], times[2])]
    rec = {"particles": args.particles, "struts": struts, "steps": args.steps,
           "one_device_s_per_step": times[1], "two_devices_s_per_step": times[2], "paired_ratios": ratios,
           "best_ratio": min(times[1]) / min(times[2]), "max_relative_dq_difference": diff}
    print(f"{'round':>6}{'1 device ms':>13}{'2 devices ms':>14}{'ratio':>7}")
    for r, (a, b) in enumerate(zip(times[1], times[2])):
        print(f"{r:>6}{a * 1e3:>13.2f}{b * 1e3:>14.2f}{a / b:>7.2f}")
    print(f"best {min(times[1]) * 1e3:.2f} vs {min(times[2]) * 1e3:.2f} ms/step: {rec['best_ratio']:.2f}x; "
          f"median paired ratio {float(np.median(ratios)):.2f}; displacement increments equal to {diff:.1e}")
    if args.json:
        Path(args.json).write_text(json.dumps(rec, indent=2) + "\n")
    return rec


if __name__ == "__main__":
    main()
