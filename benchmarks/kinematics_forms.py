"""What the w-form of the strut kinematics is worth in an explicit lattice step.

    python benchmarks/kinematics_forms.py [--particles 20000] [--steps 20] [--repeats 15]
                                          [--rounds 3] [--cores 1 2] [--json FILE]

``cslbench.kinematics`` computes a strut's displacement jump at its interaction point c as
(w2 - w1) + (θ2 - θ1) × c with w = u - θ × x per particle, and its forces as two segment
sums of (t, c × t) with each particle's moment Σ c × t - x × Σ t.  ``lever_arm_strains`` and
``lever_arm_forces`` below are the form it replaced (until 2026-12-16): u + θ × (c - x) at each
end (two gathers of x and two cross products per strut) and four chained ``.at[].add`` scatters.
Both are exact; they differ by rounding.

Each timing is one ``--steps``-step chunk of ``ExplicitDynamics`` (``lattice_step.chunk_call``,
the benchmark's cube pulled at 1/s), fastest of ``--repeats`` calls, in its own process (the
jit cache keys on the specimen, not on the kinematics) pinned to the first ``--cores`` CPUs;
the forms alternate ``--rounds`` times per core count and the fastest of each is kept.  The two
forms' displacements after the chunk are compared (printed, and kept in the JSON).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

FORMS = ("lever-arm", "w")


def lever_arm_strains(u, theta, ends, x, c, frames, l):
    """The previous ``strut_strains``: u + θ × (c - x) at each end (with the library's frame
    product, so that only the kinematics differ)."""
    import jax.numpy as jnp

    from cslbench.kinematics import jump_strains

    i, j = ends[:, 0], ends[:, 1]
    uc1 = u[i] + jnp.cross(theta[i], c - x[i])
    uc2 = u[j] + jnp.cross(theta[j], c - x[j])
    return jump_strains(frames, l, uc2 - uc1)


def lever_arm_forces(stress, area, ends, x, c, frames, n_particles: int):
    """The previous ``strut_forces``: four chained scatter-adds of t and (c - x) × t (t by the
    library's frame product)."""
    import jax.numpy as jnp

    from cslbench.kinematics import force_vectors

    i, j = ends[:, 0], ends[:, 1]
    t = force_vectors(frames, area, stress)
    f = jnp.zeros((n_particles, 3)).at[j].add(t).at[i].add(-t)
    m = jnp.zeros((n_particles, 3)).at[j].add(jnp.cross(c - x[j], t)).at[i].add(-jnp.cross(c - x[i], t))
    return f, m


def worker(form: str, particles: int, steps: int, repeats: int, out: str) -> None:
    """Time one chunk with ``form``; write seconds/step and the final q to ``out`` (.npz)."""
    import time

    import jax
    import numpy as np

    import cslbench.lattice.lattice as lattice
    import materials
    from cslbench.lattice import LatticeSpecimen

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from lattice_step import chunk_call, cube, explicit_dt

    if form == "lever-arm":
        lattice.strut_strains, lattice.strut_forces = lever_arm_strains, lever_arm_forces
    law = materials.RateCSL(materials.load_parameters().csl)
    data = cube(particles)
    spec = LatticeSpecimen.from_data(data)
    run, chunk, args = chunk_call(spec, law, data, explicit_dt(spec, law, data), steps)
    final = jax.block_until_ready(chunk(*args))
    best = np.inf
    for _ in range(repeats):
        t = time.perf_counter()
        run()
        best = min(best, time.perf_counter() - t)
    np.savez(out, seconds_per_step=best / steps, q=np.asarray(final[1]))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--particles", type=int, default=20_000)
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--cores", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--json", default=None)
    ap.add_argument("--worker", choices=FORMS, default=None, help=argparse.SUPPRESS)
    ap.add_argument("--out", default=None, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    for name in ("particles", "steps", "repeats", "rounds"):
        if getattr(args, name) < 1:
            ap.error(f"--{name} = {getattr(args, name)} must be >= 1")
    if args.worker is not None:
        return worker(args.worker, args.particles, args.steps, args.repeats, args.out)
    available = sorted(os.sched_getaffinity(0))
    for k in args.cores:
        if not 1 <= k <= len(available):
            ap.error(f"--cores {k} must lie in [1, {len(available)}] (the CPUs this process may use)")
    import numpy as np

    records = []
    with tempfile.TemporaryDirectory() as tmp:
        for k in args.cores:
            times = {f: [] for f in FORMS}
            for r in range(args.rounds):
                for form in FORMS:
                    out = f"{tmp}/{form}_{k}_{r}.npz"
                    cmd = [sys.executable, __file__, "--worker", form, "--particles", str(args.particles), "--steps",
                           str(args.steps), "--repeats", str(args.repeats), "--out", out]
                    subprocess.run(cmd, check=True, preexec_fn=lambda k=k: os.sched_setaffinity(0, available[:k]))
                    times[form].append(float(np.load(out)["seconds_per_step"]))
            q_old, q_new = (np.load(f"{tmp}/{form}_{k}_0.npz")["q"] for form in FORMS)
            diff = float(np.max(np.abs(q_new - q_old)) / np.max(np.abs(q_old)))
            best = {f: min(v) for f, v in times.items()}
            records.append({"cores": k, "particles": args.particles, "steps": args.steps,
                            "lever_arm_s_per_step": times["lever-arm"], "w_s_per_step": times["w"],
                            "best_ratio": best["lever-arm"] / best["w"], "max_relative_q_difference": diff})
            print(f"{k} core(s): lever-arm {best['lever-arm'] * 1e3:.2f} ms/step, w {best['w'] * 1e3:.2f} ms/step, "
                  f"{best['lever-arm'] / best['w']:.2f}x (rounds: lever-arm "
                  f"{' '.join(f'{t * 1e3:.2f}' for t in times['lever-arm'])}, w "
                  f"{' '.join(f'{t * 1e3:.2f}' for t in times['w'])}); displacements equal to {diff:.1e}")
    if args.json:
        Path(args.json).write_text(json.dumps(records, indent=2) + "\n")
    return records


if __name__ == "__main__":
    main()
