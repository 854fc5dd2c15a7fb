"""The load-stepped relaxation finds the static equilibrium: ``SteppedRelaxation``
reproduces the sparse linear solve on an elastic bar, solves Newton's equations where Newton
converges and goes on past the snap-back where Newton stops."""

import numpy as np
import pytest
from helpers import assert_clapeyron

import materials
from cslbench.protocols.lattice import uniaxial


def _common(a, b):
    """Indices of the rows of runs a and b at the same times (a cut-back adds rows)."""
    ta, tb = np.round(a["time_s"] * 1e12), np.round(b["time_s"] * 1e12)
    return np.flatnonzero(np.isin(ta, tb)), np.flatnonzero(np.isin(tb, ta))


def test_stepped_integrator_elastic_equals_direct_solve(bar):
    """``SteppedRelaxation`` with the Elastic law: σ_A = E ε of the direct sparse solve at
    every step and σ_R = σ_A (the predictor solves a linear step exactly)."""
    from cslbench.analysis import uniaxial_elastic
    from integrators import SteppedRelaxation

    data, spec = bar
    law = materials.Elastic(materials.load_parameters().csl)
    direct = uniaxial_elastic(data, np.asarray(law.elastic_stiffness(spec.struts)), strain=1e-4)
    out = SteppedRelaxation(steps=5).integrate(spec, law, uniaxial(data, 1.0, 1e-4, gauge=60.0), progress=False)
    np.testing.assert_allclose(out["sigma_A_MPa"][1:], direct["E_MPa"] * out["time_s"][1:], rtol=1e-6)
    np.testing.assert_allclose(out["sigma_R_MPa"][1:], out["sigma_A_MPa"][1:], rtol=1e-6)
    assert out["iterations"].max() == 0 and out["residual_ratio"].max() < 1e-9
    assert_clapeyron(out, 30.0 * 30.0)


def test_stepped_integrator_solves_newtons_equations(bar):
    """The stepped relaxation and Newton solve the same equations of each load step (the
    law from the step's start with the step's Δt): on the rate-dependent law's way up to
    7.2 MPa, with struts cracking, the two σ_A agree to 1e-4 of the largest at every common
    step, and each is in equilibrium (σ_A = σ_R)."""
    from integrators import Newton, SteppedRelaxation

    data, spec = bar
    law = materials.RateCSL(materials.load_parameters().csl)
    load = uniaxial(data, 0.2, 1e-4 / 0.2, gauge=60.0)
    newton = Newton(steps=20, rtol=1e-5).integrate(spec, law, load, progress=False)
    stepped = SteppedRelaxation(steps=20).integrate(spec, law, load, progress=False)
    i, j = _common(newton, stepped)
    top = newton["sigma_A_MPa"].max()
    assert top > 7.0 and len(i) >= 20
    assert np.max(np.abs(newton["sigma_A_MPa"][i] - stepped["sigma_A_MPa"][j])) < 1e-4 * top
    assert np.max(np.abs(stepped["sigma_A_MPa"] - stepped["sigma_R_MPa"])) < 1e-3 * top
    secant = stepped["sigma_A_MPa"][1:] / stepped["time_s"][1:]
    assert secant[-1] < 0.8 * secant[0]  # cracking, not an elastic check


def test_stepped_integrator_passes_the_snap_back(bar):
    """Rate-independent CSL in tension, where Newton stops at the peak (the bar snaps
    back, README): the stepped relaxation carries on to half the peak on the descending branch,
    in equilibrium (σ_A = σ_R within 2 % of the peak at every row), and before the peak it
    follows Newton's converged steps to 1e-4."""
    from integrators import Newton, SteppedRelaxation

    data, spec = bar
    law = materials.CSL(materials.load_parameters().csl)
    load = uniaxial(data, 0.2, 2.5e-4 / 0.2, gauge=60.0, stop_fraction=0.5)
    out = SteppedRelaxation(steps=50).integrate(spec, law, load, progress=False)
    s_a, s_r = out["sigma_A_MPa"], out["sigma_R_MPa"]
    k = int(np.argmax(s_a))
    assert 0 < k < len(s_a) - 1 and s_a[-1] < 0.5 * s_a[k]
    assert np.max(np.abs(s_a - s_r)) < 0.02 * s_a[k]
    # energies: up to the peak every step converged to rtol, so the supports' work equals the
    # elastic + dissipated energy (the struts' internal work) to the residual forces' work
    # (measured ≤ 1e-5 of it); the law dissipates, never gives back (D non-decreasing), and
    # past the peak the cracks take the stored energy (elastic falls, dissipated rises)
    W, E, D = out["external_work_Nmm"], out["elastic_energy_Nmm"], out["dissipated_energy_Nmm"]
    assert np.max(np.abs(W - E - D)[: k + 1]) < 1e-4 * W[k]
    assert np.all(np.diff(D) >= -1e-9 * W[-1]) and D[k] > 0
    assert E[-1] < E[k] and D[-1] > D[k] + 0.5 * (E[k] - E[-1])
    # Newton over the first 16 steps (to 0.8e-4, short of the peak at ≈ 1e-4): no snap-back yet
    pre = uniaxial(data, 0.2, 0.8e-4 / 0.2, gauge=60.0)
    newton = Newton(steps=16, rtol=1e-5).integrate(spec, law, pre, progress=False)
    i, j = _common(newton, out)
    assert len(i) == 17
    assert np.max(np.abs(newton["sigma_A_MPa"][i] - s_a[j])) < 1e-4 * s_a[k]


def test_stepped_integrator_settings_are_validated():
    from integrators import SteppedRelaxation

    # a rate jump and a hinged platen are run, not refused (tests/verification/test_equilibrium.py)
    for kw, name in [
        ({"momentum": 1.0}, "momentum"),
        ({"momentum": -0.1}, "momentum"),
        ({"accept": 0.0}, "accept"),
        ({"accept": 1.0}, "accept"),
        ({"accept_local": 0.0}, "accept_local"),
        ({"patience": 0}, "patience"),
        ({"steps": 0}, "steps"),
        ({"refine": 0}, "refine"),
        ({"max_load_change": 1.0}, "max_load_change"),
        ({"newton_iter": -1}, "newton_iter"),
    ]:
        with pytest.raises(ValueError, match=f"{name} = "):
            SteppedRelaxation(**kw)


def test_stepped_acceptance_tells_chatter_from_a_snap():
    """Hand-made forces on 4 particles, the axial DOFs of particles 0 and 3 prescribed with
    reactions ±100 N (load 100 N): a chattering strut between particles 1 and 2 (±4 N,
    equal and opposite) leaves the ends balanced and is acceptable (4 N <= 5 % of the load);
    an unbalanced 2 N (the ends' reactions differ by 2 % of the load, as mid-snap) is not."""
    from integrators import SteppedRelaxation

    integ = SteppedRelaxation()
    pdof = np.array([2, 3 * 6 + 2])
    from integrators import Unknowns

    unknowns = Unknowns(24, pdof)
    f = np.zeros(24)
    f[pdof] = [-100.0, 100.0]
    chatter = f.copy()
    chatter[[6 + 2, 12 + 2]] = [4.0, -4.0]
    assert integ._misfit(chatter, 4.0, unknowns, 0.0) == pytest.approx(4.0 / (0.05 * 100.0))
    snap = f.copy()
    snap[6 + 2] = 2.0
    assert integ._misfit(snap, 2.0, unknowns, 0.0) == pytest.approx(2.0 / (0.01 * 100.0))
    # after the peak the load of the run so far sets the scale
    assert integ._misfit(snap, 2.0, unknowns, 400.0) == pytest.approx(2.0 / (0.01 * 400.0))
