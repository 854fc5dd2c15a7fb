"""A fit's runs on the Dask sweep with ``workers`` > 1: one seed's evaluation and the start's
secant steps go side by side (one sweep for all the steps), each step cached under the key the
one-by-one path reads, and the Jacobian is the same.  Against runs whose strength has a closed
form, S = a²/4b (the sweep itself is stood in for: its runs would be real lattices)."""

import numpy as np
import pytest

import materials
from cslbench.calibration.problem import SECANT_STEP, Problem
from cslbench.calibration.quantities import RunRows
from cslbench.calibration.targets import Target
from materials.free import values, with_values

FREE = ("csl.E_a", "csl.G_s")
START = materials.load_parameters("cusatis2011-si")
TARGETS = [Target("strength", 20.0, 0.03)]


def _rows(ps) -> RunRows:
    """σ = −(a ε − b ε²), a = 2e4 E_a/3e4, b = 5e6 (0.2/G_s): strength a²/4b; a G_s above 0.21
    is a run that failed."""
    e_a, g_s = (float(v) for v in values(ps, FREE))
    if g_s > 0.21:
        return ValueError("the run of seed 0 failed: ConvergenceError: (stood in)")
    a, b = 2e4 * e_a / 3e4, 5e6 * 0.2 / g_s
    eps = np.linspace(0.0, 3e-3, 61)
    cols = {"sigma_A_MPa": -(a * eps - b * eps**2), "gauge_strain": -eps, "lateral_strain": 0.2 * eps}
    return RunRows(cols, None, 1.0, 1.0, residual_ratio=np.full(eps.size, 1e-6), rtol=1e-5)


class Swept(Problem):
    """``_run_all`` as the sweep's: every call is one sweep, its jobs recorded."""

    def _run_all(self, jobs):
        if not self._on_cluster([(k, seed) for _, k, seed in jobs]):
            return [self._run(self.runs[k], ps, seed=seed) for ps, k, seed in jobs]
        self.sweeps = getattr(self, "sweeps", []) + [len(jobs)]
        return [_rows(ps) for ps, _, _ in jobs]

    def _run(self, inputs, ps, differentiate=(), seed=None):
        self.ran = getattr(self, "ran", 0) + 1
        rows = _rows(ps)
        if isinstance(rows, Exception):
            raise rows
        return rows


def _strength(e_a, g_s) -> float:
    return (2e4 * e_a / 3e4) ** 2 / (4 * 5e6 * 0.2 / g_s)


def test_the_secant_steps_go_in_one_sweep_cached_as_one_by_one(tmp_path):
    swept = Swept(TARGETS, FREE, START, particles_scale=0.15, cache=tmp_path, workers=2)
    ev = swept.evaluate(swept.x0, jacobian=True, forward=False)
    assert swept.sweeps == [1, 2]  # the values' run, then both secant steps side by side
    # independent truth: S ∝ E_a² G_s, so the 5 % secants are S ((1.05)^k − 1)/ln 1.05
    s = _strength(START.csl.E_a, START.csl.G_s)
    assert ev.values[0] == pytest.approx(s, rel=1e-12)
    expected = [s * (1.05**2 - 1) / SECANT_STEP, s * 0.05 / SECANT_STEP]
    np.testing.assert_allclose(ev.jacobian[0], expected, rtol=1e-12)
    # the one-by-one path (in this process) finds every step cached: no run
    alone = Swept(TARGETS, FREE, START, particles_scale=0.15, cache=tmp_path, parallel=False)
    for j in range(2):
        step = alone.x0 + SECANT_STEP * np.eye(2)[j]
        got = alone.evaluate(step, only=[0])
        assert got.values[0] == pytest.approx(_strength(*np.exp(step)), rel=1e-12)
    assert getattr(alone, "ran", 0) == 0
    # and its Jacobian, computed afresh in this process, is the same
    fresh = Swept(TARGETS, FREE, START, particles_scale=0.15, parallel=False)
    np.testing.assert_allclose(fresh.evaluate(fresh.x0, jacobian=True, forward=False).jacobian, ev.jacobian, rtol=0)
    assert fresh.ran == 3


def test_a_failed_step_of_the_sweep_is_named_and_one_by_one_stops_there():
    # G_s = 0.205: its 5 % step (0.215) fails, the E_a step runs
    start = with_values(START, ("csl.G_s",), (0.205,))
    swept = Swept(TARGETS, FREE, start, particles_scale=0.15, workers=2)
    with pytest.raises(ValueError, match=r"the difference step of csl.G_s failed: the run of seed 0 failed"):
        swept._jacobian(swept.x0, swept.evaluate(swept.x0), forward=False)
    assert swept.sweeps == [1, 2]
    # in this process the steps go one by one, and none runs after one that failed
    first_fails = Swept(TARGETS, FREE[::-1], start, particles_scale=0.15, parallel=False)
    base = first_fails.evaluate(first_fails.x0)
    with pytest.raises(ValueError, match=r"the difference step of csl.G_s failed"):
        first_fails._jacobian(first_fails.x0, base, forward=False)
    assert first_fails.ran == 2  # the values and the failed step, not the E_a step


def test_workers_are_checked():
    for bad, message in (
        (0, r"workers = 0 must be an integer in \[1, 256\]"),
        (1000, "workers = 1000 must be at most 256"),
    ):
        with pytest.raises(ValueError, match=message):
            Problem(TARGETS, FREE, START, particles_scale=0.15, workers=bad)
    one = Problem(TARGETS, FREE, START, particles_scale=0.15)
    assert not one._on_cluster([("k", 0)])  # one seed, no workers: in this process
    assert Problem(TARGETS, FREE, START, particles_scale=0.15, workers=2)._on_cluster([("k", 0)])


@pytest.mark.slow
def test_one_seeds_secant_steps_on_two_workers_give_the_runs_in_process(tmp_path):
    """The 0.15 prism's explicit runs of one seed: the values and both secant steps of a
    Jacobian on a two-worker cluster give the Jacobian of the same runs in this process (to the
    bit: results.csv keeps every float), and the steps' runs are in the sweep's cache."""
    target = Target("modulus", 21000.0, 0.01, mode="tension", rate_per_s=1.0, integrator="explicit")
    ps = materials.parameter_set("cusatis2011-si")
    got = []
    for workers in (2, None):
        p = Problem([target], FREE, ps, particles_scale=0.15, workers=workers, cache=tmp_path / str(workers))
        got.append(p.evaluate(p.x0, jacobian=True, forward=False))
        assert p.lattice_runs == 3 and p.swept == (workers == 2)
        p.close()
    np.testing.assert_array_equal(got[0].values, got[1].values)
    np.testing.assert_array_equal(got[0].jacobian, got[1].jacobian)
    assert len(list((tmp_path / "2" / "runs").glob("*/results.csv"))) == 3


def test_a_sweep_of_some_targets_is_keyed_as_their_evaluation_one_by_one(tmp_path):
    """Secant steps of one target of two (the other's row from forward mode): the sweep runs that
    target's run only, at each point, and caches each under the key ``evaluate(x, only=...)``
    reads one by one; the other target's value is not measured (NaN)."""
    targets = [Target("strength", 20.0, 0.03), Target("strength", 5.0, 0.03, mode="tension")]
    swept = Swept(targets, FREE, START, particles_scale=0.15, cache=tmp_path, workers=2)
    steps = [swept.x0 + SECANT_STEP * e for e in np.eye(2)]
    got = swept.evaluate_points(steps, only=[1])
    assert swept.sweeps == [2]  # one run (the tension target's) at each of the two points
    assert all(np.isnan(ev.values[0]) for ev in got)
    alone = Swept(targets, FREE, START, particles_scale=0.15, cache=tmp_path, parallel=False)
    for x, ev in zip(steps, got):
        assert alone.evaluate(x, only=[1]).values[1] == ev.values[1] == pytest.approx(_strength(*np.exp(x)))
    assert getattr(alone, "ran", 0) == 0
