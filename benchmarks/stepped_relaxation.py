"""An inertia-free reference for the rate-dependent law past the peak: dynamic relaxation
per load step, the law's state committed only at the end of each step.

    python benchmarks/stepped_relaxation.py [--steps 100] [--rtol 1e-4] [--max-iter 50000]
                                            [--stop 0.8] [--json FILE]

``DynamicRelaxation`` updates the law at every pseudo-time step, so the law's rate Δε/Δt
also sees the relaxation's own ringing; ``QuasiStatic`` (Newton) sees each load step's
Δε/Δt only, but stops at the first snap-back it cannot pass.  This prototype (not an
integrator of the library) does what Newton does with damped pseudo-dynamics: for each
load step of Δt = duration/steps it starts from the last increment repeated, holds the
driven end at its new position and iterates central differences with the lumped masses and
critical mass-proportional damping at the loading mode, every iterate's stresses computed
from the state at the start of the step with that Δt, until max |free-DOF force| <= rtol ×
max |reaction| or ``max_iter`` iterations; then the state is committed.  Steps that stop at
``max_iter`` are recorded with their residual ratio (they are not converged to rtol).

The tests' 30 x 30 x 120 mm bar (seed 1), tension at 0.2/s, rate-dependent CSL, gauge 60 mm,
as ``relaxation_convergence.py``; the run ends once σ_A has fallen to ``--stop`` × its peak.
About 11 min on 2 cores at the defaults.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

import materials
from cslbench.lattice import LatticeSpecimen, MixDesign, Shape, build_lattice
from cslbench.lattice.loading import uniaxial
from integrators.explicit import internal_forces, stable_time_step
from integrators.quasistatic import _observe
from integrators.relaxation import loading_frequency
from integrators.strut import as_traced

RATE, E_MAX = 0.2, 2.5e-4


def free_mask(load) -> np.ndarray:
    """(p, 6) True on the DOFs the loading leaves free."""
    free = np.ones(np.shape(load.mass), bool)
    presc = np.asarray(load.prescribed)
    free[presc[:, 0], presc[:, 1]] = False
    return free


@eqx.filter_jit
def relax_step(material, specimen, state, q0, t1, dT, free, mass, dt, damping, rtol, max_iter):
    """Damped central differences on the free DOFs from q0 (the prescribed ones held), the law
    evaluated from ``state`` over dT at every iterate: (q, forces, new state, iterations,
    max |free force| / max |reaction|)."""
    def forces(q):
        return internal_forces(specimen, material, state, q, t1, dT)[0]

    def ratio(f):
        return jnp.max(jnp.abs(jnp.where(free, f, 0.0))) / jnp.max(jnp.abs(jnp.where(free, 0.0, f)))

    def cond(c):
        return (ratio(c[2]) > rtol) & (c[3] < max_iter)

    def body(c):
        q, v, f, it = c
        v = v + dt * jnp.where(free, -(f + damping * mass * v) / mass, 0.0)
        q = q + dt * v
        return q, v, forces(q), it + 1

    q, _, f, it = jax.lax.while_loop(cond, body, (q0, jnp.zeros_like(q0), forces(q0), 0))
    f, new_state, _, _ = internal_forces(specimen, material, state, q, t1, dT)
    return q, f, new_state, it, ratio(f)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=100, help="load steps over 0..2.5e-4 nominal strain")
    ap.add_argument("--rtol", type=float, default=1e-4)
    ap.add_argument("--max-iter", type=int, default=50_000)
    ap.add_argument("--stop", type=float, default=0.8, help="end at this fraction of the peak, after it")
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    start = time.perf_counter()
    data = build_lattice(Shape((30.0, 30.0, 120.0)), MixDesign.from_toml(), seed=1)
    spec = LatticeSpecimen.from_data(data)
    law = materials.RateCSL(materials.load_parameters().csl)
    load = uniaxial(data, RATE, E_MAX / RATE, gauge=60.0)
    mass = np.asarray(load.mass, dtype=float)
    p = mass.shape[0]
    presc = np.asarray(load.prescribed)
    free = free_mask(load)
    dt = 0.8 * stable_time_step(spec, law, mass)
    damping = 2.0 * loading_frequency(spec, law, load)  # critical at the loading mode
    traced, state = as_traced(law), law.init_state(spec.struts)
    dT = float(load.duration) / args.steps
    q, dq = np.zeros((p, 6)), np.zeros((p, 6))
    rows, best = [], 0.0
    print(f"{'step':>5}{'gauge strain':>14}{'sigma_A':>9}{'sigma_R':>9}{'iter':>7}{'residual':>10}")
    for n in range(1, args.steps + 1):
        trial = q + dq
        trial[presc[:, 0], presc[:, 1]] = np.asarray(load.prescribed_velocity) * n * dT
        qn, f, state, it, r = relax_step(traced, spec, state, jnp.asarray(trial), jnp.asarray(n * dT),
                                         jnp.asarray(dT), jnp.asarray(free), jnp.asarray(mass), dt, damping,
                                         args.rtol, args.max_iter)
        qn, f = np.asarray(qn), np.asarray(f)
        if not (np.all(np.isfinite(qn)) and np.all(np.isfinite(f))):
            raise FloatingPointError(f"non-finite state at load step {n}")
        dq, q = qn - q, qn
        row = {"step": n, "time_s": n * dT, **{k: _observe(load.observations[k], f, q) for k in
                                              ("gauge_strain", "sigma_A_MPa", "sigma_R_MPa")},
               "iterations": int(it), "residual_ratio": float(r)}
        rows.append(row)
        best = max(best, row["sigma_A_MPa"])
        print(f"{n:>5}{row['gauge_strain']:>14.4e}{row['sigma_A_MPa']:>9.4f}{row['sigma_R_MPa']:>9.4f}"
              f"{row['iterations']:>7}{row['residual_ratio']:>10.1e}", flush=True)
        if row["sigma_A_MPa"] < args.stop * best:
            break
    k = int(np.argmax([r["sigma_A_MPa"] for r in rows]))
    summary = {"peak_MPa": rows[k]["sigma_A_MPa"], "strain_at_peak": rows[k]["gauge_strain"],
               "max_A_minus_R_to_peak": max(abs(r["sigma_A_MPa"] - r["sigma_R_MPa"]) for r in rows[: k + 1]),
               "steps_at_max_iter": sum(r["iterations"] >= args.max_iter for r in rows),
               "max_residual_ratio": max(r["residual_ratio"] for r in rows), "steps": args.steps,
               "rtol": args.rtol, "max_iter": args.max_iter, "pseudo_dt_s": dt, "damping_per_s": damping,
               "wall_s": time.perf_counter() - start}
    print(f"peak {summary['peak_MPa']:.4f} MPa at gauge strain {summary['strain_at_peak']:.4e}; "
          f"{summary['steps_at_max_iter']} steps at max_iter (max residual ratio "
          f"{summary['max_residual_ratio']:.1e}); {summary['wall_s']:.0f} s")
    if args.json:
        Path(args.json).write_text(json.dumps({"summary": summary, "rows": rows}, indent=2) + "\n")
    return summary


if __name__ == "__main__":
    main()
