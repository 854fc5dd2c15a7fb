"""The benchmark's NumPy baseline computes the same step as the JAX laws, so the
speed ratio it reports compares like with like."""

import jax.numpy as jnp
import numpy as np
import numpy_laws  # benchmarks/ is on pytest's pythonpath (pyproject.toml)
import pytest
import strut_laws

from cslbench import registry


@pytest.mark.parametrize("law_name", ["elastic", "csl", "csl-rate"])
def test_numpy_baseline_matches_law(paper, law_name):
    p = paper.csl
    struts, old, new = strut_laws.random_batch(5000, seed=3)
    l, l_a, l_c = (np.asarray(a) for a in (struts.l, struts.l_a, struts.l_c))
    law = registry.laws.get(law_name)(p)
    state = law.init_state(struts)
    if law_name == "elastic":
        stress, _ = law.update(state, jnp.asarray(new), 0.0, 1e-2, struts)
        np.testing.assert_allclose(np.asarray(stress), numpy_laws.elastic(new, l, l_a, l_c, p), rtol=1e-13)
        return
    _, state = law.update(state, jnp.asarray(old), 0.0, 1e-2, struts)
    stress, new_state = law.update(state, jnp.asarray(new), 0.0, 1e-2, struts)
    ref_stress, ref_sigma, ref_eps = numpy_laws.csl(
        new, numpy_laws.effective(old, p), np.asarray(state.sigma), 1e-2, l, l_a, l_c, p, law_name == "csl-rate"
    )
    np.testing.assert_allclose(np.asarray(new_state.sigma), ref_sigma, rtol=1e-11, atol=1e-12)
    np.testing.assert_allclose(np.asarray(new_state.eps), ref_eps, rtol=1e-14)
    np.testing.assert_allclose(np.asarray(stress), ref_stress, rtol=1e-11, atol=1e-12)
    # the batch exercises every regime: elastic (σ = trial), on the boundary (σ < trial), unloaded to 0
    E0 = numpy_laws.e0(l, l_a, l_c, p)
    trial = np.asarray(state.sigma) + E0 * (numpy_laws.effective(new, p) - numpy_laws.effective(old, p))
    assert np.any(ref_sigma == trial) and np.any(ref_sigma < trial - 1e-9) and np.any(ref_sigma == 0)


def test_benchmark_json_contract(tmp_path):
    f = tmp_path / "b.json"
    recs = strut_laws.main(["--sizes", "100", "--laws", "csl-rate", "--json", str(f)])
    import json

    data = json.loads(f.read_text())
    assert data == recs
    assert set(data[0]) >= {"law", "struts", "strut_updates_per_s", "baseline_strut_updates_per_s"}
    # every record says where it came from
    assert set(data[0]) >= {"commit", "date", "machine", "versions"}
    assert data[0]["machine"]["cores"] >= 1 and data[0]["versions"]["jaxlib"]


def test_performance_page_is_rendered_from_the_committed_records():
    """docs/performance.md is what ``python benchmarks/record.py`` makes of benchmarks/results/
    (rerun it after committing new records)."""
    import record

    assert record.PAGE.read_text() == record.render()
