"""The benchmark's NumPy baseline computes the same step as the JAX laws, so the
speed ratio it reports compares like with like."""

import sys
from pathlib import Path

import jax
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
    ref_stress, ref_sigma, ref_eps = numpy_laws.csl(new, numpy_laws.effective(old, p), np.asarray(state.sigma), 1e-2,
                                                    l, l_a, l_c, p, law_name == "csl-rate")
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


def test_polynomial_math_matches_numpy():
    """The branch-free exp/log/atan of the vectorization study are exact to 2 ulp over
    their whole ranges (a wrong coefficient or reduction would show at 1e-10 or worse)."""
    import law_vectorization as lv

    rng = np.random.default_rng(0)
    x = np.concatenate([np.linspace(-707.0, 709.0, 20001), rng.normal(size=5000) * 5, [0.0, -1e-300, 1e-300]])
    np.testing.assert_allclose(np.asarray(lv.exp_poly(jnp.asarray(x))), np.exp(x), rtol=5e-16, atol=0)
    assert np.all(np.asarray(lv.exp_poly(jnp.asarray([-709.0, -1e4]))) == 0.0)
    z = np.concatenate([1 + np.logspace(-16, 0, 2000), np.logspace(0, 300, 20000), [1.0, np.sqrt(2.0)]])
    # absolute error relative to max(1, ln z): near z = 1 the relative error of ln z grows for any
    # evaluation from z (ln(1 + δ) = δ, and z carries only one ulp of δ)
    err = np.abs(np.asarray(lv.log_ge1(jnp.asarray(z))) - np.log(z)) / np.maximum(1.0, np.log(z))
    assert np.max(err) < 5e-16
    t = np.concatenate([np.linspace(-50.0, 50.0, 20001), np.logspace(-300, 300, 4000), -np.logspace(-300, 300, 4000),
                        [0.0, 1.0, -1.0, np.tan(np.pi / 8)]])
    np.testing.assert_allclose(np.asarray(lv.atan_poly(jnp.asarray(t))), np.arctan(t), rtol=5e-16, atol=0)


def test_law_vectorization_variants_agree(tmp_path):
    """The vectorizable variant of the law computes the library law's stresses, and the
    swap of its functions is undone afterwards."""
    import json

    import law_vectorization as lv
    import materials.effective as effective

    before = effective.coupling_angle
    rec = lv.main(["--struts", "2000", "--repeats", "2", "--lattice", "300", "--lattice-steps", "20",
                   "--json", str(tmp_path / "v.json")])
    assert json.loads((tmp_path / "v.json").read_text()) == rec
    assert rec["max_relative_stress_difference"] < 1e-12
    # in the elastic start of a lattice run the swapped law moves the particles the same
    assert rec["lattice"]["max_relative_q_difference"] < 1e-12 and rec["lattice"]["speedup"] > 0
    assert rec["as_is_s"] > 0 and rec["vectorizable_s"] > 0
    assert effective.coupling_angle is before
    # and the swap is real: the law traced inside it builds exponents from bits (exp_poly, log_ge1)
    law = materials.RateCSL(materials.load_parameters().csl)
    struts, old, new = strut_laws.random_batch(10)
    state = law.init_state(struts)
    trace = lambda: str(jax.make_jaxpr(lambda e: law.update(state, e, 0.0, 1e-3, struts)[0])(jnp.asarray(new)))
    with lv.swapped_math():
        assert "bitcast_convert_type" in trace()
    assert "bitcast_convert_type" not in trace()


def test_host_devices_split_reaches_the_same_motion(tmp_path):
    """The two-host-device measurement runs both variants (each in its own process) and
    they move the particles identically up to the reordering of the force sums."""
    import json

    import host_devices

    rec = host_devices.main(["--particles", "150", "--steps", "5", "--rounds", "1", "--json", str(tmp_path / "h.json")])
    assert json.loads((tmp_path / "h.json").read_text()) == rec
    assert rec["max_relative_dq_difference"] < 1e-9
    assert rec["one_device_s_per_step"][0] > 0 and rec["two_devices_s_per_step"][0] > 0


def test_morton_renumbering_is_the_same_lattice():
    """``particle_order.renumbered`` only relabels: the same struts between the same points,
    aggregates still first, and the same elastic modulus (a direct solve on each numbering)."""
    import particle_order
    from cslbench.lattice import LatticeSpecimen, uniaxial_elastic
    from lattice_step import cube

    data = cube(300)
    new = particle_order.renumbered(data)
    assert not np.array_equal(new.positions, data.positions)
    pairs = lambda d: np.sort(np.round(np.sort(d.positions[d.ends], axis=1).reshape(len(d.ends), 6), 9), axis=0)
    np.testing.assert_array_equal(pairs(new), pairs(data))
    na = data.n_aggregate  # aggregates still first: the same diameters among the first na
    np.testing.assert_array_equal(np.sort(new.diameters[:na]), np.sort(data.diameters[:na]))
    law = materials.Elastic(materials.load_parameters().csl)
    E = [uniaxial_elastic(d, np.asarray(law.elastic_stiffness(LatticeSpecimen.from_data(d).struts)))["E_MPa"]
         for d in (data, new)]
    assert E[1] == pytest.approx(E[0], rel=1e-9)


def test_kinematics_forms_agree():
    """The benchmark's previous (lever-arm) kinematics and the library's w-form give the same
    strains and forces to rounding, so ``kinematics_forms.py`` times one computation."""
    import kinematics_forms

    from cslbench.kinematics import strut_forces, strut_frames, strut_strains

    rng = np.random.default_rng(5)
    x = rng.uniform(-80, 80, size=(40, 3))
    ends = np.array([(a, b) for a in range(40) for b in range(a + 1, 40) if rng.random() < 0.2])
    frames = strut_frames(x[ends[:, 0]], x[ends[:, 1]])
    l = np.linalg.norm(x[ends[:, 1]] - x[ends[:, 0]], axis=1)
    c = x[ends[:, 0]] + frames[:, 0] * (l * rng.uniform(0.2, 0.8, size=len(l)))[:, None]
    area = rng.uniform(1, 50, size=len(l))
    u, th = jnp.asarray(rng.normal(size=x.shape) * 1e-2), jnp.asarray(rng.normal(size=x.shape) * 1e-3)
    sigma = jnp.asarray(rng.normal(size=(len(l), 3)))
    new, old = strut_strains(u, th, ends, x, c, frames, l), kinematics_forms.lever_arm_strains(u, th, ends, x, c, frames, l)
    np.testing.assert_allclose(np.asarray(new), np.asarray(old), rtol=0, atol=1e-14 * float(jnp.max(jnp.abs(old))))
    for a, b in zip(strut_forces(sigma, area, ends, x, c, frames, len(x)),
                    kinematics_forms.lever_arm_forces(sigma, area, ends, x, c, frames, len(x))):
        np.testing.assert_allclose(np.asarray(a), np.asarray(b), rtol=0, atol=1e-13 * float(jnp.max(jnp.abs(b))))


def test_nested_dissection_orders_every_node_with_separators_last():
    """benchmarks/stepped_solve.py's ordering of a 12 x 12 grid graph: a permutation, and
    the last nodes (the top separator) split the rest into two halves with no edge between."""
    import scipy.sparse as sp
    import stepped_solve

    m = 12
    xy = np.array([(i, j, 0.0) for i in range(m) for j in range(m)], dtype=float)
    idx = np.arange(m * m).reshape(m, m)
    edges = np.concatenate([np.c_[idx[:-1].ravel(), idx[1:].ravel()], np.c_[idx[:, :-1].ravel(), idx[:, 1:].ravel()]])
    g = sp.coo_matrix((np.ones(len(edges)), tuple(edges.T)), shape=(m * m, m * m))
    g = (g + g.T).tocsr()
    order = stepped_solve.nested_dissection(g, xy, leaf=8)
    assert np.array_equal(np.sort(order), np.arange(m * m))
    sep = order[-m:]  # a straight cut of the grid: one column of m nodes
    assert np.ptp(xy[sep, 0]) == 0.0
    rest = np.setdiff1d(np.arange(m * m), sep)
    left, right = rest[xy[rest, 0] < xy[sep[0], 0]], rest[xy[rest, 0] > xy[sep[0], 0]]
    assert len(left) + len(right) == len(rest) and g[left][:, right].nnz == 0


def test_frame_products_time_the_same_motion(tmp_path):
    """``frame_products.py`` on a small cube: the three forms of the frame products move the
    lattice the same (20 steps of its elastic start) and the swap is undone."""
    import json

    import frame_products

    import cslbench.kinematics as kinematics
    import integrators.explicit as explicit

    before = {k: getattr(kinematics, k) for k in ("to_local", "to_global", "fenced")}
    chunk = explicit._chunk
    rec = frame_products.main(["--particles", "300", "--calls", "2", "--json", str(tmp_path / "f.json")])
    assert json.loads((tmp_path / "f.json").read_text()) == rec
    assert [r["form"] for r in rec["rows"]] == ["fenced columns", "batched dot", "unfenced columns"]
    for row in rec["rows"][1:]:
        assert row["q_difference"] < 1e-12 and row["fastest_s_per_step"] > 0
    assert {k: getattr(kinematics, k) for k in before} == before and explicit._chunk is chunk


def test_angle_forms_time_the_same_motion(tmp_path):
    """``angle_forms.py`` on a small cube: the three ω forms move the lattice the same (its
    elastic start, 20 steps), the swap is undone, and the library's form is within 4 ulp of
    NumPy at both vector widths it reports (the case-split form within 2)."""
    import json

    import angle_forms
    import integrators.explicit as explicit
    import materials.effective as effective

    before, chunk = effective.coupling_angle, explicit._chunk
    rec = angle_forms.main(["--particles", "300", "--calls", "2", "--json", str(tmp_path / "a.json")])
    assert json.loads((tmp_path / "a.json").read_text()) == rec
    assert [r["form"] for r in rec["rows"]] == ["atan_from_hypot", "case_split", "jnp.arctan"]
    for row in rec["rows"][1:]:
        assert row["q_difference"] < 1e-12 and row["fastest_s_per_step"] > 0
    for width in ("default", "width_512"):
        assert rec["angle_errors"][f"atan_from_hypot/{width}"]["max_ulp"] <= 4
        assert rec["angle_errors"][f"case_split/{width}"]["max_ulp"] <= 2
    assert effective.coupling_angle is before and explicit._chunk is chunk
