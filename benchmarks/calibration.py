"""What a calibration costs at 0.15 scale (the Dilger prism, ~900 particles, compression at
the quasi-static rate to 80 % past the peak): a forward run of each inertia-free integrator and
the same run with the derivatives along p = 3 parameters (forward-mode JAX through every chunk
or load step), their ratio (goal <= 1 + p), an evaluation of one strength target against its
run alone (a short explicit run in tension, so that the set-up, spec, lattice, protocol, law and
measurement, weighs the most it can; goal <= 1.3), the same for a two-seed ensemble, whose runs
go in parallel on the fit's Dask cluster, against its longest run (goal <= 1.3), the secant steps
of a Jacobian side by side on two workers against one by one (goal <= 1.3 / 2), and, with ``--whole``, a whole 3-parameter
calibration against the paper's targets of ``dilger-calibrated`` (free G_s, G_t, c0 from
``cusatis2011-si``; the shipped set frees four, docs/calibration.md) (goal <= 15 min on 2 cores).

    python benchmarks/calibration.py [--particles-scale 0.15] [--whole] [--evaluation-only] [--json FILE]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from importlib import resources

import record

from cslbench.calibration import calibrate
from cslbench.jobs.lattice import lattice_run

FREE = ("csl.E_a", "csl.G_s", "csl.c0")
RUN = {"specimen": "prism", "mode": "compression", "rate": 3.3e-5, "stop_fraction": 0.8, "snapshots": 0}


def _timed(**kw) -> float:
    start = time.perf_counter()
    lattice_run(params="cusatis2011-si", **RUN, **kw)
    return time.perf_counter() - start


def evaluation_overhead(s: float) -> dict:
    """An evaluation (``Problem.evaluate``) of one strength target at a new point, the steps
    already compiled, against the integrator's run alone inside it (``driver.run``'s
    ``wall_time_s``): what the evaluation spends beyond the run."""
    import materials
    from cslbench.calibration.problem import Problem
    from cslbench.calibration.targets import Target
    from cslbench.jobs import lattice as jobs

    walls, real = [], jobs.run_lattice_test

    def timed(test, **kw):
        res = real(test, **kw)
        walls.append(res.meta["wall_time_s"])
        return res

    jobs.run_lattice_test = timed
    try:
        ps = materials.parameter_set("cusatis2011-si")
        # a short run (explicit, tension at 1/s: seconds), so that the set-up weighs the most it can
        target = Target("strength", 5.0, mode="tension", rate_per_s=1.0, integrator="explicit")
        problem = Problem([target], ("csl.G_s",), ps, particles_scale=s, seed=0)
        problem.evaluate(problem.x0)  # compiles
        ev = problem.evaluate(problem.x0 + 0.05)  # another G_s: computed, the compiled steps reused
    finally:
        jobs.run_lattice_test = real
    return {
        "case": "evaluation of one strength target / its run alone",
        "particles_scale": s,
        "seconds": ev.wall_s,
        "run_seconds": walls[-1],
        "ratio_to_run": ev.wall_s / walls[-1],
        "goal_ratio": 1.3,
    }


def ensemble_overhead(s: float, seeds=(0, 1), fresh: bool = False) -> dict:
    """The same as ``evaluation_overhead`` for a seed ensemble, whose runs go in parallel on the
    fit's Dask cluster: an evaluation at a new point, the cluster started and its workers'
    steps compiled by a first one, against the longest of its runs alone (each run's
    ``wall_time_s`` in its sweep entry's meta.json).  ``fresh``: the cluster closed before the
    timed evaluation, which then starts one of its own, as each evaluation did before the fit
    kept its cluster (the baseline, measured in the same run)."""
    import json

    import materials
    from cslbench.calibration.problem import Problem
    from cslbench.calibration.targets import Target

    ps = materials.parameter_set("cusatis2011-si")
    target = Target("strength", 5.0, mode="tension", rate_per_s=1.0, integrator="explicit")
    with tempfile.TemporaryDirectory() as cache:
        problem = Problem([target], ("csl.G_s",), ps, particles_scale=s, seeds=seeds, cache=cache)
        try:
            problem.evaluate(problem.x0)  # starts the cluster, compiles on each worker
            entries = set((problem.cache / "runs").iterdir())
            if fresh:
                problem.close()
            ev = problem.evaluate(problem.x0 + 0.05)
            new = set((problem.cache / "runs").iterdir()) - entries
            runs = [json.loads((d / "meta.json").read_text())["wall_time_s"] for d in new]
        finally:
            problem.close()
    return {
        "case": f"ensemble of {len(seeds)} seeds{', fresh cluster' if fresh else ''} / its longest run",
        "particles_scale": s,
        "seconds": ev.wall_s,
        "run_seconds": max(runs),
        "ratio_to_run": ev.wall_s / max(runs),
        "goal_ratio": 1.3,
    }


def secants_side_by_side(s: float, workers: int = 2) -> dict:
    """The secant steps of a Jacobian (``Problem.evaluate(jacobian=True, forward=False)``) of one
    strength target in p = 2 free parameters, one seed: in one sweep on a cluster of
    ``workers`` workers against one by one in this process (the baseline, in the same run),
    each after two evaluations that compiled the steps (on each worker)."""
    import materials
    from cslbench.calibration.problem import Problem
    from cslbench.calibration.targets import Target

    ps = materials.parameter_set("cusatis2011-si")
    target = Target("strength", 5.0, mode="tension", rate_per_s=1.0, integrator="explicit")
    walls = {}
    for w in (None, workers):
        with tempfile.TemporaryDirectory() as cache:
            problem = Problem([target], ("csl.G_s", "csl.sigma_t"), ps, particles_scale=s, cache=cache, workers=w)
            try:
                problem.evaluate_points([problem.x0, problem.x0 - 0.03])  # compiles (side by side: on each worker)
                start = time.perf_counter()
                problem.evaluate(problem.x0, jacobian=True, forward=False)
                walls[w] = time.perf_counter() - start
            finally:
                problem.close()
    return {
        "case": f"secant steps (p = 2, one seed) on {workers} workers / one by one",
        "particles_scale": s,
        "seconds": walls[workers],
        "run_seconds": walls[None],
        "ratio_to_run": walls[workers] / walls[None],
        "goal_ratio": round(1.3 / workers, 2),
    }


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--particles-scale", type=float, default=0.15)
    ap.add_argument("--whole", action="store_true", help="also time the whole calibration (about 15 min)")
    ap.add_argument("--evaluation-only", action="store_true", help="only the evaluations against their runs alone")
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    s = args.particles_scale
    records = [evaluation_overhead(s), ensemble_overhead(s), ensemble_overhead(s, fresh=True), secants_side_by_side(s)]
    for integrator in () if args.evaluation_only else ("dynamic-relaxation", "stepped-relaxation"):
        # a first run of each kind compiles; the timed ones reuse the compiled steps
        _timed(integrator=integrator, particles_scale=s)
        _timed(integrator=integrator, particles_scale=s, differentiate=FREE)
        forward = _timed(integrator=integrator, particles_scale=s)
        jac = _timed(integrator=integrator, particles_scale=s, differentiate=FREE)
        records += [
            {"case": f"forward, {integrator}", "particles_scale": s, "seconds": forward},
            {
                "case": f"forward + Jacobian (p = {len(FREE)}), {integrator}",
                "particles_scale": s,
                "seconds": jac,
                "ratio_to_forward": jac / forward,
                "goal_ratio": 1 + len(FREE),
            },
        ]
    if args.whole:
        targets = resources.files("materials").joinpath("data", "dilger-calibrated", "targets.toml")
        with tempfile.TemporaryDirectory() as out:
            start = time.perf_counter()
            res = calibrate(
                targets=str(targets),
                free=("csl.G_s", "csl.c0", "csl.G_t"),
                particles_scale=s,
                params="cusatis2011-si",
                max_iter=12,
                out=out,
            )
            records.append(
                {
                    "case": "whole calibration, dilger targets, p = 3",
                    "particles_scale": s,
                    "seconds": time.perf_counter() - start,
                    "evaluations": len(res["evaluations"]),
                    "stop": res["reason"],
                    "goal_seconds": 900,
                }
            )
    print(f"{'case':<52}{'seconds':>10}{'ratio':>8}")
    for r in records:
        ratio = r.get("ratio_to_forward", r.get("ratio_to_run", float("nan")))
        print(f"{r['case']:<52}{r['seconds']:>10.1f}{ratio:>8.2f}")
    if args.json:
        records = record.write(args.json, records)
    return records


if __name__ == "__main__":
    main()
