"""Forward-mode derivatives through whole lattice runs against central finite differences of
the same runs (the independent truth of a derivative)."""

import dataclasses

import numpy as np
import pytest

import materials
from cslbench import registry
from cslbench.calibration import law_tangents, values, with_values
from cslbench.calibration.quantities import COLUMNS, RunRows, derivative_caveat, measure
from cslbench.protocols.lattice import uniaxial
from integrators import DynamicRelaxation, SteppedRelaxation

FREE = ("csl.E_a", "csl.sigma_t", "csl.c0")
BASE = materials.load_parameters("cusatis2011-si")


def _run(bar, integrator, ps, protocol, free=()):
    data, spec = bar
    law = registry.build_law("csl-rate", ps, protocol)
    if free:
        integrator = dataclasses.replace(integrator, material_tangents=law_tangents(
            lambda p: registry.build_law("csl-rate", p, protocol), ps, free))  # fmt: skip
    return integrator.integrate(spec, law, protocol, progress=False)


def _fd(bar, integrator, protocol, name, h, row):
    out = []
    for sign in (1, -1):
        ps = with_values(BASE, [name], values(BASE, [name]) * np.exp(sign * h))
        out.append(_run(bar, integrator, ps, protocol)["sigma_A_MPa"][row])
    return (out[0] - out[1]) / (2 * h)


@pytest.fixture(scope="module")
def tension(bar):
    data, _ = bar
    # 26 steps of 1e-5 to 2.6e-4: this bar's tensile peak (the rate-dependent law at 1e-3/s)
    # is at 2.5e-4, after the struts have been cracking since about 1.4e-4 (the step matters:
    # with steps of 2e-5 this bar localises at 2.2e-4)
    return uniaxial(data, 1e-3, 2.6e-4 / 1e-3, ramp=0.0, gauge=80.0)


def _strength(out):
    rows = RunRows(
        {k: np.asarray(out[k]) for k in COLUMNS},
        None,
        1.0,
        1.0,
        residual_ratio=np.asarray(out["residual_ratio"]),
        rtol=1e-9,
    )
    if out.tangents is not None:
        rows.tangents = {k: np.asarray(out.tangents[k]) for k in COLUMNS}
    return rows


@pytest.mark.parametrize(
    "free",
    [("csl.sigma_t",), pytest.param(FREE, marks=pytest.mark.slow)],  # 3 runs by default, 7 in all
)
def test_load_stepping_derivatives_match_central_differences(bar, tension, free):
    """Direct differentiation of the load-stepped equilibria, every step converged, against
    central differences (step 1e-5 in log p): the stress at a pre-peak step where struts crack
    (within 1e-3), and the strength, the vertex of the parabola through the rows about the
    peak (within 5 %, the issue's bar; it is what the fit uses where the steps converged)."""
    integ = SteppedRelaxation(steps=26, rtol=1e-9, max_iter=2000, patience=2000)
    out = _run(bar, integ, BASE, tension, free)
    sigma = np.asarray(out["sigma_A_MPa"])
    assert int(np.argmax(sigma)) == 25  # the peak is resolved: one row after it
    pre = 20  # 2e-4
    assert sigma[pre] < 0.95 * pre * sigma[1]  # struts have cracked by then: below the elastic line
    value, jvp = measure("strength", [_strength(out)])
    assert derivative_caveat("strength", [_strength(out)]) is None
    for j, name in enumerate(free):
        runs = []
        for sign in (1, -1):
            ps = with_values(BASE, [name], values(BASE, [name]) * np.exp(sign * 1e-5))
            runs.append(_run(bar, integ, ps, tension))
        fd = (runs[0]["sigma_A_MPa"][pre] - runs[1]["sigma_A_MPa"][pre]) / 2e-5
        d = out.tangents["sigma_A_MPa"][pre, j]
        assert abs(d - fd) <= 1e-3 * max(abs(fd), 1e-3 * sigma[pre]), (name, d, fd)
        fd = (measure("strength", [_strength(runs[0])])[0] - measure("strength", [_strength(runs[1])])[0]) / 2e-5
        assert abs(jvp[j] - fd) <= 0.05 * max(abs(fd), 1e-3 * value), (name, jvp[j], fd)


@pytest.mark.slow  # 40 s; the load-stepping derivatives above are the default suite's check
def test_relaxation_derivatives_match_central_differences_before_cracking(bar):
    """Forward-mode through dynamic relaxation's explicit chunks, the settings (dt, damping,
    time scale) held: the elastic stress at a fixed time, against central differences."""
    data, spec = bar
    protocol = uniaxial(data, 1e-3, 4e-5 / 1e-3, ramp=0.0, gauge=80.0)
    law = registry.build_law("csl-rate", BASE, protocol)
    explicit = DynamicRelaxation(periods=10.0, record_every=50).settings(spec, law, protocol)
    from integrators.explicit import stable_time_step

    explicit = dataclasses.replace(explicit, dt=0.8 * stable_time_step(spec, law, np.asarray(spec.mass)))
    out = _run(bar, explicit, BASE, protocol, ("csl.E_a", "csl.E_c"))
    for j, name in enumerate(("csl.E_a", "csl.E_c")):
        fd = _fd(bar, explicit, protocol, name, 1e-5, -1)
        jvp = out.tangents["sigma_A_MPa"][-1, j]
        assert abs(jvp - fd) <= 1e-3 * abs(fd), (name, jvp, fd)


def test_law_tangent_is_the_parameter_itself_for_a_plain_field():
    """d law / d log p of a law that holds the parameter as a field is p on that field only."""
    t = law_tangents(lambda p: registry.build_law("csl", p), BASE, ("csl.G_s",))
    assert float(t.params.G_s[0]) == pytest.approx(BASE.csl.G_s)
    assert t.params.G_t is None  # no dependence: no tangent (a zero to the integrators)


PRISM = dict(
    specimen="prism",
    mode="compression",
    rate=3.3e-5,
    integrator="quasistatic",
    particles_scale=0.15,
    seed=0,
    stop_fraction=0.8,
    snapshots=0,
)
PRISM_FREE = ("csl.sigma_t", "csl.G_t")
PRISM_STEP = np.log(1.01)
"""Central differences over ±1 % in p: far above the runs' own noise (rtol 1e-5), small enough
that the struts fail in the same order."""


@pytest.mark.slow  # five 0.15-scale prism runs to past the compressive peak (about 40 min on 2 cores)
@pytest.mark.xfail(
    strict=True,
    reason="measured: forward mode gives d f_c/d log sigma_t = -13 275 MPa (secants: about +29) through the "
    "75 chattering steps accepted above rtol before the peak (docs/known-issues.md)",
)
def test_quasistatic_prism_strength_derivative_matches_central_differences():
    """The calibration's f_c target as it runs it (the 0.15-scale prism, compression at
    3.3e-5/s, the default inertia-free integrator, ``dilger-calibrated``): its forward-mode
    derivative is the derivative of the path, within 5 % of central differences for σ_t and
    G_t.  Measured: the run accepts chattering steps before the peak (step 49 at a residual
    ratio of 3.1e-4 against rtol 1e-5), so ``derivative_caveat`` sends this target to secants,
    and the forward-mode derivative through them is orders of magnitude off: xfail until the
    chatter is settled (docs/known-issues.md)."""
    from cslbench.jobs.lattice import lattice_run
    from cslbench.specimens import Prism

    start = materials.load_parameters("dilger-calibrated")
    prism = Prism().scaled(PRISM["particles_scale"])

    def rows(res):
        return RunRows.from_result(res, prism.loaded_area_mm2, prism.gauge_mm)

    res = rows(lattice_run(params=start, differentiate=PRISM_FREE, **PRISM))
    print("derivative caveat:", derivative_caveat("strength", [res]))
    value, jac = measure("strength", [res])
    for j, name in enumerate(PRISM_FREE):
        sides = []
        for sign in (1, -1):
            ps = with_values(start, [name], values(start, [name]) * np.exp(sign * PRISM_STEP))
            sides.append(measure("strength", [rows(lattice_run(params=ps, **PRISM))])[0])
        fd = (sides[0] - sides[1]) / (2 * PRISM_STEP)
        print(
            f"{name}: f_c {value:.4f} MPa, at ±1 % {sides[0]:.4f} / {sides[1]:.4f} MPa; "
            f"jax {jac[j]:.4f}, central {fd:.4f} MPa per log p"
        )
        assert abs(jac[j] - fd) <= 0.05 * abs(fd), (name, jac[j], fd)
