"""``refine`` K on every integrator divides its numerical resolution by K, and a resolved answer
does not move with it."""

import numpy as np
import pytest
from helpers import strut_chain

import cslbench
import materials
from cslbench import protocols
from integrators import DynamicRelaxation, ExplicitDynamics, StrutControl

PARAMS = materials.load_parameters()


def _strut(law, refine, strain_step):
    pr = protocols.monotonic("tension", 1e-3, max_strain=4e-4, alpha=PARAMS.csl.alpha, strain_step=strain_step)
    return cslbench.run(cslbench.SingleStrut(), law, StrutControl(refine=refine), pr).data


def test_strut_refine_keeps_the_protocol_rows():
    """K substeps per protocol step, the rows those of the protocol's times: for the elastic law
    the rows are identical (a linear law has no step error), and so they are to 1e-9 for the
    rate-dependent law under monotonic strain control (its boundary is a function of the strain,
    its rate the step's Δε/Δt, which the substeps share): that answer is converged at K = 1."""
    for law in (materials.Elastic(PARAMS.csl), materials.RateCSL(PARAMS.csl)):
        a, b = _strut(law, 1, 2e-5), _strut(law, 4, 2e-5)
        np.testing.assert_array_equal(a["time_s"], b["time_s"])
        top = a["effective_stress_MPa"].abs().max()
        np.testing.assert_allclose(a["effective_stress_MPa"], b["effective_stress_MPa"], rtol=0, atol=1e-9 * top)
        assert top > 0


@pytest.fixture(scope="module")
def chain():
    return strut_chain([1.0, 50.0], max_strain=2e-5, rate=1.0)


def test_explicit_refine_halves_the_time_step(chain):
    spec, protocol = chain
    law = materials.Elastic(PARAMS.csl)
    runs = [ExplicitDynamics(refine=k, rows=5).integrate(spec, law, protocol, progress=False) for k in (1, 2)]
    assert runs[1].info["dt_s"] == pytest.approx(0.5 * runs[0].info["dt_s"], rel=1e-12)
    assert runs[1].info["steps"] >= 2 * runs[0].info["steps"] - 1


def test_dynamic_relaxation_refine_drives_k_times_slower(chain):
    """K × the periods: the time scale (physical time per unit of integration time) is 1/K."""
    spec, protocol = chain
    law = materials.Elastic(PARAMS.csl)
    scales = [DynamicRelaxation(refine=k, periods=2.0).settings(spec, law, protocol).time_scale for k in (1, 2)]
    assert scales[1] == pytest.approx(0.5 * scales[0], rel=1e-12)


@pytest.mark.parametrize("cls", [StrutControl, ExplicitDynamics, DynamicRelaxation])
@pytest.mark.parametrize("bad", [0, -1, 1.5, True])
def test_refine_must_be_a_positive_integer(cls, bad):
    with pytest.raises(ValueError, match="refine"):
        cls(refine=bad)
