"""The benchmark's NumPy baseline computes the same step as the JAX laws, so the
speed ratio it reports compares like with like."""

import sys
from pathlib import Path

import jax.numpy as jnp
import numpy as np
import pytest

import materials

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import numpy_laws  # noqa: E402
import strut_laws  # noqa: E402


@pytest.mark.parametrize("law_name", ["elastic", "csl", "csl-rate"])
def test_numpy_baseline_matches_law(paper, law_name):
    p = paper.csl
    struts, old, new = strut_laws.random_batch(5000, seed=3)
    l, l_a, l_c = (np.asarray(a) for a in (struts.l, struts.l_a, struts.l_c))
    law = materials.LAWS[law_name](p)
    state = law.init_state(struts)
    if law_name == "elastic":
        stress, _ = law.update(state, jnp.asarray(new), 0.0, 1e-2, struts)
        np.testing.assert_allclose(np.asarray(stress), numpy_laws.elastic(new, l, l_a, l_c, p), rtol=1e-13)
        return
    _, state = law.update(state, jnp.asarray(old), 0.0, 1e-2, struts)
    stress, new_state = law.update(state, jnp.asarray(new), 0.0, 1e-2, struts)
    ref_stress, ref_sigma = numpy_laws.csl(new, old, np.asarray(state.sigma), 1e-2, l, l_a, l_c, p,
                                           law_name == "csl-rate")
    np.testing.assert_allclose(np.asarray(new_state.sigma), ref_sigma, rtol=1e-11, atol=1e-12)
    np.testing.assert_allclose(np.asarray(stress), ref_stress, rtol=1e-11, atol=1e-12)
    # the batch exercises every regime: elastic (σ = trial), on the boundary (σ < trial), unloaded to 0
    E0 = numpy_laws.e0(l, l_a, l_c, p)
    eff = lambda e: np.sqrt(e[:, 0] ** 2 + p.alpha * (e[:, 1] ** 2 + e[:, 2] ** 2))
    trial = np.asarray(state.sigma) + E0 * (eff(new) - eff(old))
    assert np.any(ref_sigma == trial) and np.any(ref_sigma < trial - 1e-9) and np.any(ref_sigma == 0)


def test_benchmark_json_contract(tmp_path):
    f = tmp_path / "b.json"
    recs = strut_laws.main(["--sizes", "100", "--laws", "csl-rate", "--json", str(f)])
    import json

    data = json.loads(f.read_text())
    assert data == recs
    assert set(data[0]) >= {"law", "struts", "strut_updates_per_s", "baseline_strut_updates_per_s"}


def test_lattice_step_profile_reports_xla_ops(tmp_path):
    """The profiling tool finds the chunk's XLA ops (the strut scatter-adds among them) and
    ties them to the JAX operations they came from."""
    import json

    import lattice_step_profile

    f = tmp_path / "p.json"
    rec = lattice_step_profile.main(["--particles", "150", "--steps", "5", "--top", "60", "--json", str(f)])
    assert json.loads(f.read_text()) == rec
    assert rec["wall_s_per_step"] > 0 and rec["thread_ms_per_step"] > 0
    assert all(r["thread_ms_per_step"] >= 0 for r in rec["ops"])
    assert any(r["from"].endswith("scatter-add") for r in rec["ops"])
