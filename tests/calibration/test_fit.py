"""The fit, the cache and the report on a problem whose targets are analytic functions of the
parameters (power laws), so that the solution is known in closed form."""

import dataclasses

import numpy as np
import pytest

import materials
from cslbench.calibration import values
from cslbench.calibration.evaluation import Evaluation
from cslbench.calibration.fit import broyden_update, fit
from cslbench.calibration.problem import Problem
from cslbench.calibration.quantities import RunRows
from cslbench.calibration.report import unpinned, write_history, write_report
from cslbench.calibration.targets import Target

START = materials.load_parameters("cusatis2011-si")
FREE = ("csl.E_a", "csl.G_s")
# strength = 30 (G_s/0.2)^0.3 (E_a/3e4)^0.2 MPa, modulus = 2e4 (E_a/3e4)^0.8 MPa
A = np.array([[0.2, 0.3], [0.8, 0.0]])
C = np.array([30.0, 2e4])
REF = np.log([3e4, 0.2])


class PowerLaws(Problem):
    def _compute(self, x, jacobian, only=None, forward=True):
        self.computed = getattr(self, "computed", 0) + 1
        v = C * np.exp(A @ (np.asarray(x) - REF))
        return Evaluation(np.asarray(x), v, (A * v[:, None]) if jacobian else None, {})


def _problem(tmp_path, goals=(22.0, 21000.0), tol=0.01):
    targets = [Target("strength", goals[0], tol), Target("modulus", goals[1], tol)]
    return PowerLaws(targets, FREE, START, particles_scale=0.15, seed=0, cache=tmp_path / "cache")


def _exact(goals):
    # log(v/C) = A (x - REF): solve the 2 x 2 system
    return np.exp(REF + np.linalg.solve(A, np.log(np.asarray(goals) / C)))


@pytest.mark.parametrize("method", ["gradient", "nelder-mead"])
def test_fit_reaches_the_closed_form_solution(tmp_path, method):
    problem = _problem(tmp_path)
    best, evals, reason = fit(problem, method=method, max_iter=200)
    assert reason == "targets met"
    assert problem.met(best.values)
    # each target within 1 % and the power laws' exponents bound the parameters' error
    np.testing.assert_allclose(np.exp(best.x), _exact((22.0, 21000.0)), rtol=0.1)


def test_gradient_fit_needs_few_evaluations(tmp_path):
    """Exact derivatives of targets linear in the log-parameters: the trust-region steps reach
    the targets in a handful of evaluations (Nelder-Mead needs tens)."""
    best, evals, reason = fit(_problem(tmp_path), method="gradient", max_iter=20)
    _, evals_nm, _ = fit(_problem(tmp_path / "nm"), method="nelder-mead", max_iter=200)
    assert reason == "targets met"
    assert sum(k == "values" for k, _ in evals) <= 6 < sum(k == "values" for k, _ in evals_nm)


def test_a_rerun_resumes_from_the_cache(tmp_path):
    p1 = _problem(tmp_path)
    best1, evals1, _ = fit(p1, method="gradient", max_iter=20)
    p2 = _problem(tmp_path)
    best2, evals2, _ = fit(p2, method="gradient", max_iter=20)
    assert getattr(p2, "computed", 0) == 0  # every evaluation came from the cache
    np.testing.assert_array_equal(best1.x, best2.x)
    assert len(evals1) == len(evals2)


@pytest.mark.parametrize(
    "damage",
    [
        lambda text: text[: len(text) // 2],  # cut short (a disk that filled, a copy that stopped)
        lambda text: text.replace('"jacobian"', '"jacobean"'),  # valid JSON, a field missing
        lambda text: text.replace('"values": [', '"values": [1.0, '),  # edited: checksum wrong
        lambda text: "[]",  # not an entry at all
    ],
    ids=["truncated", "missing-field", "edited", "not-an-entry"],
)
def test_a_damaged_cache_entry_is_computed_again(tmp_path, damage):
    """Only a complete, checksummed entry is an evaluation: a damaged one is computed afresh,
    and the fit ends where an undamaged cache takes it."""
    best1, _, _ = fit(_problem(tmp_path), method="gradient", max_iter=20)
    entries = sorted((tmp_path / "cache").glob("*.json"))
    for path in entries:
        path.write_text(damage(path.read_text()))
    p2 = _problem(tmp_path)
    best2, _, _ = fit(p2, method="gradient", max_iter=20)
    assert p2.computed == len(entries)
    np.testing.assert_allclose(best2.x, best1.x, rtol=1e-12)


def test_budget_stops_and_says_so(tmp_path):
    _, evals, reason = fit(_problem(tmp_path, tol=1e-9), method="nelder-mead", max_iter=4)
    assert reason.startswith("budget")
    assert sum(k == "values" for k, _ in evals) == 4


def test_unpinned_direction_is_named(tmp_path):
    """One target, two parameters: the direction the strength does not see is reported."""
    problem = PowerLaws([Target("strength", 22.0)], FREE, START, particles_scale=0.15, seed=0)
    cond, notes = unpinned(problem, A[:1] * 30.0 / 22.0)
    assert cond == float("inf") and len(notes) == 1
    assert "csl.E_a" in notes[0] and "csl.G_s" in notes[0]


def test_report_and_history_name_every_target_and_parameter(tmp_path):
    problem = _problem(tmp_path)
    best, evals, reason = fit(problem, method="gradient", max_iter=20)
    write_history(problem, evals, tmp_path)
    first = next(ev for k, ev in evals if k == "values")
    write_report(problem, best, first, evals, reason, tmp_path, method="gradient", wall_s=0.0)
    text = (tmp_path / "report.md").read_text()
    for word in ("strength", "modulus", "csl.E_a", "csl.G_s", "targets met", "Condition number"):
        assert word in text
    import pandas as pd

    hist = pd.read_csv(tmp_path / "history.csv")
    assert list(hist["evaluation"]) == list(range(1, len(evals) + 1))
    assert {"objective", "csl.E_a", "csl.G_s", "strength", "modulus"} <= set(hist.columns)


def test_start_outside_bounds_is_refused():
    with pytest.raises(ValueError, match=r"csl.G_s starts at 0.2, outside its bounds"):
        Problem(
            [Target("strength", 22.0)], ("csl.G_s",), START, particles_scale=0.15, seed=0, bounds={"csl.G_s": (0.3, 1)}
        )


def test_a_zero_parameter_cannot_be_freed():
    ps = materials.load_parameters("cusatis2011-si", **{"csl.c1": 0.0})
    with pytest.raises(ValueError, match=r"csl.c1 = 0.0 must be > 0"):
        Problem([Target("strength", 22.0)], ("csl.c1",), ps, particles_scale=0.15, seed=0)


class Parabolas(Problem):
    """Runs whose curve is σ = −(a ε − b ε²), a = 2e4 E_a/3e4, b = 5e6 (0.2/G_s): strength a²/4b,
    so ∂ strength/∂ log E_a = 2 strength and ∂ strength/∂ log G_s = strength exactly; a
    load-stepped run (``integrator`` not dynamic-relaxation) carries residual ratios, converged or not."""

    unconverged_row = None

    def _run(self, inputs, ps, differentiate=(), seed=None):
        self.ran = getattr(self, "ran", []) + [(inputs["integrator"], bool(differentiate))]
        e_a, g_s = (float(v) for v in values(ps, FREE))
        a, b = 2e4 * e_a / 3e4, 5e6 * 0.2 / g_s
        eps = np.linspace(0.0, 3e-3, 61)
        cols = {"sigma_A_MPa": -(a * eps - b * eps**2), "gauge_strain": -eps, "lateral_strain": 0.2 * eps}
        tangents = None
        if differentiate:
            zero = np.zeros((eps.size, 2))
            tangents = {
                "sigma_A_MPa": -np.stack([a * eps, b * eps**2], 1),
                "gauge_strain": zero,
                "lateral_strain": zero,
            }
        if inputs["integrator"] == "dynamic-relaxation":
            return RunRows(cols, tangents, 1.0, 1.0)
        ratio = np.full(eps.size, 1e-6)
        if self.unconverged_row is not None:
            ratio[self.unconverged_row] = 1e-2
        return RunRows(cols, tangents, 1.0, 1.0, residual_ratio=ratio, rtol=1e-5)


@pytest.mark.parametrize("unconverged_row", [None, 20])
def test_jacobian_takes_jax_where_the_steps_converged_and_secants_elsewhere(unconverged_row):
    targets = [Target("strength", 22.0), Target("strength", 22.0, integrator="dynamic-relaxation")]
    problem = Parabolas(targets, FREE, START, particles_scale=0.15, seed=0)
    problem.unconverged_row = unconverged_row
    ev = problem.evaluate(problem.x0, jacobian=True)
    strength = ev.values[0]
    assert strength == pytest.approx(2e4**2 / (4 * 5e6), rel=1e-12) == ev.values[1]
    # the dynamic-relaxation run: a secant over 5 % (strength ∝ E_a² G_s), whatever the steps did
    secant = strength * (np.array([1.05**2, 1.05]) - 1.0) / np.log(1.05)
    np.testing.assert_allclose(ev.jacobian[1], secant, rtol=1e-12)
    assert ev.sources[1].startswith("secant: dynamic-relaxation is not load-stepped")
    if unconverged_row is None:
        assert ev.sources[0] == "jax"
        np.testing.assert_allclose(ev.jacobian[0], [2 * strength, strength], rtol=1e-12)
        # the difference steps run only the secant target's run: the values, one derivative
        # run, and one step per free parameter of the dynamic-relaxation run alone
        assert sorted(problem.ran) == sorted(
            [("quasistatic", False), ("dynamic-relaxation", False), ("quasistatic", True)]
            + [("dynamic-relaxation", False)] * len(FREE)
        )
    else:
        assert ev.sources[0].startswith("secant: step 20 accepted")
        np.testing.assert_allclose(ev.jacobian[0], secant, rtol=1e-12)
        # the values run already failed the caveat: no derivative run retraces its path
        assert ("quasistatic", True) not in problem.ran


def test_broyden_update_satisfies_the_secant_equation_and_keeps_the_rest():
    """The update maps the step onto the change of the values exactly, and leaves every
    direction orthogonal to the step as the held Jacobian had it (Broyden 1965)."""
    rng = np.random.default_rng(0)
    jac, dx, dv = rng.normal(size=(3, 4)), rng.normal(size=4), rng.normal(size=3)
    new = broyden_update(jac, dx, dv)
    np.testing.assert_allclose(new @ dx, dv, rtol=1e-12, atol=1e-12)
    w = rng.normal(size=4)
    w -= (w @ dx) / (dx @ dx) * dx
    np.testing.assert_allclose(new @ w, jac @ w, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(broyden_update(jac, np.zeros(4), dv), jac)  # no step: kept


def test_a_broyden_fit_runs_secants_once_and_no_forward_mode(tmp_path):
    """``jacobian="broyden"`` on the parabolas: one Jacobian by secants at the start, none of
    the runs differentiated, and the targets met; the fitted parameters give the strength and
    the modulus the closed form predicts (strength a²/4b, initial slope a)."""
    targets = [Target("strength", 15.0, 0.01), Target("modulus", 18000.0, 0.01)]
    problem = Parabolas(targets, FREE, START, particles_scale=0.15, seed=0, cache=tmp_path / "cache")
    best, evals, reason = fit(problem, method="gradient", max_iter=30, jacobian="broyden")
    assert reason == "targets met"
    assert not any(diff for _, diff in problem.ran)
    jacs = [ev for k, ev in evals if k == "jacobian"]
    assert jacs[0].sources[0].startswith("secant: forward mode not tried")
    assert all(ev.sources[0].startswith("broyden") for ev in jacs[1:])
    # the runs: the values of each evaluation, and one secant step per free parameter, once
    assert len(problem.ran) == sum(k == "values" for k, _ in evals) + len(FREE)
    e_a, g_s = np.exp(best.x)
    a, b = 2e4 * e_a / 3e4, 5e6 * 0.2 / g_s
    assert a**2 / (4 * b) == pytest.approx(15.0, rel=0.011)
    with pytest.raises(ValueError, match=r"jacobian = 'newton' must be one of \['auto', 'broyden'\]"):
        fit(problem, jacobian="newton")


class InterruptedRuns(PowerLaws):
    """Its lattice runs come back interrupted from evaluation ``from_call`` on, as
    ``run_lattice_test`` returns one that SIGINT stopped part-way: the rows to there,
    ``meta["interrupted"]`` true."""

    from_call = 3

    def _compute(self, x, jacobian, only=None, forward=True):
        self.calls = getattr(self, "calls", 0) + 1
        if self.calls >= self.from_call:

            class Stopped:
                meta = {"interrupted": True, "interrupted_reason": "SIGINT"}

            import cslbench.jobs.lattice as jobs

            real, jobs.run_lattice_test = jobs.run_lattice_test, lambda test, **kw: Stopped()
            try:
                self._run({"specimen": "prism"}, START)
            finally:
                jobs.run_lattice_test = real
        return super()._compute(x, jacobian, only, forward)


def test_an_interrupted_run_is_not_an_evaluation(tmp_path):
    """An interrupt inside a run stops the fit as interrupted: the evaluation under way is
    neither cached nor counted, and a rerun computes it afresh (a run cut short by the
    interrupt would otherwise stay in the cache as a wrong strength)."""
    problem = InterruptedRuns(
        [Target("strength", 22.0, 1e-9), Target("modulus", 21000.0, 1e-9)],
        FREE,
        START,
        particles_scale=0.15,
        seed=0,
        cache=tmp_path / "cache",
    )
    best, evals, reason = fit(problem, method="nelder-mead", max_iter=50)
    assert reason.startswith("interrupted (SIGINT)")
    assert len(evals) == 2 == len(list((tmp_path / "cache").glob("*.json")))
    first = InterruptedRuns([Target("strength", 22.0)], FREE, START, particles_scale=0.15, seed=0)
    first.from_call = 1
    with pytest.raises(KeyboardInterrupt):  # interrupted before any evaluation finished: nothing to report
        fit(first, max_iter=5)


def test_an_interrupted_calibrate_says_so_and_resumes_to_the_same_fit(tmp_path, monkeypatch):
    """``calibrate`` interrupted during its third evaluation writes its files for the best point
    so far with ``"interrupted": true`` in fit.json; the same call again resumes from the cache
    and ends at the fit an uninterrupted call reaches."""
    import json

    from cslbench.calibration import calibrate

    targets = tmp_path / "t.toml"
    targets.write_text(
        '[[target]]\nquantity = "strength"\nvalue = 22.0\ntolerance = 0.01\n'
        '[[target]]\nquantity = "modulus"\nvalue = 21000.0\ntolerance = 0.01\n'
    )
    calls = []

    def compute(self, x, jacobian, only=None, forward=True):
        calls.append(1)
        if interrupt_at is not None and len(calls) == interrupt_at:
            raise KeyboardInterrupt("SIGINT")
        return PowerLaws._compute(self, x, jacobian)

    monkeypatch.setattr(Problem, "_compute", compute)
    kw = dict(targets=targets, free=FREE, params="cusatis2011-si", method="gradient", max_iter=20)
    interrupt_at = 3
    cut = calibrate(**kw, out=tmp_path / "fit")
    summary = json.loads((tmp_path / "fit" / "fit.json").read_text())
    assert summary["interrupted"] is True and cut["reason"].startswith("interrupted (SIGINT)")
    assert summary["evaluations"] == 2 == len(list((tmp_path / "fit" / "cache").glob("*.json")))
    interrupt_at = None
    resumed = calibrate(**kw, out=tmp_path / "fit")
    whole = calibrate(**kw, out=tmp_path / "whole")
    assert resumed["reason"] == whole["reason"] == "targets met"
    np.testing.assert_array_equal(resumed["best"].x, whole["best"].x)
    assert json.loads((tmp_path / "fit" / "fit.json").read_text())["interrupted"] is False


@pytest.mark.parametrize("case", ["bound", "budget"], ids=["a parameter at its bound", "the iteration limit"])
def test_a_fit_that_misses_its_targets_says_why_and_is_not_a_success(tmp_path, capsys, monkeypatch, case):
    """A fit that ends outside a target's tolerance names the target and why (a free
    parameter held at its bound, or the budget), never "converged", and calibrate exits 3."""
    from cslbench.calibration import calibrate
    from cslbench.cli import main

    def strength_of_G_s(self, x, jacobian, only=None, forward=True):  # strength = 30 (G_s/0.2)^0.3 MPa
        v = np.array([30.0 * np.exp(0.3 * (x[0] - np.log(0.2)))])
        return Evaluation(np.asarray(x), v, np.array([[0.3 * v[0]]]) if jacobian else None, {})

    monkeypatch.setattr(Problem, "_compute", strength_of_G_s)
    targets = tmp_path / "t.toml"
    text = '[[target]]\nquantity = "strength"\nvalue = 40.0\ntolerance = 0.01\n'
    if case == "bound":  # 40 MPa needs G_s = 0.52: held at 0.3
        text += '[bounds]\n"csl.G_s" = [0.1, 0.3]\n'
    targets.write_text(text)
    kw = dict(targets=targets, free=("csl.G_s",), params="cusatis2011-si", max_iter=20 if case == "bound" else 1)
    res = calibrate(**kw, out=tmp_path / "fit")
    (line,) = res["missed"]
    assert line.startswith("strength = ") and "goal 40 ± 1%" in line
    assert ("csl.G_s at its upper bound 0.3" if case == "bound" else "the iteration limit (--max-iter)") in line
    assert "converged" not in res["reason"]
    argv = ["calibrate", "--targets", str(targets), "--free", "csl.G_s", "--params", "cusatis2011-si"]
    argv += ["--max-iter", str(kw["max_iter"]), "--out", str(tmp_path / "cli")]
    assert main(argv) == 3
    assert "not met: strength" in capsys.readouterr().err


def test_the_cache_key_is_the_runs_specs(tmp_path):
    """An evaluation is keyed by its runs' specs and what is measured of them: the same set
    under another label, or another goal, reuses it; a changed value of a parameter that is
    not free, or another seed, is another evaluation."""
    p = _problem(tmp_path)
    key = p._key(p.x0, "values")
    relabelled = materials.load_parameters("cusatis2011-si")
    relabelled = dataclasses.replace(relabelled, source="a copy in a file")
    same = PowerLaws([Target("strength", 25.0), Target("modulus", 1.0)], FREE, relabelled, particles_scale=0.15, seed=0)
    assert same._key(p.x0, "values") == key
    other = materials.load_parameters("cusatis2011-si", **{"csl.sigma_t": 4.1})
    assert PowerLaws(p.targets, FREE, other, particles_scale=0.15, seed=0)._key(p.x0, "values") != key
    assert PowerLaws(p.targets, FREE, START, particles_scale=0.15, seed=1)._key(p.x0, "values") != key
    assert p._key(p.x0, "jacobian") != key


def test_an_entry_under_the_former_key_is_read_and_written_again(tmp_path):
    """A cache an earlier version wrote (keyed by the options and the start's values) is read,
    not computed again, and the entry is written under the spec key."""
    from cslbench.calibration.evaluation import write_entry

    p = _problem(tmp_path)
    v = C * np.exp(A @ (p.x0 - REF))
    write_entry(tmp_path / "cache" / f"values-{p._legacy_key(p.x0, 'values')}.json", Evaluation(p.x0, v))
    ev = p.evaluate(p.x0)
    assert getattr(p, "computed", 0) == 0
    np.testing.assert_array_equal(ev.values, v)
    assert (tmp_path / "cache" / f"values-{p._key(p.x0, 'values')}.json").is_file()


def test_the_figures_skip_curves_a_former_version_keyed_otherwise(tmp_path):
    """An entry an earlier version cached may key its curves by another run name: the figures
    draw the runs they know and leave those out, rather than fail after the fit (a resumed
    refit failed so at its end)."""
    from cslbench.calibration.report import write_figures

    p = _problem(tmp_path)
    v = C * np.exp(A @ (p.x0 - REF))
    curve = {"strain": [0.0, 1e-3], "stress": [0.0, 20.0]}
    (known,) = p.runs
    stale = Evaluation(p.x0, v, curves={"0123456789ab": curve})
    assert write_figures(p, stale, stale, [("values", stale)], tmp_path) == ["convergence.png"]
    best = Evaluation(p.x0, v, curves={known: curve, "0123456789ab": curve})
    assert write_figures(p, stale, best, [("values", stale), ("values", best)], tmp_path) == [
        "convergence.png",
        "curves.png",
    ]


def test_no_derivative_is_spent_once_the_budget_is_reached(tmp_path):
    """At the --max-iter stop the fit takes no derivative evaluation at the last point: no values
    evaluation could follow it (one run per free parameter, spent for nothing)."""
    problem = _problem(tmp_path)
    best, evals, reason = fit(problem, max_iter=1)
    assert reason.startswith("budget") and [k for k, _ in evals] == ["values"]
    best, evals, reason = fit(_problem(tmp_path / "two"), max_iter=2)
    kinds = [k for k, _ in evals]
    assert kinds.count("values") == 2 and kinds[-1] == "values"
