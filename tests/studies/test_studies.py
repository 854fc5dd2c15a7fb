"""Studies: the DIF sweep on Dask with its cache, and failures that do not stop a sweep."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from helpers import tiny_lattice_run

import materials
from cslbench.jobs.sweep import cache_key, entry_is_complete, run_sweep, sweep_options
from cslbench.spec import LatticeTest
from cslbench.studies import dif


@pytest.fixture(scope="module")
def quick_dif(tmp_path_factory):
    """The small tension study at two rates with dynamic relaxation as the inertia-free
    integrator (a seventh of stepped relaxation's cost)."""
    out = tmp_path_factory.mktemp("quick_dif")
    res = dif.dif_study(
        mode="tension",
        rate_list=[1e-3, 10.0],
        seeds=1,
        size="small",
        processes=False,
        workers=2,
        static="dynamic-relaxation",
        out=out,
    )
    return out, res


def test_dif_two_rates_small(quick_dif):
    """DIF = 1 at the slowest rate by definition, > 1 at 10/s both with and without inertia,
    larger with it (the explicit run sees the specimen's inertia)."""
    out, res = quick_dif
    t = pd.read_csv(out / "dif.csv")
    slow, fast = t.iloc[0], t.iloc[-1]
    assert slow["dif_no_inertia"] == pytest.approx(1.0)
    assert fast["dif_no_inertia"] > 1.05 and fast["dif_inertia"] >= fast["dif_no_inertia"]
    assert fast["inertia_integrator"] == "explicit" and set(t["static_integrator"]) == {"dynamic-relaxation"}
    assert not res["failed"] and (out / "dif.png").stat().st_size > 0


def test_dif_table_carries_the_design_codes(quick_dif):
    """The codes' tension DIFs beside the bench's, divided by their value at the bench's
    reference rate (1e-3/s).  Truth: the published formulas by hand.  fib MC2010 tension below
    10/s: (10/1e-3)^0.018 = 10^0.072 = 1.18032; Malvar & Ross with f'c = 22 MPa: δ = 1/(1 + 17.6)
    = 0.0537634, at 10/s β (1e7)^(1/3) with log10 β = 6δ − 2, over (1e3)^δ at 1e-3/s:
    10^(6δ − 2 + 7/3 − 3δ) = 10^(1/3 + 3δ) = 10^0.494624 = 3.12337."""
    out, _ = quick_dif
    t = pd.read_csv(out / "dif.csv")
    slow, fast = t.iloc[0], t.iloc[-1]
    for col in ("dif_fib_mc2010", "dif_ceb_fip_mc1990", "dif_malvar_ross_1998"):
        assert slow[col] == pytest.approx(1.0, abs=1e-12)
    assert fast["dif_fib_mc2010"] == pytest.approx(1.18032, rel=1e-5)
    assert fast["dif_malvar_ross_1998"] == pytest.approx(3.12337, rel=1e-5)
    report = (out / "report.md").read_text()
    assert "| fib MC2010 | CEB-FIP MC1990 | Malvar & Ross 1998 |" in report and "| 3.123 |" in report


@pytest.fixture(scope="module")
def small_dif(tmp_path_factory):
    out = tmp_path_factory.mktemp("dif")
    # two workers (threads): the three runs are independent; 62 vs 86 s on the 2-core machine, same table
    res = dif.dif_study(
        mode="tension", rate_list=[1e-3, 10.0], seeds=1, size="small", processes=False, workers=2, out=out
    )
    return out, res


@pytest.mark.slow
def test_dif_small_is_physical(small_dif):
    """DIF = 1 at the slowest rate by definition, > 1 and larger with inertia at 10/s (the
    explicit run there sees the specimen's inertia); the inertia-free runs are the default
    quasistatic (load steps relaxed to equilibrium), each past its peak (to 0.8 of it)."""
    out, res = small_dif
    t = pd.read_csv(out / "dif.csv")
    assert {"rate_per_s", "seed", "dif_inertia", "dif_no_inertia"} <= set(t)
    slow, fast = t.iloc[0], t.iloc[-1]
    assert slow["dif_no_inertia"] == pytest.approx(1.0)
    assert fast["dif_no_inertia"] > 1.05 and fast["dif_inertia"] > 1.05
    assert fast["dif_inertia"] >= fast["dif_no_inertia"]
    assert fast["inertia_integrator"] == "explicit" and set(t["static_integrator"]) == {"quasistatic"}
    assert not res["failed"]
    for rec in res["records"]:
        d = pd.read_csv(f"{rec['directory']}/results.csv")
        s = d["sigma_A_MPa"].to_numpy()
        if rec["inputs"]["integrator"] == "quasistatic":
            assert s[-1] < 0.8 * s.max() < s[-2]
    report = (out / "report.md").read_text()
    assert "Paper (docs/equations.md)" in report and "dif.png" in report
    assert (out / "dif.png").stat().st_size > 0 and (out / "stress_strain.png").stat().st_size > 0


def test_rerun_comes_from_the_cache(quick_dif):
    out, first = quick_dif
    again = dif.dif_study(
        mode="tension",
        rate_list=[1e-3, 10.0],
        seeds=1,
        size="small",
        processes=False,
        static="dynamic-relaxation",
        out=out,
    )
    assert first["computed"] == 3 and again["computed"] == 0
    assert all(r["status"] == "cached" for r in again["records"])
    pd.testing.assert_frame_equal(first["table"], again["table"])


def test_a_failed_run_is_reported_and_the_sweep_goes_on(tmp_path):
    """A run that fails while running (a lattice too small for the mix's particles) is a
    failed record; the next runs, their entries cached with the spec that made them."""
    good = {
        "specimen": "prism",
        "mode": "tension",
        "rate": 5.0,
        "particles_scale": 0.15,
        "max_strain": 5e-5,
        "snapshots": 0,
    }
    bad = {**good, "particles_scale": 0.002}  # a valid spec whose 16 mm particle cannot be placed
    recs = sweep_options(LatticeTest, [bad, good], tmp_path / "cache", processes=False)
    assert recs[0]["status"] == "failed" and "particles_scale" in recs[0]["error"] and recs[0]["inputs"] == bad
    assert recs[1]["status"] == "done" and recs[1]["test"] == LatticeTest.create(**good)
    assert (tmp_path / "cache" / recs[1]["key"] / "spec.toml").read_text() == recs[1]["test"].toml()
    assert not (tmp_path / "cache" / recs[0]["key"]).exists()  # nothing cached for a failure


def test_the_same_test_twice_in_a_sweep_runs_once(tmp_path, monkeypatch):
    """Two equal specs in one sweep (two equal points of a calibration) share one entry, which
    is computed once: two workers would write the same folder."""
    import cslbench.jobs.sweep as sweep

    log, real = tmp_path / "calls", sweep._call

    def counted(text, directory, keep_stopped=False):  # the task is pickled: count in a file
        with open(log, "a") as f:
            f.write(directory + "\n")
        return real(text, directory, keep_stopped)

    monkeypatch.setattr(sweep, "_call", counted)
    good = {"specimen": "prism", "mode": "tension", "rate": 5.0, "particles_scale": 0.15, "max_strain": 5e-5}
    test = LatticeTest.create(snapshots=0, **good)
    recs = run_sweep([test, test], tmp_path / "cache", processes=False)
    assert len(log.read_text().split()) == 1 and [r["status"] for r in recs] == ["done", "done"]
    assert recs[0]["directory"] == recs[1]["directory"] and entry_is_complete(recs[1]["directory"])


def test_a_bad_run_is_refused_before_any_run_starts(tmp_path):
    """A study's run that is no test (a zero rate) is the option's error before the sweep
    starts: nothing is run or cached."""
    good = {"specimen": "prism", "mode": "tension", "rate": 5.0, "particles_scale": 0.15, "snapshots": 0}
    with pytest.raises(ValueError, match=r"rate = 0.0 1/s must be finite and non-zero"):
        sweep_options(LatticeTest, [good, {**good, "rate": 0.0}], tmp_path / "cache", processes=False)
    assert not (tmp_path / "cache").exists()
    with pytest.raises(TypeError, match=r"tests\[0\] = \{.*\} must be a test spec"):
        run_sweep([good], tmp_path / "cache", processes=False)


def test_cache_key_and_rates():
    # the key is the test's, not the words that asked for it: a set named or given whole,
    # the mode or the rate's sign, the same test; any value changed, another
    a = cache_key(LatticeTest.create(mode="tension", rate=1e-3, params="cusatis2011-si"))
    assert a == cache_key(LatticeTest.create(rate=1e-3, params=materials.load_parameters("cusatis2011-si")))
    assert a != cache_key(LatticeTest.create(mode="tension", rate=1e-3, params={"csl.G_s": 0.21}))
    assert a != cache_key(LatticeTest.create(mode="tension", rate=2e-3, params="cusatis2011-si"))
    r = dif.rates("tension", 4)
    np.testing.assert_allclose(r[[0, -1]], [1e-9, 10.0])
    with pytest.raises(ValueError, match="rates"):
        dif.rates("compression", 1)
    with pytest.raises(ValueError, match="mode"):
        dif.rates("shear", 3)


@pytest.mark.slow
def test_notched_study_command(tmp_path):
    """The notched study through the CLI: faster loading raises the peak load and the work
    of fracture; after the 1000x increase the load rises again (a second peak), after the
    1000x decrease it falls below the fast curve at once."""
    from cslbench.cli import main

    out = tmp_path / "notched"
    # two worker processes (the CLI's --workers): 29 vs 37 s on the 2-core machine
    assert main(["study", "notched", "--size", "small", "--workers", "2", "--out", str(out)]) == 0
    t = pd.read_csv(out / "notched.csv").set_index("case")
    assert {"peak_load_N", "fracture_energy_N_per_m"} <= set(t) and set(t.index) == {
        "slow",
        "fast",
        "jump_up",
        "jump_down",
    }
    assert t.loc["fast", "peak_load_N"] > t.loc["slow", "peak_load_N"]
    assert t.loc["fast", "fracture_energy_N_per_m"] > t.loc["slow", "fracture_energy_N_per_m"]
    up, down = t.loc["jump_up"], t.loc["jump_down"]
    assert up["max_load_after_jump_N"] > up["load_at_jump_N"]  # softening reversed
    assert up["peak_load_N"] >= t.loc["slow", "peak_load_N"]
    # same loading as "fast" until the jump: the same peak
    assert down["peak_load_N"] == pytest.approx(t.loc["fast", "peak_load_N"], rel=1e-9)
    assert (out / "notched.png").stat().st_size > 0 and "Paper (docs/equations.md)" in (out / "report.md").read_text()


def test_a_failed_slowest_rate_moves_the_dif_denominator_up(tmp_path, monkeypatch):
    """The paper-size tension study lost its 1e-9/s run (a strut longer than l_s at that
    rate's Maxwell modulus): the DIF is then taken against the slowest rate that ran, and
    the report says so."""
    import cslbench.jobs.lattice as run_module

    real = run_module.run_lattice_test

    def flaky(test, **kw):
        if test.rate == -1e-4:
            raise ValueError("strut 7: l must be < l_s (test)")
        return real(test, **kw)

    monkeypatch.setattr(run_module, "run_lattice_test", flaky)
    res = dif.dif_study(
        mode="compression",
        rate_list=[1e-4, 1e-3],
        size="small",
        processes=False,
        static="dynamic-relaxation",
        out=tmp_path,
    )
    t = res["table"].set_index("rate_per_s")
    assert len(res["failed"]) == 1 and np.isnan(t.loc[1e-4, "dif_no_inertia"])
    assert t.loc[1e-4, "failed"] == "ValueError: strut 7: l must be < l_s (test)"  # once, not per curve
    assert t.loc[1e-3, "dif_no_inertia"] == pytest.approx(1.0) and t.loc[1e-3, "dif_reference_rate_per_s"] == 1e-3
    report = (tmp_path / "report.md").read_text()
    assert "the slowest rate that ran" in report and "l_s (test)" in report


def test_a_damaged_cache_entry_is_computed_again(tmp_path):
    """A truncated or corrupted file in a cache entry fails its checksum: the entry is run again."""
    from cslbench.jobs.sweep import entry_is_complete

    run = tiny_lattice_run(rate=5.0)
    (rec,) = run_sweep([LatticeTest.create(**run)], tmp_path / "cache", processes=False)
    entry = tmp_path / "cache" / rec["key"]
    good = (entry / "results.csv").read_bytes()
    assert rec["status"] == "done" and entry_is_complete(entry)
    (entry / "results.csv").write_bytes(good[: len(good) // 2])  # truncated
    assert not entry_is_complete(entry)
    (again,) = run_sweep([LatticeTest.create(**run)], tmp_path / "cache", processes=False)
    assert again["status"] == "done" and (entry / "results.csv").read_bytes() == good  # recomputed, bit-identical
    (cached,) = run_sweep([LatticeTest.create(**run)], tmp_path / "cache", processes=False)
    assert cached["status"] == "cached"


@pytest.mark.slow  # by default: a recomputed entry is bit-identical (test_a_damaged_cache_entry_is_computed_again)
def test_one_or_two_workers_give_bit_identical_results(tmp_path):
    """The same inputs and seed give the same bytes run twice, on one worker and on two."""
    runs = [tiny_lattice_run(rate=r, seed=1) for r in (1e-3, 2e-3)]
    one = sweep_options(LatticeTest, runs, tmp_path / "one", processes=False, workers=1)
    two = sweep_options(LatticeTest, runs, tmp_path / "two", processes=False, workers=2)
    for a, b in zip(one, two, strict=True):
        assert (Path(a["directory"]) / "results.csv").read_bytes() == (
            Path(b["directory"]) / "results.csv"
        ).read_bytes()


def test_a_case_of_the_dif_study_replays_from_its_spec(tmp_path):
    """One run of the DIF study (the prism in compression, inertia-free), run again from the
    spec.toml of its cache entry by ``cslbench run``: the same rows, byte for byte."""
    from helpers import replays_byte_for_byte

    res = dif.dif_study(
        rate_list=[1e-3], size="small", processes=False, static="dynamic-relaxation", out=tmp_path / "s"
    )
    (rec,) = [r for r in res["records"] if r["status"] == "done" and r["test"].integrator == "dynamic-relaxation"]
    assert replays_byte_for_byte(rec["directory"], tmp_path / "replay")


@pytest.mark.slow  # the notched specimen at 0.3 to 1 % of its peak under opening control: minutes
def test_a_case_of_the_notched_study_replays_from_its_spec(tmp_path):
    """The notched study's slow case, cached by its sweep, run again from its spec.toml by
    ``cslbench run``: the same rows, byte for byte."""
    from helpers import replays_byte_for_byte

    from cslbench.studies import notched

    case = notched._cases(notched.SIZES["small"], "csl-rate", "dilger-calibrated", "hinged")["slow"]
    (rec,) = sweep_options(LatticeTest, [case], tmp_path / "cache", processes=False)
    assert rec["status"] == "done", rec.get("error")
    assert replays_byte_for_byte(rec["directory"], tmp_path / "replay")


def test_every_case_of_the_notched_study_is_a_spec_and_its_sweep_keeps_stopped_runs_apart():
    """Each of the notched study's cases builds its spec (an option that is not a spec field, as
    ``keep_stopped`` once was, fails here before any run), and a sweep that keeps stopped runs
    caches them under keys of their own: a stopped run's rows are never read back as a complete
    run by a sweep that did not ask for them."""
    from cslbench.studies import notched

    cases = notched._cases(notched.SIZES["small"], "csl-rate", "dilger-calibrated", "hinged")
    tests = [LatticeTest.create(**case) for case in cases.values()]
    assert len({cache_key(t) for t in tests}) == 4
    assert all(cache_key(t, keep_stopped=True) != cache_key(t) for t in tests)


def test_a_revised_integrators_runs_have_keys_of_their_own():
    """Runs on an integrator whose revision is above 1 (dynamic relaxation: its drive's ω
    rounded to 12 digits) are keyed with it, so that entries of the earlier code are computed
    again; the keys of runs on the other integrators are the spec's text alone, as before."""
    from cslbench.jobs.sweep import _key_of
    from integrators import DynamicRelaxation

    assert DynamicRelaxation.revision == 2
    relaxed = LatticeTest.create(rate=1e-3, integrator="dynamic-relaxation")
    assert relaxed.revisions() == {"dynamic-relaxation": 2}
    assert cache_key(relaxed) != _key_of(relaxed.toml())
    stepped = LatticeTest.create(rate=1e-3, integrator="quasistatic")
    assert stepped.revisions() == {} and cache_key(stepped) == _key_of(stepped.toml())


def test_a_sweeps_cluster_and_its_options_are_checked_before_any_run(tmp_path):
    """A cluster that is not a ``Cluster``, options that are the cluster's given beside it,
    ``keep_stopped`` for a test that is not a lattice test, and a closed cluster: each refused
    naming what is wrong, before anything is submitted."""
    from cslbench.jobs.sweep import Cluster
    from cslbench.spec import CreepTest

    test = LatticeTest.create(rate=1e-3)
    with pytest.raises(TypeError, match="cluster = 'x' must be a cslbench.jobs.sweep.Cluster"):
        run_sweep([test], tmp_path, cluster="x")
    cluster = Cluster(workers=1, processes=False)
    with pytest.raises(ValueError, match="scheduler, workers and processes are the cluster's"):
        run_sweep([test], tmp_path, cluster=cluster, workers=2)
    with pytest.raises(ValueError, match="keep_stopped applies to lattice tests only; tests\\[0\\] is a CreepTest"):
        run_sweep([CreepTest.create()], tmp_path, keep_stopped=True)
    cluster.close()
    cluster.close()  # twice: harmless
    with pytest.raises(RuntimeError, match="this Cluster was closed"):
        cluster.client()
    assert not cluster.started
    # from Python the messages name Cluster's arguments, not the command's options
    with pytest.raises(ValueError, match="^scheduler = 'nohost' must be an address such as tcp://host:8786"):
        Cluster(scheduler="nohost").client()
    with pytest.raises(ValueError, match="^workers = 0 must be an integer in \\[1, 256\\]"):
        Cluster(workers=0)
