"""Explicit dynamics of a lattice: wave arrival, energy balance, stable step."""

import jax
import numpy as np
import pytest
from helpers import assert_clapeyron

import materials
from cslbench import registry
from cslbench.analysis import uniaxial_elastic
from cslbench.protocols.lattice import uniaxial
from integrators import ExplicitDynamics
from integrators.explicit import ENERGIES

L = 120.0


def _balance(out):
    W = out["external_work_Nmm"]
    return W, W - sum(out[k] for k in ENERGIES[1:])


def test_elastic_wave_arrives_at_L_over_c(bar):
    """A sudden end velocity v: the fixed-end reaction reaches half the plane-wave stress
    ρ c v at t = L/c within 5 %, c = √(E/ρ) with the lattice's own static E."""
    data, spec = bar
    law = materials.Elastic(materials.load_parameters().csl)
    E = uniaxial_elastic(data, np.asarray(law.elastic_stiffness(spec.struts)))["E_MPa"]
    rho = data.mix.density_t_mm3
    c = np.sqrt(E / rho)
    v = 10.0 * L  # mm/s: nominal rate 10/s
    out = ExplicitDynamics(record_every=1).integrate(spec, law, uniaxial(data, 10.0, 2 * L / c, gauge=60.0))
    t, s_r = out["time_s"], out["sigma_R_MPa"]
    arrival = t[np.argmax(s_r > 0.5 * rho * c * v)]
    assert arrival == pytest.approx(L / c, rel=0.05)
    assert np.all(np.abs(s_r[t < 0.8 * L / c]) < 0.05 * rho * c * v)  # nothing before the front
    W, bal = _balance(out)
    assert np.max(np.abs(bal)) < 1e-2 * W.max()
    assert np.max(np.abs(out["dissipated_energy_Nmm"])) < 1e-9 * W.max()  # elastic: nothing dissipated


# unsplit, the same balance at once more the cost: slow; the 3 blocks also test the block sums
@pytest.mark.parametrize("blocks", [pytest.param(None, marks=pytest.mark.slow), 3])
def test_energy_balance_through_fracture(bar, tmp_path, blocks):
    """Tension to rupture with the rate-dependent CSL law: external work = elastic +
    kinetic + dissipated.  Measured: within 0.5 % of the current external work once it
    exceeds 0.1 % of its final value (2.3 % at the first row, 10 steps into the start).
    The same with the struts in 3 blocks (``integrators.blocks``; None: the automatic
    count, 1 for this bar)."""
    data, spec = bar
    law = materials.RateCSL(materials.load_parameters().csl)
    out = ExplicitDynamics(record_every=10, blocks=blocks).integrate(
        spec, law, uniaxial(data, 2.0, 2e-4, gauge=60.0, ramp=2e-5)
    )
    W, bal = _balance(out)
    late = W > 1e-3 * W.max()
    assert np.max(np.abs(bal[late]) / W[late]) < 1e-2
    assert np.max(np.abs(bal)) < 1e-3 * W.max()
    assert out["dissipated_energy_Nmm"][-1] > 0.5 * W[-1]  # it broke: most work dissipated
    # broken: the separated pieces ring about zero stress (±30 % of the peak, undamped), so
    # the mean over the last quarter of the rows, not the last value, is what falls
    a = out["sigma_A_MPa"]
    assert a.max() > 2.0 and abs(a[-len(a) // 4 :].mean()) < 0.2 * a.max()
    # crack openings of the broken bar, as a VTK snapshot: a band of open struts
    k = np.asarray(law.elastic_stiffness(spec.struts))
    w = np.asarray(materials.crack_opening(out.final.strain, out.final.stress, k, np.asarray(spec.struts.l)))
    assert w.max() > 10 * np.median(w) and w.max() > 1e-3  # localised, and open by more than a micron
    import meshio

    from cslbench.io import write_vtk

    m = meshio.read(write_vtk(data, tmp_path / "cracks.vtu", strut_fields={"crack_opening_mm": w}))
    np.testing.assert_allclose(m.cell_data["crack_opening_mm"][1], w)


# the elastic law through the same split: slow; csl-rate, with its cracking, is the default check
@pytest.mark.parametrize("law_name", [pytest.param("elastic", marks=pytest.mark.slow), "csl-rate"])
def test_strut_blocks_give_the_unsplit_run(bar, law_name):
    """Split into 3 strut blocks, the explicit run is the unsplit one to rounding (only the
    order of each particle's force sum changes): every row and energy, and (elastic law) the
    final strains and stresses, to 1e-12 of their largest values.  With the rate-dependent CSL
    law that holds only until struts start to soften (rounding then decides whether a strut
    at its boundary softens this step, and the differences grow: measured 5e-5 of the peak
    stress a few rows later), so there the rows before any energy is dissipated are
    compared (measured differences <= 1e-16).  The final state comes back joined, one row
    per strut."""
    data, spec = bar
    law = registry.laws.get(law_name).build(materials.load_parameters())
    one, three = (
        ExplicitDynamics(record_every=2, blocks=b).integrate(
            spec, law, uniaxial(data, 2.0, 3e-5, gauge=60.0, ramp=2e-5)
        )
        for b in (1, 3)
    )
    elastic = one["dissipated_energy_Nmm"] <= 1e-12 * one["external_work_Nmm"].max()
    assert elastic.sum() >= 5 and one["sigma_A_MPa"][elastic].max() > 0.1  # loaded while elastic
    for k in ("sigma_A_MPa", "sigma_R_MPa", "gauge_strain", *ENERGIES[:3]):
        np.testing.assert_allclose(
            three[k][elastic], one[k][elastic], rtol=0, atol=1e-12 * np.abs(one[k]).max(), err_msg=k
        )
    for a, b in zip(jax.tree_util.tree_leaves(one.final.state), jax.tree_util.tree_leaves(three.final.state)):
        assert a.shape == b.shape and a.shape[0] == spec.struts.n
    assert three.final.strain.shape == (spec.struts.n, 3)
    if law_name == "elastic":
        assert elastic.all()
        for a, b in [(one["final_strain"], three.final.strain), (one["final_stress"], three["final_stress"])]:
            np.testing.assert_allclose(b, a, rtol=0, atol=1e-12 * np.abs(a).max())


def test_long_struts_with_reduced_strength_in_balance(bar):
    """G_s = 0.05 N/mm makes l_s shorter than a third of the bar's struts: refused by
    default; with long_strut_margin 0.99 (their σ_t, σ_s reduced, per strut) the bar breaks
    in tension with the energy balance held (measured 0.44 % of W, 78 % dissipated)."""
    data, spec = bar
    short = materials.parameter_set({"csl.G_s": 0.05})
    with pytest.raises(ValueError, match="long_strut_margin"):
        materials.RateCSL(short.csl).init_state(spec.struts)
    law = materials.RateCSL(materials.parameter_set({"csl.G_s": 0.05, "csl.long_strut_margin": 0.99}).csl)
    out = ExplicitDynamics(record_every=10).integrate(spec, law, uniaxial(data, 2.0, 2e-4, gauge=60.0, ramp=2e-5))
    W, bal = _balance(out)
    late = W > 1e-3 * W.max()
    assert np.max(np.abs(bal[late]) / W[late]) < 1e-2
    assert out["dissipated_energy_Nmm"][-1] > 0.5 * W[-1]


def test_time_step_above_stable_is_refused(bar):
    data, spec = bar
    law = materials.Elastic(materials.load_parameters().csl)
    with pytest.raises(ValueError, match="above the stable time step"):
        ExplicitDynamics(dt=1e-3).integrate(spec, law, uniaxial(data, 1.0, 1e-6, gauge=60.0))
    with pytest.raises(ValueError, match="safety"):
        ExplicitDynamics(safety=1.5)


def test_quasi_static_elastic_equals_direct_solve(bar):
    """With the Elastic law the quasi-static integrator reproduces the direct sparse solve
    of the same supports (σ_A = E ε at every step)."""
    from integrators import Newton

    data, spec = bar
    law = materials.Elastic(materials.load_parameters().csl)
    direct = uniaxial_elastic(data, np.asarray(law.elastic_stiffness(spec.struts)), strain=1e-4)
    out = Newton(steps=5).integrate(spec, law, uniaxial(data, 1.0, 1e-4, gauge=60.0))
    np.testing.assert_allclose(out["sigma_A_MPa"][1:], direct["E_MPa"] * out["time_s"][1:] * 1.0, rtol=1e-6)
    np.testing.assert_allclose(out["sigma_R_MPa"][1:], out["sigma_A_MPa"][1:], rtol=1e-6)  # no inertia
    assert out["iterations"].max() <= 2
    assert_clapeyron(out, 30.0 * 30.0)


def test_quasi_static_rate_csl_pre_peak(bar):
    """Rate-dependent CSL to just below the peak: equilibrium (σ_A = σ_R) at every step,
    and the response softens (secant modulus falls) as struts crack."""
    from integrators import Newton

    data, spec = bar
    law = materials.RateCSL(materials.load_parameters().csl)
    out = Newton(steps=25).integrate(spec, law, uniaxial(data, 0.2, 5e-5 / 0.2, gauge=60.0))
    s_a, s_r = out["sigma_A_MPa"][1:], out["sigma_R_MPa"][1:]
    np.testing.assert_allclose(s_r, s_a, rtol=1e-5)
    secant = s_a / out["time_s"][1:]
    assert secant[-1] < 0.99 * secant[0]


CONTRACT_COLUMNS = {
    "time_s",
    "gauge_strain",
    "sigma_A_MPa",
    "sigma_R_MPa",
    "external_work_Nmm",
    "elastic_energy_Nmm",
    "kinetic_energy_Nmm",
    "dissipated_energy_Nmm",
}


def test_lattice_run_command(tmp_path):
    """The README contract of ``cslbench lattice run``: columns, meta, figure, VTK snapshots."""
    import json

    import pandas as pd

    from cslbench.cli import main

    out = tmp_path / "run"
    assert (
        main(
            [
                "lattice",
                "run",
                "--specimen",
                "notched",
                "--mode",
                "tension",
                "--rate",
                "5",
                "--max-strain",
                "1e-4",
                "--record-every",
                "5",
                "--snapshots",
                "3",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    df = pd.read_csv(out / "results.csv")
    assert CONTRACT_COLUMNS | {"nominal_strain", "displacement_mm", "load_N"} <= set(df)
    assert df["nominal_strain"].iloc[-1] == pytest.approx(0.95e-4, rel=0.02)  # v (T - ramp/2)
    assert df["sigma_A_MPa"].max() > 0  # tension
    np.testing.assert_allclose(df["load_N"], df["sigma_A_MPa"] * 100.0 * 40.0)  # gross section of the notched
    meta = json.loads((out / "meta.json").read_text())
    assert meta["integrator"]["kind"] == "explicit-central-difference" and meta["dt_s"] > 0
    vtk = sorted((out / "vtk").glob("cracks_*.vtu"))
    assert len(vtk) == 3 and all(f.stat().st_size > 0 for f in vtk)
    assert (out / "stress_strain.png").stat().st_size > 0
    assert main(["lattice", "run", "--rate", "1", "--max-strain", "-1", "--out", str(out)]) == 2


def test_lattice_run_dynamic_relaxation_small_prism(tmp_path):
    """A scaled-down prism (--particles-scale) in compression by dynamic relaxation, past the
    peak: the stop criterion ends it on the descending branch, σ_A = σ_R before the peak."""
    from cslbench.jobs import lattice_run

    res = lattice_run(
        specimen="prism",
        mode="compression",
        rate=1e-3,
        integrator="dynamic-relaxation",
        particles_scale=0.15,
        periods=60,
        max_strain=6e-3,
        stop_fraction=0.8,
        snapshots=0,
        out=tmp_path / "qs",
    )
    d = res.data
    assert CONTRACT_COLUMNS <= set(d)
    a = -d["sigma_A_MPa"].to_numpy()
    k = int(np.argmax(a))
    assert 0 < k < len(a) - 1 and a[-1] < 0.8 * a[k]
    assert np.max(np.abs(d["sigma_A_MPa"] - d["sigma_R_MPa"])[: k + 1]) < 0.03 * a[k]
    assert res.meta["time_scale"] > 1  # the drive is faster than the physical 1e-3/s


def test_lattice_run_newton_rtol(tmp_path):
    """``--integrator newton --rtol R`` reaches Newton: meta.json records R, and the
    inertia-free equilibrium has σ_A = σ_R to within R of the reaction."""
    import json

    import pandas as pd

    from cslbench.cli import main

    out = tmp_path / "newton"
    assert (
        main(
            [
                "lattice",
                "run",
                "--specimen",
                "prism",
                "--mode",
                "tension",
                "--law",
                "csl-rate",
                "--integrator",
                "newton",
                "--rate",
                "0.2",
                "--particles-scale",
                "0.15",
                "--max-strain",
                "3e-5",
                "--steps",
                "3",
                "--rtol",
                "1e-5",
                "--snapshots",
                "0",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    meta = json.loads((out / "meta.json").read_text())
    assert meta["integrator"]["kind"] == "quasi-static-newton" and meta["integrator"]["rtol"] == 1e-5
    df = pd.read_csv(out / "results.csv")
    a, r = df["sigma_A_MPa"].to_numpy(), df["sigma_R_MPa"].to_numpy()
    assert len(df) == 4 and a[-1] > 0
    assert np.max(np.abs(a - r)) < 1e-3 * a[-1]


def test_lattice_run_stepped(tmp_path):
    """``--integrator stepped`` reaches SteppedRelaxation with its load steps: meta.json
    names it, results.csv has the steps' iterations and residual ratios, σ_A = σ_R."""
    import json

    import pandas as pd

    from cslbench.cli import main

    out = tmp_path / "stepped"
    assert (
        main(
            [
                "lattice",
                "run",
                "--specimen",
                "prism",
                "--mode",
                "tension",
                "--law",
                "csl-rate",
                "--integrator",
                "stepped-relaxation",
                "--rate",
                "0.2",
                "--particles-scale",
                "0.15",
                "--max-strain",
                "3e-5",
                "--steps",
                "3",
                "--snapshots",
                "0",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    meta = json.loads((out / "meta.json").read_text())
    assert meta["integrator"]["kind"] == "quasi-static-stepped-relaxation" and meta["integrator"]["steps"] == 3
    df = pd.read_csv(out / "results.csv")
    assert len(df) == 4 and {"iterations", "residual_ratio"} <= set(df)
    a, r = df["sigma_A_MPa"].to_numpy(), df["sigma_R_MPa"].to_numpy()
    assert a[-1] > 0 and np.max(np.abs(a - r)) < 1e-3 * a[-1]
    assert df["residual_ratio"].max() <= meta["integrator"]["rtol"]


def test_newton_stop_writes_the_rows_before_it(tmp_path, monkeypatch, capsys):
    """Where Newton cannot go on (tension snaps back after the peak), ``lattice run`` writes
    the rows up to the last converged step, says why in meta.json and exits with 3."""
    import json

    import pandas as pd

    from cslbench.cli import main
    from integrators import Newton

    # few iterations and no cut-backs, so that the step that cannot converge fails fast
    fast_failing = Newton(steps=40, max_iter=20, switch_after=5, max_cuts=0)
    monkeypatch.setattr(Newton, "from_options", classmethod(lambda cls, **options: fast_failing))
    out = tmp_path / "stop"
    assert (
        main(
            [
                "lattice",
                "run",
                "--specimen",
                "prism",
                "--mode",
                "tension",
                "--law",
                "csl",
                "--integrator",
                "newton",
                "--rate",
                "1e-3",
                "--particles-scale",
                "0.1",
                "--max-strain",
                "4e-4",
                "--snapshots",
                "0",
                "--out",
                str(out),
            ]
        )
        == 3
    )
    assert "rows up to the last converged step" in capsys.readouterr().err
    meta = json.loads((out / "meta.json").read_text())
    assert "did not converge" in meta["stopped"]
    df = pd.read_csv(out / "results.csv")
    assert 2 < len(df) < 41 and df["sigma_A_MPa"].max() > 0 and (out / "stress_strain.png").exists()


def test_post_peak_stop_criterion():
    from cslbench.protocols.lattice import post_peak_stop

    stop = post_peak_stop(0.5)
    assert not stop({"sigma_A_MPa": [0.0, 1.0, 2.0]})  # still rising
    assert not stop({"sigma_A_MPa": [0.0, 2.0, 1.2]})  # past the peak, above half of it
    assert stop({"sigma_A_MPa": [0.0, 2.0, 0.9]})
    assert stop({"sigma_A_MPa": [0.0, -2.0, -0.9]})  # compression: magnitudes
    with pytest.raises(ValueError, match="fraction"):
        post_peak_stop(1.5)


def test_integrator_settings_are_validated():
    from integrators import Newton, StrutControl

    for build, name in [
        (lambda: Newton(max_cuts=-1), "max_cuts"),
        (lambda: Newton(steps=0), "steps"),
        (lambda: StrutControl(chunk=0), "chunk"),
        (lambda: ExplicitDynamics(record_every=2.5), "record_every"),
    ]:
        with pytest.raises(ValueError, match=f"{name} = .* must be an integer"):
            build()


def test_lattice_run_set_overrides(tmp_path, capsys):
    """``--set KEY=VALUE`` overrides one parameter: G_s = 0.05 N/mm is refused (struts longer
    than l_s) until ``csl.long_strut_margin`` is set too, and meta.json records both."""
    import json

    from cslbench.cli import main

    args = [
        "lattice",
        "run",
        "--specimen",
        "prism",
        "--mode",
        "tension",
        "--rate",
        "5",
        "--particles-scale",
        "0.15",
        "--max-strain",
        "5e-5",
        "--snapshots",
        "0",
        "--set",
        "csl.G_s=0.05",
    ]
    assert main(args + ["--out", str(tmp_path / "a")]) == 2
    assert "long_strut_margin" in capsys.readouterr().err
    assert main(args + ["--set", "csl.long_strut_margin=0.99", "--out", str(tmp_path / "b")]) == 0
    meta = json.dumps(json.loads((tmp_path / "b" / "meta.json").read_text()))
    assert '"long_strut_margin": 0.99' in meta and '"G_s": 0.05' in meta
    assert main(args[:-1] + ["G_s=", "--out", str(tmp_path / "c")]) == 2
    assert "KEY=NUMBER" in capsys.readouterr().err


def test_the_step_loop_returns_to_python_in_bounded_chunks(bar, monkeypatch):
    """However few rows are asked for, no jitted call takes more than ``chunk_steps`` steps (so
    an interrupt or a progress line waits for one chunk only), and the rows are the same as
    when each row is one call."""
    from integrators import explicit

    data, spec = bar
    law = materials.RateCSL(materials.load_parameters().csl)
    protocol = uniaxial(data, 2.0, 2e-4, gauge=60.0, ramp=2e-5)
    real, steps = explicit._chunk, []

    def spy(*args):
        steps.append(args[-2])  # (..., steps, watch)
        return real(*args)

    monkeypatch.setattr(explicit, "_chunk", spy)
    one = ExplicitDynamics(record_every=42, chunk_steps=10**6).integrate(spec, law, protocol, progress=False)
    assert max(steps) == 42
    steps.clear()
    split = ExplicitDynamics(record_every=42, chunk_steps=7).integrate(spec, law, protocol, progress=False)
    assert max(steps) <= 7 and len(steps) > len(one["time_s"])
    for key in ("time_s", "sigma_A_MPa", "external_work_Nmm", "dissipated_energy_Nmm"):
        np.testing.assert_allclose(split[key], one[key], rtol=1e-12, atol=1e-12 * np.abs(one[key]).max())


def test_a_run_too_long_or_with_too_few_rows_is_refused_before_it_starts(bar):
    data, spec = bar
    law = materials.Elastic(materials.load_parameters().csl)
    protocol = uniaxial(data, 2.0, 2e-4, gauge=60.0)
    with pytest.raises(ValueError, match="max_steps"):
        ExplicitDynamics(max_steps=10).integrate(spec, law, protocol, progress=False)
    with pytest.raises(ValueError, match="record_every = 100000 records 1 row"):
        ExplicitDynamics(record_every=100_000, min_rows=10).integrate(spec, law, protocol, progress=False)
    with pytest.raises(ValueError, match="max_rows"):
        ExplicitDynamics(record_every=1, max_rows=5).integrate(spec, law, protocol, progress=False)
