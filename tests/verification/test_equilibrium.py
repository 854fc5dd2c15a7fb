"""The inertia-free integrator ``quasistatic`` (``integrators.Equilibrium``) answers with
equilibria: on a chain of struts in series its softening curve is the law's own, its
dissipation the law's fracture energy, and a snap-back is one recorded event whose released
energy is the area the equilibrium path curls back over."""

import numpy as np
import pytest
from helpers import WrappedLaw, exponential_softening, strut_chain

import materials
from integrators import ConvergenceError, Equilibrium, IntegrationError, Newton

PARAMS = materials.load_parameters().csl
LAW = materials.CSL(PARAMS)
LENGTH = 10.0  # mm, every strut of the chains: far below l_t (no long-strut reduction)
STABLE = [1.0, 50.0]
"""A weak strut (1 mm²) beside a stiff one: its softening is slower than the other's elastic
unloading, so the chain's descending branch is stable under displacement control."""
SNAPPING = [1.0] + [2.0] * 45
"""A weak strut and 45 in series at twice its area: their elastic energy at the peak exceeds
what the weak strut can give back on its way down, and the chain snaps back."""


def _chain_run(areas, max_strain, refine=1):
    spec, protocol = strut_chain(areas, length=LENGTH, max_strain=max_strain)
    out = Equilibrium(steps=50, refine=refine).integrate(spec, LAW, protocol, progress=False)
    E0 = float(np.asarray(LAW.elastic_stiffness(spec.struts))[0, 0])
    return out, E0


@pytest.fixture(scope="module")
def stable():
    return _chain_run(STABLE, 3e-3)


@pytest.fixture(scope="module")
def snapping():
    return _chain_run(SNAPPING, 1.5e-4)


def test_chain_softening_is_the_laws_own(stable):
    """At every row the weak strut's stress (load / area) is Eq 4's boundary at its strain, to
    1e-4 of σ_t; nothing snaps; every row is an equilibrium (residual and imbalance ≤ 1e-4 of
    the peak); the chain ends at 1e-4 of its peak, having dissipated the law's energy to its
    strain (to 1e-4) and G_t × area to 0.1 %."""
    out, E0 = stable
    sigma, strain = out["load_N"] / STABLE[0], out["strain_1"]
    expected, dissipated = exponential_softening(PARAMS, E0, LENGTH, strain)
    assert np.max(np.abs(sigma - expected)) < 1e-4 * PARAMS.sigma_t
    assert sigma.max() > 0.99 * PARAMS.sigma_t and sigma[-1] < 1e-4 * sigma.max()
    assert not out["snap_back"].any() and not out["released_energy_Nmm"].any()
    assert out["residual_ratio"].max() < 1e-4 and out["imbalance_ratio"].max() < 1e-4
    D = out["dissipated_energy_Nmm"][-1]
    assert D == pytest.approx(dissipated[-1] * LENGTH * STABLE[0], rel=1e-4)
    assert D == pytest.approx(PARAMS.G_t * STABLE[0], rel=1e-3)


def test_dissipation_is_located_in_the_strut_that_softens(stable):
    """The final snapshot's per-strut dissipation puts G_t × area (0.1 %) in the weak strut and
    nothing (1e-9 of it) in the stiff one, which stays elastic; the per-strut figures add up to
    the row's total."""
    out, _ = stable
    t, _, _, fields = out.snapshots[-1]
    each = fields["dissipated_energy_Nmm"]
    assert t == pytest.approx(out["time_s"][-1])
    assert each[0] == pytest.approx(PARAMS.G_t * STABLE[0], rel=1e-3)
    assert abs(each[1]) < 1e-9 * each[0]
    assert each.sum() == pytest.approx(out["dissipated_energy_Nmm"][-1], rel=1e-12)


def _released_by_the_snap(E0):
    """The energy the snapping chain releases, from Eq 4 alone: along its equilibrium path,
    parametrised by the weak strut's strain e, the end moves u(e) = e l + (n − 1) l σ(e) a₁ /
    (a₂ E0); past the peak u first falls, and the control holds u: the chain drops from the peak
    to the point e* > ε0 of the same u.  Released = −∫ F du along the path from ε0 to e*
    (F = σ a₁), the area the path curls back over."""
    n, a1, a2 = len(SNAPPING), SNAPPING[0], SNAPPING[1]
    e0 = PARAMS.sigma_t / E0
    e = np.linspace(e0, 40 * e0, 400_001)
    sigma, _ = exponential_softening(PARAMS, E0, LENGTH, e)
    u = e * LENGTH + (n - 1) * LENGTH * sigma * a1 / (a2 * E0)
    back = np.flatnonzero(u[1:] >= u[0])[0] + 1  # e*: the path is back at the peak's u
    F = sigma[: back + 1] * a1
    return -float(np.sum(0.5 * (F[1:] + F[:-1]) * np.diff(u[: back + 1])))


def test_snap_back_is_one_recorded_event(snapping):
    """The snapping chain crosses its snap-back in one row marked ``snap_back``: there the load
    falls from the peak to below a fifth of it.  The struts dissipate G_t × area (0.1 %); the
    energy released at the snap is −∫F du over the curled-back path of Eq 4 (2 %), and the
    external work is the sum of the two (0.2 %).  Before and after, every row is an
    equilibrium (1e-4 of the peak)."""
    out, E0 = snapping
    (k,) = np.flatnonzero(out["snap_back"])
    load = out["load_N"]
    assert load[k - 1] > 0.99 * PARAMS.sigma_t * SNAPPING[0] and load[k] < 0.2 * load[k - 1]
    D, R = out["dissipated_energy_Nmm"][-1], out["released_energy_Nmm"][-1]
    assert D == pytest.approx(PARAMS.G_t * SNAPPING[0], rel=1e-3)
    assert R == pytest.approx(_released_by_the_snap(E0), rel=2e-2)
    assert out["external_work_Nmm"][-1] == pytest.approx(D + R + out["elastic_energy_Nmm"][-1], rel=2e-3)
    assert out["released_energy_Nmm"][k - 1] == 0.0  # nothing released before the event
    assert out["residual_ratio"].max() < 1e-3 and out["imbalance_ratio"].max() < 1e-3


def test_newton_finds_no_neighbouring_equilibrium_at_the_snap():
    """Newton on the same chain stops at the snap-back (ConvergenceError): there is no
    equilibrium near the peak under the control, which is what the event marks."""
    spec, protocol = strut_chain(SNAPPING, length=LENGTH, max_strain=1.5e-4)
    with pytest.raises(ConvergenceError):
        Newton(steps=50).integrate(spec, LAW, protocol, progress=False)


def test_refined_chain_moves_less_than_its_tolerances(snapping):
    """``refine=2`` (twice the steps, half the load-change and equilibrium tolerances) moves
    the peak by < 0.2 %, the dissipated energy by < 0.05 % and the released energy by < 1 %."""
    out, _ = snapping
    fine, _ = _chain_run(SNAPPING, 1.5e-4, refine=2)
    assert fine["load_N"].max() == pytest.approx(out["load_N"].max(), rel=2e-3)
    for k, tol in (("dissipated_energy_Nmm", 5e-4), ("released_energy_Nmm", 1e-2)):
        assert fine[k][-1] == pytest.approx(out[k][-1], rel=tol)


RATE = 1e-3  # 1/s: the bar's loading rate in the lattice tests below


def _bar_run(bar, refine=1, steps=6, max_strain=1.2e-4, **protocol):
    from cslbench.protocols.lattice import uniaxial

    data, spec = bar
    law = materials.RateCSL(PARAMS)
    load = uniaxial(data, RATE, max_strain / RATE, gauge=60.0, **protocol)
    return Equilibrium(steps=steps, refine=refine).integrate(spec, law, load, progress=False)


def test_hinged_platen_carries_no_moment_in_equilibrium(bar):
    """A hinged platen in the load steps (its rotation one more unknown): at every row the
    moment about the hinge is below 1e-4 × load × half-width (it is a residual, solved to
    rtol), the platen tilts, and the fixed platen of the same run carries a moment 100× larger."""
    half_width = 15.0
    hinged, fixed = _bar_run(bar, platen="hinged"), _bar_run(bar)
    load = np.abs(hinged["sigma_A_MPa"][1:]) * 900.0
    assert np.max(np.abs(hinged["platen_moment_Nmm"][1:]) / (load * half_width)) < 1e-4
    assert np.max(np.abs(hinged["platen_rotation_rad"])) > 1e-7
    assert np.max(np.abs(fixed["platen_moment_Nmm"])) > 100 * np.max(np.abs(hinged["platen_moment_Nmm"]))
    assert hinged["imbalance_ratio"].max() < 1e-4


@pytest.mark.slow
def test_rate_jump_runs_the_drive_faster(bar):
    """A 1000× rate jump once the load fell below 0.97 of its peak: the driven end's speed
    (displacement step over time step) is 1000× what it was, and the law, which sees the step's
    rate, lifts the load above where it was when the jump fired (the paper's hardening after a
    jump up)."""
    out = _bar_run(bar, steps=20, max_strain=2.4e-4, jump=(0.97, 1000.0))
    t, s, u = out["time_s"], out["sigma_A_MPa"], out["end_displacement_mm"]
    speed = np.diff(u) / np.diff(t)
    (after,) = np.flatnonzero(speed > 10.0 * speed[0])[:1]  # the first step run at the new rate
    assert speed[after:] == pytest.approx(1000.0 * speed[0], rel=1e-6)
    assert s[after] < 0.97 * s[:after].max()  # it fired on the descending branch
    assert s[after + 1 :].max() > s[after]


def test_opening_control_follows_its_target(bar):
    """``uniaxial(control="opening")``: the gauge strain grows at the rate × L / gauge (its
    target from the drive time, to load_rtol at every row) while the platen's displacement is
    solved for, up to 1.2e-4 gauge strain (cracking, before the bar's peak: past it a crack
    outside the gauge would close the gauge instead)."""
    out = _bar_run(bar, control="opening", max_strain=6e-5)
    from integrators import LoadStepping

    target = [RATE * 120.0 / 60.0 * LoadStepping.displacement_factor(t, 0.0) for t in out["time_s"]]
    np.testing.assert_allclose(out["gauge_strain"], target, rtol=1e-5, atol=1e-12)
    assert out["end_displacement_mm"][-1] > out["gauge_strain"][-1] * 120.0  # the ends strain more


def test_opening_control_of_an_elastic_bar_is_its_platen_controlled_response(bar):
    """On an elastic (linear) lattice both controls give the same equilibria, scaled: the load
    per gauge strain of every opening-controlled row is the platen-controlled run's, to 1e-8,
    with the hinge's rotation an unknown beside the drive; Newton's bordered solve
    (``newton_correction`` with an ``Opening``) reaches it in one iteration from any trial."""
    from cslbench.protocols.lattice import uniaxial
    from integrators import Newton

    data, spec = bar
    law = materials.Elastic(PARAMS)
    runs = {}
    for control in ("platen", "opening"):
        load = uniaxial(data, RATE, 6e-5 / RATE, gauge=60.0, platen="hinged", control=control)
        runs[control] = Newton(steps=3, switch_after=1).integrate(spec, law, load, progress=False)
    slope = {c: r["sigma_A_MPa"][1:] / r["gauge_strain"][1:] for c, r in runs.items()}
    np.testing.assert_allclose(slope["opening"], slope["platen"][0], rtol=1e-8)
    assert np.all(runs["opening"]["iterations"][1:] <= 2)  # one bordered Newton step, one check


@pytest.mark.slow
def test_refine_converges_the_bars_peak(bar):
    """The rate-dependent bar pulled past its peak: its peak σ_A moves by < 0.5 % from
    ``refine=1`` to ``refine=2``, and every row of both is an equilibrium to 1e-3 of the peak."""
    runs = [_bar_run(bar, refine=k, steps=16, max_strain=1.8e-4, stop_fraction=0.95) for k in (1, 2)]
    peaks = [r["sigma_A_MPa"].max() for r in runs]
    assert peaks[1] == pytest.approx(peaks[0], rel=5e-3)
    assert all(r["imbalance_ratio"].max() < 1e-3 for r in runs)
    assert runs[0]["sigma_A_MPa"][-1] < 0.96 * peaks[0]  # past the peak


class _Stiffer(WrappedLaw):
    """A law ``factor`` times stiffer than the elastic stiffness it reports (the relaxation's
    preconditioner), as a strut of the rate-dependent law is on its boundary at a small Δε."""

    factor: float

    def update(self, state, strain, t, dt, struts):
        stress, new = self.inner.update(state, strain, t, dt, struts)
        return self.factor * stress, new


def test_stiffened_preconditioner_relaxes_a_law_stiffer_than_elastic():
    """The relaxation preconditioned with the elastic K overshoots where the law is 20× stiffer
    (its iterates run wild; without the Newton finish the run stops); ``stiffen`` relaxes the stalled step
    again with each strut's max(k_el, |tangent|), and every row is then the series springs'
    load 20 E0 u / (l (1/a1 + 1/a2)) to the convergence test's 1e-5."""
    areas, factor, max_strain = [1.0, 50.0], 20.0, 2e-5
    spec, protocol = strut_chain(areas, length=LENGTH, max_strain=max_strain)
    law = _Stiffer(LAW, factor)
    with pytest.raises(IntegrationError):  # the iterates run wild, or stall
        Equilibrium(steps=4, newton_iter=0, stiffen=False).integrate(spec, law, protocol, progress=False)
    out = Equilibrium(steps=4, newton_iter=0).integrate(spec, law, protocol, progress=False)
    E0 = float(np.asarray(LAW.elastic_stiffness(spec.struts))[0, 0])
    u = out["time_s"] / out["time_s"][-1] * max_strain * LENGTH * len(areas)
    expected = factor * E0 * u / (LENGTH * sum(1.0 / a for a in areas))
    np.testing.assert_allclose(out["load_N"], expected, rtol=1e-5, atol=1e-9)
    assert out["residual_ratio"].max() < 1e-5


@pytest.mark.slow
def test_notched_fast_rate_softens_to_one_percent_in_equilibrium():
    """The 0.3 notched specimen at the study's fast rate (0.1 mm/s over its height, opening
    control, hinged, ``dilger-calibrated``), where struts on their boundary at a small Δε are
    up to 20× stiffer than elastic: the run goes to ≤ 1 % of its peak (it stopped at 41 %
    before ``stiffen``), every row within the acceptance (largest residual ≤ 0.5 % of the
    largest load), and the energy identity of the load steps holds at the platen: its work is
    the struts' dissipation plus the energy released at snap-backs plus the elastic energy left,
    to 2 % (what is left over is the work of the accepted steps' residual forces). The work of
    fracture over the gauge is not that sum: the material outside the gauge keeps the work it
    took where it is left holding elastic energy, and it is at most the platen's work."""
    from cslbench.jobs.lattice import lattice_run
    from cslbench.specimens import Notched
    from cslbench.studies.notched import fracture_energy

    run = lattice_run(specimen="notched", mode="tension", rate=1.494e-3, params="dilger-calibrated",
                      platen="hinged", control="opening", integrator="quasistatic", particles_scale=0.3,
                      max_strain=1e-2, stop_fraction=0.01, snapshots=0)  # fmt: skip
    d = run.data
    wof = fracture_energy(d, Notched().scaled(0.3).ligament_area_mm2)
    assert wof["end_fraction_of_peak"] <= 0.01 and not wof["tail_extrapolated"]
    assert d["residual_ratio"].max() <= 5e-3
    end = d.iloc[-1]
    parts = end["dissipated_energy_Nmm"] + end["released_energy_Nmm"] + end["elastic_energy_Nmm"]
    assert end["external_work_Nmm"] == pytest.approx(parts, rel=2e-2)
    assert wof["fracture_energy_N_per_m"] * Notched().scaled(0.3).ligament_area_mm2 * 1e-3 <= end["external_work_Nmm"]
