"""Explicit-step throughput of a lattice with the rate-dependent CSL law, JAX against
plain NumPy in the same run, and the quasi-static solvers' time per load step.

    python benchmarks/lattice_step.py [--particles 2000 20000 100000] [--rounds 3] [--json FILE]

For each size a cube of the Dilger mix is built and pulled at 1/s (tension, free ends).
JAX: ``integrators.ExplicitDynamics`` itself with its default strut blocks
(``integrators.blocks``; the count is in the record), one compiled chunk of N steps (its
``lax.scan`` with the chunk's observations and energies) timed as ``integrate`` calls it,
fastest of 3, divided by N (compilation and the set-up are left out; ``chunk_call``).  NumPy: the same
central-difference step (sparse strain operator B, forces Bᵀ(Vσ), the NumPy CSL-rate law of
``numpy_laws``, the two energy sums) timed over N steps.  The two are timed alternately
``--rounds`` times (default 3) and each side's fastest round is kept: on a shared machine the
JAX step, which uses both cores, swung between 14 and 25 ms/step at 19 999 particles within
one day while the single-threaded NumPy step held at 51-55 ms; alternating exposes both to
the same contention, and the per-round ratios are kept in the record (``speedup_rounds``).
Quasi-static: ``DynamicRelaxation`` costs the explicit step times its steps; ``Newton``
(Newton) is timed per load step on the elastic branch (sizes up to ``--newton-max``).
Records: particles, struts, strut_updates_per_s, baseline_strut_updates_per_s, device, plus
the per-step times.
"""

from __future__ import annotations

import argparse
import time

import jax
import numpy as np
import numpy_laws
import record
import scipy.sparse as sp

import integrators.explicit as explicit
import materials
from cslbench.lattice import MixDesign, Shape, build_lattice
from cslbench.protocols.lattice import uniaxial
from cslbench.specimens import LatticeSpecimen
from cslbench.specimens.lattice import strain_operator
from integrators import ExplicitDynamics, Newton, stable_time_step

RATE = 1.0  # 1/s, tension


def device_name() -> str:
    """The device JAX runs on, as the records give it ("cpu: cpu")."""
    return f"{jax.devices()[0].platform}: {jax.devices()[0].device_kind}"


def cube_side(particles, mix):
    """Edge (mm) of the cube of ``mix`` that holds about ``particles`` aggregates."""
    return (particles / (sum(mix.particle_counts(1e6).values()) / 1e6)) ** (1 / 3)


def pull(data, duration):
    """The benchmarks' loading: tension at ``RATE`` for ``duration`` s, gauge half the cube's height."""
    return uniaxial(data, RATE, duration, gauge=0.5 * data.shape.size[2])


def explicit_dt(spec, law, data):
    """0.8 × the stable explicit step of the cube (s), as ``ExplicitDynamics`` picks it."""
    return 0.8 * stable_time_step(spec, law, np.asarray(spec.mass))


def cube(particles, seed=0, mix=None):
    """The benchmarks' specimen: a cube of the Dilger mix (default) of about ``particles`` aggregates."""
    mix = MixDesign.from_toml() if mix is None else mix
    side = cube_side(particles, mix)
    return build_lattice(Shape((side, side, side)), mix, seed=seed)


def numpy_step_time(data, loading, params, dt, steps):
    """Seconds per central-difference step in plain NumPy/SciPy (same algorithm)."""
    B1, B2 = strain_operator(data)
    n, p = len(data.ends), data.n_particles
    rows = np.repeat(np.arange(3 * n).reshape(n, 3), 6, axis=1)
    blocks = []
    for k, Bk in enumerate((B1, B2)):
        cols = np.repeat((6 * data.ends[:, k])[:, None] + np.arange(6)[None], 3, axis=0).reshape(n, 3, 6)
        blocks.append(sp.csr_matrix((Bk.ravel(), (rows.reshape(n, 3, 6).ravel(), cols.ravel())), shape=(3 * n, 6 * p)))
    B = (blocks[0] + blocks[1]).tocsr()
    Bt = B.T.tocsr()
    vol = data.area * data.length
    l = data.length
    l_a = 0.5 * (data.diameters[data.ends[:, 0]] + data.diameters[data.ends[:, 1]])
    l_c = np.maximum(l - l_a, 0.0)
    mass = np.asarray(LatticeSpecimen.from_data(data).mass).ravel()
    presc = 6 * loading.prescribed[:, 0] + loading.prescribed[:, 1]
    v_p = loading.prescribed_velocity
    q, v = np.zeros(6 * p), np.zeros(6 * p)
    strain_old, stress_old = np.zeros((n, 3)), np.zeros((n, 3))
    eps_old, sigma_old = np.zeros(n), np.zeros(n)  # the law's state, as materials.CSLState
    f = np.zeros(6 * p)
    w_ext = w_int = 0.0

    def step():
        nonlocal q, v, strain_old, eps_old, sigma_old, stress_old, f, w_ext, w_int
        v = v - dt * f / mass
        v[presc] = v_p
        q = q + dt * v
        strain = (B @ q).reshape(n, 3)
        stress, sigma, eps = numpy_laws.csl(strain, eps_old, sigma_old, dt, l, l_a, l_c, params, True)
        f_new = Bt @ (vol[:, None] * stress).ravel()
        w_ext += 0.5 * np.dot(f[presc] + f_new[presc], dt * v[presc])
        w_int += np.sum(vol[:, None] * 0.5 * (stress + stress_old) * (strain - strain_old))
        f, strain_old, eps_old, sigma_old, stress_old = f_new, strain, eps, sigma, stress

    step()
    start = time.perf_counter()
    for _ in range(steps):
        step()
    return (time.perf_counter() - start) / steps


def chunk_call(spec, law, data, dt, steps, blocks=None):
    """(run, chunk, args): ``run()`` executes one ``steps``-step chunk of
    ``ExplicitDynamics(blocks=blocks)`` exactly as ``integrate`` calls it (the same compiled
    ``lax.scan`` with the chunk's observations and energies), blocking until done;
    ``chunk(*args)`` is that call.

    The arguments are caught by wrapping ``integrators.explicit._chunk`` for one short
    ``integrate``, so the timing leaves out the set-up (the stable-step power iteration,
    the law's initial state) that the chunk loop of a long run amortises."""
    chunk, captured = explicit._chunk, []

    def spy(*a):
        captured.append(a)
        return chunk(*a)

    explicit._chunk = spy
    try:
        ExplicitDynamics(dt=dt, record_every=steps, blocks=blocks).integrate(
            spec, law, pull(data, steps * dt * (1 - 1e-9)), progress=False
        )
    finally:
        explicit._chunk = chunk
    args = captured[0]
    return (lambda: jax.block_until_ready(chunk(*args))), chunk, args


def jax_step_time(run, steps, repeats=3):
    """Seconds per step of ExplicitDynamics: the fastest of ``repeats`` calls of ``run``
    (one ``steps``-step chunk from ``chunk_call``, compiled beforehand), divided by ``steps``."""
    best = np.inf
    for _ in range(repeats):
        t = time.perf_counter()
        run()
        best = min(best, time.perf_counter() - t)
    return best / steps


def newton_step_time(spec, law, data, steps=4):
    load = pull(data, 2e-5)  # elastic branch
    Newton(steps=1).integrate(spec, law, pull(data, 1e-6), progress=False)  # compile
    t = time.perf_counter()
    Newton(steps=steps).integrate(spec, law, load, progress=False)
    return (time.perf_counter() - t) / steps


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--particles", type=int, nargs="+", default=[2_000, 20_000, 100_000])
    ap.add_argument("--steps", type=int, default=200, help="steps per timing (default: 200)")
    ap.add_argument(
        "--newton-max",
        type=int,
        default=5_000,
        help="largest size (particles) for the Newton timing (default: 5000; its sparse LU at 2e4 particles needs ~10 GB)",
    )
    ap.add_argument("--rounds", type=int, default=3, help="alternating JAX/NumPy timings, fastest kept (default: 3)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    if args.rounds < 1:
        ap.error(f"--rounds = {args.rounds} must be >= 1")
    ps = materials.load_parameters()
    law = materials.RateCSL(ps.csl)
    mix = MixDesign.from_toml()
    device = device_name()
    records = []
    print(
        f"{'particles':>10}{'struts':>10}{'JAX s/step':>12}{'NumPy s/step':>14}{'JAX upd/s':>12}"
        f"{'NumPy upd/s':>13}{'ratio':>7}{'Newton s/step':>15}"
    )
    for n in args.particles:
        for seed in range(args.seed, args.seed + 10):
            # the CSL law refuses struts longer than l_t, l_s (snap-back): in a large cube a
            # rare surface strut can be; take the next seed (reported)
            data = cube(n, seed, mix)
            spec = LatticeSpecimen.from_data(data)
            try:
                law.init_state(spec.struts)
                break
            except ValueError as err:
                print(f"seed {seed}: {err}; trying seed {seed + 1}")
        load = pull(data, 1.0)
        dt = explicit_dt(spec, law, data)
        run = chunk_call(spec, law, data, dt, args.steps)[0]
        rounds = [
            (jax_step_time(run, args.steps), numpy_step_time(data, load, ps.csl, dt, args.steps))
            for _ in range(args.rounds)
        ]
        t_jax, t_np = min(r[0] for r in rounds), min(r[1] for r in rounds)
        t_newton = newton_step_time(spec, law, data) if data.n_aggregate <= args.newton_max else None
        s = len(data.ends)
        rec = {
            "particles": int(data.n_aggregate),
            "nodes": int(data.n_particles),
            "struts": int(s),
            "strut_updates_per_s": s / t_jax,
            "baseline_strut_updates_per_s": s / t_np,
            "device": device,
            "jax_seconds_per_step": t_jax,
            "numpy_seconds_per_step": t_np,
            "speedup": t_np / t_jax,
            "newton_seconds_per_load_step": t_newton,
            "dt_s": dt,
            "seed": seed,
            "strut_blocks": len(ExplicitDynamics().strut_blocks(spec)[0]),
            "speedup_rounds": [b / a for a, b in rounds],
            "jax_seconds_per_step_rounds": [a for a, _ in rounds],
            "numpy_seconds_per_step_rounds": [b for _, b in rounds],
        }
        records.append(rec)
        print(
            f"{rec['particles']:>10}{s:>10}{t_jax:>12.3e}{t_np:>14.3e}{s / t_jax:>12.3e}{s / t_np:>13.3e}"
            f"{t_np / t_jax:>7.2f}{'' if t_newton is None else f'{t_newton:.3g}':>15}"
            f"   per round: {' '.join(f'{x:.2f}' for x in rec['speedup_rounds'])}"
        )
    if len(records) > 1:
        for key in ("jax_seconds_per_step", "numpy_seconds_per_step"):
            k = float(np.polyfit(np.log([r["struts"] for r in records]), np.log([r[key] for r in records]), 1)[0])
            print(f"growth exponent of {key} vs struts: {k:.2f}")
            for r in records:
                r[f"exponent_{key}"] = k
    if args.json:
        records = record.write(args.json, records)
    return records


if __name__ == "__main__":
    main()
