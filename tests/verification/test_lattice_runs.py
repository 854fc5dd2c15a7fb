"""Quasi-static lattice runs by dynamic relaxation, against explicit dynamics; failure replay."""

import json

import jax.numpy as jnp
import numpy as np
import pytest
from helpers import WrappedLaw

import materials
from cslbench.analysis import uniaxial_elastic
from cslbench.jobs import replay_failure
from cslbench.protocols.lattice import uniaxial
from integrators import DynamicRelaxation, ExplicitDynamics, NonFiniteStateError, loading_frequency
from integrators.explicit import ENERGIES

RATE = 0.2  # 1/s: on the 120 mm bar the peak comes after ~27 wave transits
E_MAX = 2.5e-4


def _load(data):
    return uniaxial(data, RATE, E_MAX / RATE, gauge=60.0, ramp=0.05 * E_MAX / RATE, stop_fraction=0.5)


def test_loading_frequency_is_the_rod_estimate(bar):
    """The Rayleigh quotient of the static elastic shape of a bar pulled at one end is
    √3 c/L for a uniform rod (linear shape), c = √(E/ρ) with the lattice's measured E."""
    data, spec = bar
    law = materials.Elastic(materials.load_parameters().csl)
    E = uniaxial_elastic(data, np.asarray(law.elastic_stiffness(spec.struts)))["E_MPa"]
    c = np.sqrt(E / data.mix.density_t_mm3)
    assert loading_frequency(spec, law, _load(data)) == pytest.approx(np.sqrt(3) * c / 120.0, rel=0.05)


@pytest.mark.slow  # two processes build the 0.5 prism (the 0.15 one's solve does not show it)
def test_a_relaxation_is_the_same_whatever_the_blas_thread_count():
    """The loading mode's ω, which sets a relaxation's drive, is the same in a process whose
    BLAS runs on one thread (as a Dask worker's does) to the last bit: the sparse solve's last
    digits change with the thread count, and a relaxation amplified a change in ω's 16th digit
    into 2.4 % of the 0.5 prism's peak.  On a one-core machine the two processes agree anyway."""
    import os
    import subprocess
    import sys

    script = (
        "from cslbench.spec import LatticeTest\n"
        "from integrators import loading_frequency\n"
        "b = LatticeTest.create(specimen='prism', mode='compression', rate=3.3e-5, integrator='dynamic-relaxation',"
        " particles_scale=0.5, seed=0).build()\n"
        "specimen, law, _, protocol = b\n"
        "print(repr(loading_frequency(specimen, law, protocol)))\n"
    )
    threads = {k: "1" for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")}
    base = {k: v for k, v in os.environ.items() if k not in threads}
    got = [
        subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True, check=True).stdout
        for env in (base, {**base, **threads})
    ]
    assert got[0] == got[1] and float(got[0]) > 0


@pytest.fixture(scope="module")
def rate_runs(bar):
    data, spec = bar
    law = materials.RateCSL(materials.load_parameters().csl)
    explicit = ExplicitDynamics(record_every=10).integrate(spec, law, _load(data))
    relaxed = DynamicRelaxation(record_every=20).integrate(spec, law, _load(data))
    return explicit, relaxed


def test_relaxation_matches_explicit_at_a_slow_rate(rate_runs):
    """Rate-dependent CSL at 0.2/s: dynamic relaxation (no inertia, law at 0.2/s) and
    explicit dynamics (inertia) give the same σ_A(t) to the peak.  Measured at 40 periods
    (benchmarks/relaxation_convergence.py): peaks 8.05 vs 8.12 MPa; this runs the default 50."""
    ex, dr = rate_runs
    k = int(np.argmax(ex["sigma_A_MPa"]))
    peak = ex["sigma_A_MPa"][k]
    on_dr = np.interp(ex["time_s"][: k + 1], dr["time_s"], dr["sigma_A_MPa"])
    assert np.max(np.abs(on_dr - ex["sigma_A_MPa"][: k + 1])) < 0.03 * peak
    assert dr["sigma_A_MPa"].max() == pytest.approx(peak, rel=0.03)
    assert dr.info["time_scale"] != 1.0 and dr.info["damping_per_s"] > 0


def test_relaxation_follows_the_descending_branch_in_balance(rate_runs):
    """Past the peak to half of it, without inertia: σ_A = σ_R to 2.5 % of the peak before it
    (measured 1.5 % at 40 periods, 1.1 % at 100: the drag of the damping, ∝ zeta/periods)
    and external work = elastic + kinetic + dissipated + damping within
    1 % of the current external work throughout (measured: 1e-4)."""
    _, dr = rate_runs
    a, r = dr["sigma_A_MPa"], dr["sigma_R_MPa"]
    k = int(np.argmax(a))
    assert k < len(a) - 1 and a[-1] < 0.5 * a[k]
    assert np.max(np.abs(a - r)[: k + 1]) < 0.025 * a[k]
    W = dr["external_work_Nmm"]
    bal = W - sum(dr[e] for e in ENERGIES[1:])
    late = W > 1e-3 * W.max()
    assert np.max(np.abs(bal[late]) / W[late]) < 1e-2
    assert dr["dissipated_energy_Nmm"][-1] > 10 * dr["damping_energy_Nmm"][-1]  # fracture, not the drag


class Breaks(WrappedLaw):
    """Rate-dependent CSL whose stress and state turn NaN once ε_N exceeds ``threshold``:
    a stand-in for a law that fails at some strain."""

    threshold: float

    def update(self, state, strain, t, dt, struts):
        stress, new = self.inner.update(state, strain, t, dt, struts)
        bad = strain[:, :1] > self.threshold
        return jnp.where(bad, jnp.nan, stress), type(new)(eps=new.eps, sigma=jnp.where(bad[:, 0], jnp.nan, new.sigma))


# unsplit, the same check at once more the cost: slow; the 3 blocks also test the strut ids
@pytest.mark.parametrize("blocks", [pytest.param(None, marks=pytest.mark.slow), 3])
def test_failure_names_the_strut_and_its_reproducer_replays(bar, tmp_path, blocks):
    """A strut that turns non-finite stops the explicit run with its id, step, time and
    state; the single-strut driver, fed the written history, fails at the same step
    with the same stress before it.  With the struts in 3 blocks the id is still the
    lattice's own strut number (the history is that strut's)."""
    data, spec = bar
    law = Breaks(materials.RateCSL(materials.load_parameters().csl), 4e-5)
    with pytest.raises(NonFiniteStateError, match=r"strut \d+ became non-finite at step \d+") as info:
        ExplicitDynamics(record_every=25, failure_dir=str(tmp_path), blocks=blocks).integrate(spec, law, _load(data))
    err = info.value
    rep = json.loads(err.reproducer.read_text())
    assert rep["strut"] == err.strut and rep["strain"][0] > 4e-5
    hist = np.loadtxt(tmp_path / rep["history"], delimiter=",", skiprows=1)
    assert len(hist) == rep["step"] + 1  # one row per lattice step, from the virgin row
    assert np.all(hist[:-1, 1] <= 4e-5)  # the strut crossed the threshold at the last step
    assert len(err.partial["time_s"]) >= 1  # the rows before the failing chunk are kept
    info_back, outcome = replay_failure(err.reproducer, law)
    assert isinstance(outcome, NonFiniteStateError)
    before = outcome.partial["stress"][-1]
    np.testing.assert_allclose(before, rep["stress_before_MPa"], rtol=1e-9, atol=1e-12)
    assert len(outcome.partial["time_s"]) == rep["step"]  # virgin row + the good steps


def test_lattice_step_benchmark_json_contract(tmp_path):
    """benchmarks/lattice_step.py writes the issue's record fields for each size."""
    import lattice_step

    lattice_step.main(
        ["--particles", "300", "--steps", "5", "--newton-max", "0", "--rounds", "2", "--json", str(tmp_path / "s.json")]
    )
    (rec,) = json.loads((tmp_path / "s.json").read_text())
    assert {"particles", "struts", "strut_updates_per_s", "baseline_strut_updates_per_s", "device"} <= set(rec)
    assert (
        rec["strut_updates_per_s"] > 0 and rec["baseline_strut_updates_per_s"] > 0 and rec["struts"] > rec["particles"]
    )
    # the fastest of the alternating rounds is what the record reports
    assert len(rec["speedup_rounds"]) == 2
    assert rec["jax_seconds_per_step"] == min(rec["jax_seconds_per_step_rounds"])
    assert rec["numpy_seconds_per_step"] == min(rec["numpy_seconds_per_step_rounds"])


def test_a_stopped_run_is_raised_or_kept_as_asked(tmp_path, monkeypatch):
    """A run that stops (no equilibrium within its cut-backs) writes the rows to its last
    converged step with meta.json's "stopped"; it raises ConvergenceError, or with
    ``keep_stopped`` returns those rows as its result (a study's cache entry)."""
    from helpers import tiny_lattice_run

    import cslbench.jobs.lattice as jobs
    from integrators import ConvergenceError

    real = jobs.run

    def stops(*args, **kwargs):
        err = ConvergenceError("quasi-static step 3 did not converge (as a test would have it)")
        err.result = real(*args, **kwargs)
        err.result.meta["stopped"] = str(err)
        raise err

    monkeypatch.setattr(jobs, "run", stops)
    with pytest.raises(ConvergenceError, match="as a test would have it"):
        jobs.lattice_run(**tiny_lattice_run(), out=tmp_path / "raised")
    kept = jobs.lattice_run(**tiny_lattice_run(), keep_stopped=True, out=tmp_path / "kept")
    for d in ("raised", "kept"):
        meta = json.loads((tmp_path / d / "meta.json").read_text())
        assert "as a test would have it" in meta["stopped"] and (tmp_path / d / "results.csv").is_file()
    assert "as a test would have it" in kept.meta["stopped"] and len(kept.data) == 3
