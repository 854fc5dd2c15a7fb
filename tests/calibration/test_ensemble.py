"""Seed ensembles: a target over several lattices is their mean with its standard error (s/√n),
met within its tolerance plus that error, its residual weighted by it; against runs whose
per-seed strengths have a closed form, and the parallel sweep against the same runs in process."""

import numpy as np
import pytest

import materials
from cslbench.calibration.evaluation import Evaluation
from cslbench.calibration.fit import fit
from cslbench.calibration.problem import Problem
from cslbench.calibration.quantities import RunRows
from cslbench.calibration.targets import Target
from materials.free import values

FREE = ("csl.E_a", "csl.G_s")
START = materials.load_parameters("cusatis2011-si")
SPREAD = {0: -0.03, 1: -0.01, 2: 0.01, 3: 0.05}
"""Seed -> the relative change of its lattice's stiffness a: strength ∝ a², so seed s gives
S (1 + d_s)² with S = a²/4b of the mean lattice."""


class Lattices(Problem):
    """Runs whose curve is σ = −(a_s ε − b ε²), a_s = 2e4 (E_a/3e4)(1 + d_s), b = 5e6 (0.2/G_s),
    carrying their tangents along log E_a and log G_s: a seed's strength is a_s²/4b exactly.
    Run in this process, one seed after another (the sweep would run real lattices)."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, parallel=False, **kwargs)

    def _run(self, inputs, ps, differentiate=(), seed=None):
        self.ran = getattr(self, "ran", []) + [seed]
        e_a, g_s = (float(v) for v in values(ps, FREE))
        a, b = 2e4 * e_a / 3e4 * (1 + SPREAD[seed]), 5e6 * 0.2 / g_s
        eps = np.linspace(0.0, 3e-3, 61)
        cols = {"sigma_A_MPa": -(a * eps - b * eps**2), "gauge_strain": -eps, "lateral_strain": 0.2 * eps}
        along = {"csl.E_a": -a * eps, "csl.G_s": -b * eps**2}  # dσ/d log p
        zero = np.zeros((eps.size, len(differentiate)))
        d_sigma = np.stack([along[n] for n in differentiate], 1) if differentiate else zero
        tangents = {"sigma_A_MPa": d_sigma, "gauge_strain": zero, "lateral_strain": zero}
        return RunRows(
            cols, tangents if differentiate else None, 1.0, 1.0, residual_ratio=np.full(eps.size, 1e-6), rtol=1e-5
        )


def _strengths(seeds, e_a=None, g_s=None):
    e_a = START.csl.E_a if e_a is None else e_a
    g_s = START.csl.G_s if g_s is None else g_s
    return np.array([(2e4 * e_a / 3e4 * (1 + SPREAD[s])) ** 2 / (4 * 5e6 * 0.2 / g_s) for s in seeds])


def test_a_target_over_seeds_is_their_mean_with_its_standard_error():
    problem = Lattices([Target("strength", 20.0, 0.03)], FREE, START, particles_scale=0.15, seeds="0,1,2,3")
    ev = problem.evaluate(problem.x0, jacobian=True)
    s = _strengths((0, 1, 2, 3))
    assert ev.values[0] == pytest.approx(s.mean(), rel=1e-12)
    assert ev.scatter[0] == pytest.approx(np.std(s, ddof=1) / 2.0, rel=1e-9)  # s/√4
    # the mean's derivative: strength ∝ E_a² G_s on every lattice, so 2 and 1 times the mean
    np.testing.assert_allclose(ev.jacobian[0], [2 * s.mean(), s.mean()], rtol=1e-9)
    assert sorted(set(problem.ran)) == [0, 1, 2, 3]
    # a target's own seeds override the problem's
    own = Lattices([Target("strength", 20.0, seeds=(1, 3))], FREE, START, particles_scale=0.15, seeds=(0, 1, 2, 3))
    assert own.evaluate(own.x0).values[0] == pytest.approx(_strengths((1, 3)).mean(), rel=1e-12)


def test_a_target_within_its_tolerance_plus_its_standard_error_is_met():
    problem = Problem([Target("strength", 30.0, 0.03)], FREE, START, particles_scale=0.15, seeds=(0, 1))
    # 31.2 is 1.2 MPa off: more than the tolerance's 0.9 MPa, within it plus a standard error of 0.5
    assert problem.met_each([31.2]) == [False]
    assert problem.met_each([31.2], [0.5]) == [True] and problem.met_each([31.2], [0.2]) == [False]
    # the residual, once the start's scatter is held: divided by √(1 + (se/(tol V))²)
    r0 = problem.residuals([31.2])[0]
    problem.hold_scatter(Evaluation(problem.x0, np.array([31.0]), scatter=[0.9]))
    assert problem.residuals([31.2])[0] == pytest.approx(r0 / np.sqrt(2.0), rel=1e-12)


def test_an_ensemble_fit_stops_within_the_tolerance_plus_the_standard_error():
    """The fit moves E_a until the four lattices' mean strength, by the closed form at the
    fitted E_a, is within the tolerance plus its standard error of the goal, and the value and
    error it reports are the closed form's."""
    problem = Lattices([Target("strength", 24.0, 0.005)], ("csl.E_a",), START, particles_scale=0.15, seeds=(0, 1, 2, 3))
    best, evals, reason = fit(problem, max_iter=20)
    assert reason == "targets met"
    # Gauss-Newton steps on S ∝ E_a²: a few evaluations (a Jacobian without the residuals'
    # weighting by the standard error made each step 7 times too short: 20 did not reach 0.5 %)
    assert len(evals) <= 8
    s = _strengths((0, 1, 2, 3), e_a=float(np.exp(best.x[0])))
    se = np.std(s, ddof=1) / 2.0
    assert best.values[0] == pytest.approx(s.mean(), rel=1e-12) and best.scatter[0] == pytest.approx(se, rel=1e-9)
    assert abs(s.mean() - 24.0) <= 0.005 * 24.0 + se
    # the start was outside that band: the fit moved
    s0 = _strengths((0, 1, 2, 3))
    assert abs(s0.mean() - 24.0) > 0.005 * 24.0 + np.std(s0, ddof=1) / 2.0


def test_an_ensemble_fit_goes_on_to_the_tolerance_and_counts_the_standard_error_only_where_it_ends():
    """A mean within its tolerance plus its standard error does not stop the fit while the
    tolerance itself can still be reached; where it cannot (E_a held at its start by its upper
    bound, the goal 2 % above the start's mean, the standard error 3.4 % of it), the fit ends
    there and the target counts as met within its standard error, and the stop says so."""
    goal = 1.02 * _strengths((0, 1, 2, 3)).mean()
    e_a = START.csl.E_a
    # reachable: a goal within the band at the start is still fitted to its tolerance
    free = Lattices([Target("strength", goal, 0.005)], ("csl.E_a",), START, particles_scale=0.15, seeds=(0, 1, 2, 3))
    best, evals, reason = fit(free, max_iter=20)
    s = _strengths((0, 1, 2, 3), e_a=float(np.exp(best.x[0])))
    assert reason == "targets met" and abs(s.mean() - goal) <= 0.005 * goal and len(evals) > 1
    # out of reach: E_a may not rise above its start
    held = Lattices([Target("strength", goal, 0.005)], ("csl.E_a",), START, particles_scale=0.15, seeds=(0, 1, 2, 3),
                    bounds={"csl.E_a": (e_a / 2, e_a)})  # fmt: skip
    best, evals, reason = fit(held, max_iter=20)
    assert reason.startswith("targets met within their standard errors over the seeds (the fit stopped: ")
    assert held.met_each(best.values, best.scatter) == [True] and held.met_each(best.values) == [False]


@pytest.mark.parametrize(
    "seeds, message",
    [
        ("", "names no seed"),
        ("0,1,1", "repeats seed 1"),
        ("0,-1", "comma-separated integers >= 0"),
        ((0, -1), r"a seed must be an integer in \[0, 9223372036854775807\]"),
        ("0,x", "comma-separated integers"),
        ((0, 1.5), "a list of integers"),
    ],
)
def test_a_bad_seed_list_is_refused(seeds, message):
    with pytest.raises(ValueError, match=message):
        Problem([Target("strength", 30.0)], FREE, START, particles_scale=0.15, seeds=seeds)


@pytest.mark.slow
def test_the_parallel_sweep_gives_the_runs_in_process(tmp_path):
    """Two seeds' explicit runs of the 0.15 prism on the Dask sweep measure what the same runs
    give in this process (bit for bit: results.csv keeps every float), and a second evaluation reads
    them from the sweep's cache."""
    target = Target("modulus", 21000.0, 0.01, mode="tension", rate_per_s=1.0, integrator="explicit")
    ps = materials.parameter_set("cusatis2011-si")
    got = []
    for parallel in (True, False):
        p = Problem([target], ("csl.E_a",), ps, particles_scale=0.15, seeds=(0, 1), parallel=parallel,
                    cache=tmp_path / str(parallel))  # fmt: skip
        got.append(p.evaluate(p.x0))
        assert p.lattice_runs == 2
        if parallel:  # a second point runs on the same cluster, which the fit closes at its end
            cluster = p._cluster
            p.evaluate(p.x0 + 0.01)
            assert p._cluster is cluster and cluster.started and p.lattice_runs == 4
        p.close()
        assert p._cluster is None
    np.testing.assert_array_equal(got[0].values, got[1].values)
    np.testing.assert_allclose(got[0].scatter, got[1].scatter, rtol=1e-6)
    again = Problem([target], ("csl.E_a",), ps, particles_scale=0.15, seeds=(0, 1), cache=tmp_path / "True")
    (tmp_path / "True" / next(p.name for p in (tmp_path / "True").glob("values-*.json"))).unlink()
    assert again.evaluate(again.x0).values[0] == pytest.approx(got[0].values[0], rel=1e-12)
    assert again.lattice_runs == 0  # both runs read from the sweep's cache
    assert again._cluster is None or not again._cluster.started  # no run: no cluster started


def test_a_worker_side_error_of_the_code_is_not_an_evaluations_failure(monkeypatch, tmp_path):
    """A run that fails on its worker with its own error (a ValueError, an integration error)
    is the evaluation's failure, which the calibration caches; one that fails with the code's
    or the worker's (here an AttributeError, as a worker that imported a module of another
    version raised) stops the fit with ``WorkerFailure`` instead, and nothing is cached: a
    rerun would read the cached failure back as the fit's."""
    import cslbench.jobs.sweep as sweep
    from cslbench.calibration.ensemble import sweep_results
    from cslbench.errors import WorkerFailure

    class Test:
        seed = 0

    for raised, run_error in ((ValueError("no equilibrium"), True), (AttributeError("no spec_document"), False)):

        def run_test(*args, raised=raised, **kwargs):
            raise raised

        monkeypatch.setattr("cslbench.jobs.tests.run_test", run_test)
        monkeypatch.setattr("cslbench.spec.spec_from_text", lambda *args: Test())
        rec = sweep._call("ignored", tmp_path / "entry")
        assert rec["status"] == "failed" and rec["run_error"] is run_error
        monkeypatch.setattr(sweep, "run_sweep", lambda *a, rec=rec, **k: [{**rec, "test": Test()}])
        if run_error:
            (err,), _ = sweep_results([Test()], tmp_path, cluster=None)
            assert isinstance(err, ValueError) and "the run of seed 0 failed: ValueError: no equilibrium" in str(err)
        else:
            with pytest.raises(WorkerFailure, match="failed on its worker with AttributeError: no spec_document"):
                sweep_results([Test()], tmp_path, cluster=None)
