"""3D lattices: mix design, placement, tessellation, masses, kinematics, elastic response."""

import json
import math

import jax.numpy as jnp
import meshio
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.spatial.distance import pdist

import materials
from cslbench.analysis import gauge_strain, uniaxial_elastic
from cslbench.cli import main
from cslbench.io import write_vtk
from cslbench.lattice import MixDesign, PlacementError, Shape, build_lattice, notched, place_particles, prism
from cslbench.lattice.geometry import in_void
from cslbench.lattice.tessellation import delaunay, tessellate
from cslbench.protocols.lattice import supports
from cslbench.specimens import LatticeSpecimen, stiffness_matrix

SMALL = Shape((40.0, 40.0, 60.0))


@pytest.fixture(scope="module")
def mix():
    return MixDesign.from_toml()


@pytest.fixture(scope="module")
def small(mix):
    return build_lattice(SMALL, mix, seed=5)


@pytest.fixture(scope="module")
def dilger_prism():
    return prism(11)


def test_dilger_counts(mix):
    counts = mix.particle_counts(60 * 60 * 240.0)
    m_a = 5.5 * 320e-12 * 864000.0  # t
    for d, j in zip((16, 10, 8, 7, 5, 4), (0.12, 0.12, 0.07, 0.07, 0.06, 0.07)):
        assert counts[float(d)] == round(j * m_a / (2880e-12 * math.pi * d**3 / 6))
    assert 1900 < sum(counts.values()) < 2200  # the paper: about 2000 particles
    assert mix.aggregate_volume_fraction == pytest.approx(0.51 * 5.5 * 320 / 2880)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(aggregate_cement_ratio=-1.0), "aggregate_cement_ratio"),
        (dict(cement_content_kg_m3=0.0), "cement_content_kg_m3"),
        (dict(sieve_mm=(4.0, 8.0)), "decreasing"),
        (dict(mass_fraction=(0.9, 0.5)), "sum"),
        (dict(aggregate_cement_ratio=9.0, mass_fraction=(0.5, 0.5)), "impossible"),
    ],
)
def test_bad_mix(kwargs, message):
    base = dict(
        aggregate_cement_ratio=5.5,
        cement_content_kg_m3=320.0,
        aggregate_density_kg_m3=2880.0,
        sieve_mm=(8.0, 4.0),
        mass_fraction=(0.2, 0.2),
    )
    with pytest.raises(ValueError, match=message):
        MixDesign(**{**base, **kwargs})


def test_mix_file_errors(tmp_path):
    f = tmp_path / "m.toml"
    f.write_text("aggregate_cement_ratio = 5.5\ncolour = 'grey'\n")
    with pytest.raises(ValueError, match="unknown field"):
        MixDesign.from_toml(f)
    f.write_text("aggregate_cement_ratio = 5.5\n")
    with pytest.raises(ValueError, match="sieve"):
        MixDesign.from_toml(f)
    with pytest.raises(ValueError, match="no such file"):
        MixDesign.from_toml(tmp_path / "none.toml")
    fuller = MixDesign.fuller(
        4.0,
        16.0,
        0.5,
        4,
        share=0.5,
        aggregate_cement_ratio=5.5,
        cement_content_kg_m3=320.0,
        aggregate_density_kg_m3=2880.0,
    )
    assert sum(fuller.mass_fraction) == pytest.approx(0.5)
    with pytest.raises(ValueError, match="d_min"):
        MixDesign.fuller(16.0, 4.0)


def test_placement_valid_and_reproducible(small):
    x, d = small.positions[: small.n_aggregate], small.diameters[: small.n_aggregate]
    gaps = pdist(x) - pdist(d[:, None], lambda a, b: 0.5 * (a[0] + b[0]))
    assert gaps.min() >= 0
    margin = 0.5 * small.surface_diameter
    assert np.all(x - 0.5 * d[:, None] >= margin - 1e-12)
    assert np.all(x + 0.5 * d[:, None] <= np.asarray(SMALL.size) - margin + 1e-12)
    assert np.all(np.diff(d) <= 0)  # largest first
    again = build_lattice(SMALL, small.mix, seed=5)
    assert np.array_equal(again.positions, small.positions) and np.array_equal(again.ends, small.ends)
    other = build_lattice(SMALL, small.mix, seed=6)
    assert not np.array_equal(other.positions[:10], small.positions[:10])


def test_placement_gap_and_budget_error():
    x, d = place_particles(Shape((30.0, 30.0, 30.0)), {6.0: 20}, seed=0, margin=0.0, gap=1.0)
    assert (pdist(x) - 6.0).min() >= 1.0
    with pytest.raises(PlacementError, match=r"placed per size.*volume fraction reached"):
        place_particles(Shape((20.0, 20.0, 20.0)), {10.0: 40}, seed=0, margin=0.0, attempts_per_particle=20)


def test_strut_volume_equals_specimen_volume(dilger_prism, small):
    for data in (dilger_prism, small):
        s = data.statistics()
        assert s["strut_volume_mm3"] == pytest.approx(s["volume_mm3"], rel=1e-12)
        assert data.mass.sum() == pytest.approx(data.mix.density_t_mm3 * s["volume_mm3"], rel=1e-12)
        assert s["particles_per_size"] == s["target_particles_per_size"]  # every particle of the mix placed
        assert np.all(data.area > 0) and np.all(data.length >= 0.5 * data.diameters[data.ends].sum(axis=1) - 1e-9)


@given(st.integers(0, 2**31 - 1))
def test_tessellation_of_random_points(seed):
    rng = np.random.default_rng(seed)
    pts = np.vstack([rng.random((60, 3)), np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)])])
    T = tessellate(pts, delaunay(pts))
    assert np.sum(T["area"] * T["length"]) / 3 == pytest.approx(1.0, rel=1e-12)
    assert T["cell_volume"].sum() == pytest.approx(1.0, rel=1e-12)


def test_areas_are_projected_facets():
    """A = Σ |n·a_T| over the strut's facet triangles (midpoint, face centroid, centroid)."""
    rng = np.random.default_rng(3)
    pts = rng.random((4, 3))
    T = tessellate(pts, np.array([[0, 1, 2, 3]]))
    c = pts.mean(axis=0)
    for (i, j), A in zip(T["ends"], T["area"]):
        n = (pts[j] - pts[i]) / np.linalg.norm(pts[j] - pts[i])
        m = 0.5 * (pts[i] + pts[j])
        total = 0.0
        for k in set(range(4)) - {i, j}:
            f = (pts[i] + pts[j] + pts[k]) / 3
            total += abs(n @ (0.5 * np.cross(f - m, c - m)))
        assert A == pytest.approx(total, rel=1e-12)


def test_cell_inertia_by_monte_carlo():
    """A vertex's cell in a tetrahedron is where its barycentric coordinate is largest:
    its volume (V/4) and second moment about the vertex, sampled, match the exact ones."""
    rng = np.random.default_rng(0)
    pts = np.array([[0.0, 0, 0], [2.0, 0, 0], [0.3, 1.5, 0], [0.4, 0.5, 1.2]])
    T = tessellate(pts, np.array([[0, 1, 2, 3]]))
    n = 400_000
    lam = rng.dirichlet(np.ones(4), n)  # uniform in the tetrahedron
    x = lam @ pts
    owner = np.argmax(lam, axis=1)
    vol = T["tet_volume"][0]
    for v in range(4):
        r = x[owner == v] - pts[v]
        mc = vol * (r[:, :, None] * r[:, None, :]).sum(axis=0) / n
        np.testing.assert_allclose(T["cell_second_moment"][v], mc, rtol=0.02, atol=0.02 * np.abs(mc).max())
        assert T["cell_volume"][v] == pytest.approx(vol / 4, rel=1e-12)


def _strain_of(spec, u, th):
    return np.asarray(spec.strain(jnp.asarray(u), jnp.asarray(th)))


@given(st.integers(0, 2**31 - 1))
def test_lattice_rigid_motion_and_patch_test(small, seed):
    rng = np.random.default_rng(seed)
    spec = LatticeSpecimen.from_data(small)
    x = small.positions
    E = rng.normal(size=(3, 3)) * 1e-3
    E = 0.5 * (E + E.T)
    w = rng.normal(size=3) * 1e-3
    W = np.cross(w, np.eye(3)).T  # columns w x e_i, so W r = w x r
    t = rng.normal(size=3)
    rigid = _strain_of(spec, t + x @ W.T, np.broadcast_to(w, x.shape))
    assert np.abs(rigid).max() < 1e-15 * (1 + np.abs(x).max())
    eps = _strain_of(spec, t + x @ (E + W).T, np.broadcast_to(w, x.shape))
    frames = small.frames
    expected = np.einsum("sai,ij,sj->sa", frames, E, frames[:, 0])
    np.testing.assert_allclose(eps, expected, atol=1e-14)
    np.testing.assert_allclose(eps[:, 0], np.einsum("si,ij,sj->s", frames[:, 0], E, frames[:, 0]), atol=1e-14)


def test_stiffness_matrix_matches_kinematics(small):
    spec = LatticeSpecimen.from_data(small)
    k = np.asarray(materials.Elastic(materials.load_parameters().csl).elastic_stiffness(spec.struts))
    K = stiffness_matrix(small, k)
    rng = np.random.default_rng(1)
    q = rng.normal(size=(small.n_particles, 6)) * 1e-3
    eps = _strain_of(spec, q[:, :3], q[:, 3:])
    f, m = (np.asarray(a) for a in spec.forces(jnp.asarray(k * eps)))
    np.testing.assert_allclose(K @ q.ravel(), np.hstack([f, m]).ravel(), rtol=1e-10, atol=1e-10 * np.abs(f).max())
    assert abs(K - K.T).max() <= 1e-9 * abs(K).max()
    work = float(np.sum(f * q[:, :3]) + np.sum(m * q[:, 3:]))
    assert work == pytest.approx(
        float(np.sum(np.asarray(spec.struts.area * spec.struts.l)[:, None] * k * eps**2)), rel=1e-10
    )


def test_elastic_prism(dilger_prism):
    """Macroscopic E below the mean strut modulus E0; Poisson's ratio near the paper's
    0.18 for α = 0.25 (measured 0.16-0.17, see README)."""
    ps = materials.load_parameters()
    spec = LatticeSpecimen.from_data(dilger_prism)
    k = np.asarray(materials.Elastic(ps.csl).elastic_stiffness(spec.struts))
    r = uniaxial_elastic(dilger_prism, k)
    assert r["relative_residual"] < 1e-9
    assert 0.3 * k[:, 0].mean() < r["E_MPa"] < k[:, 0].mean()
    assert 0.12 < r["nu"] < 0.22
    assert r["lateral_strains"][0] == pytest.approx(r["lateral_strains"][1], rel=0.1)  # isotropic in the plane
    assert r["sigma_R_MPa"] == pytest.approx(r["sigma_A_MPa"], rel=1e-9)  # static equilibrium
    assert r["axial_strain_centre"] == pytest.approx(1e-4, rel=0.05)  # uniform with free ends
    bonded = uniaxial_elastic(dilger_prism, k, end="bonded")
    assert bonded["E_MPa"] > r["E_MPa"]  # glued platens restrain the lateral expansion


def test_poisson_ratio_falls_with_alpha(small):
    spec = LatticeSpecimen.from_data(small)
    base = materials.parameters.module_to_dict(materials.load_parameters().csl)
    nus = []
    for alpha in (0.1, 0.25, 0.5, 1.0):
        p = materials.CSLParameters(**{**base, "alpha": alpha})
        nus.append(uniaxial_elastic(small, np.asarray(materials.Elastic(p).elastic_stiffness(spec.struts)))["nu"])
    assert all(a > b for a, b in zip(nus, nus[1:])) and abs(nus[-1]) < 0.05  # α = 1: ν ≈ 0


def test_notched_specimen():
    data = notched(4)
    s = data.statistics()
    assert s["strut_volume_mm3"] == pytest.approx(s["tetrahedra_volume_mm3"], rel=1e-12)
    assert 0.97 * s["volume_mm3"] < s["strut_volume_mm3"] <= s["volume_mm3"] * (1 + 1e-12)
    mid = 0.5 * (data.positions[data.ends[:, 0]] + data.positions[data.ends[:, 1]])
    assert not in_void(data.shape, mid, tol=1e-9).any()  # no strut crosses a notch
    assert not in_void(data.shape, data.positions, tol=1e-9).any()


def test_vtk_and_cli(tmp_path, small):
    m = meshio.read(write_vtk(small, tmp_path / "l.vtu", strut_fields={"w": np.arange(len(small.ends))}))
    assert {"diameter_mm", "area_mm2", "w", "strut_id"} <= set(m.cell_data)
    assert np.array_equal(m.points[: small.n_particles], small.positions)
    assert np.array_equal(m.point_data["diameter_mm"][: small.n_particles], small.diameters)  # spheres in ParaView
    # the facets: every strut's quads, projected on the plane normal to it, cover its area
    quads, strut = m.cells_dict["quad"], m.cell_data["strut_id"][2].astype(int)
    a, b, c, d = (m.points[quads[:, k]] for k in range(4))
    normal = 0.5 * (np.cross(b - a, c - a) + np.cross(c - a, d - a))  # both triangles of the quad
    projected = np.abs(np.einsum("qi,qi->q", normal, small.frames[strut, 0]))
    assert np.bincount(strut, projected, len(small.ends)) == pytest.approx(small.area, rel=1e-9)
    assert np.array_equal(m.cell_data["w"][2], strut)
    assert main(["lattice", "build", "--specimen", "notched", "--seed", "1", "--out", str(tmp_path / "b")]) == 0
    stats = json.loads((tmp_path / "b" / "lattice.json").read_text())
    for key in (
        "particles_per_size",
        "surface_nodes",
        "struts",
        "volume_mm3",
        "strut_volume_mm3",
        "mass_t",
        "density_t_per_mm3",
    ):
        assert key in stats
    assert (tmp_path / "b" / "lattice.vtu").stat().st_size > 0
    assert main(["lattice", "elastic", "--seed", "1", "--alpha", "0.25", "--out", str(tmp_path / "e")]) == 0
    el = json.loads((tmp_path / "e" / "elastic.json").read_text())
    assert {"E_MPa", "nu", "E0_MPa", "alpha"} <= set(el) and el["alpha"] == 0.25
    with pytest.raises(ValueError, match="end"):
        supports(small, 2, "glued")
    with pytest.raises(ValueError, match="gauge"):
        gauge_strain(small, np.zeros((small.n_particles, 3)), 2, gauge=100.0)


def test_gauge_strain_measures_stretch_not_rotation(small):
    """The gauge strain of a uniform axial strain field is that strain; a rigid rotation about
    an axis through the section's centre, of the whole specimen or of its upper half only (a
    hinged half turning as a crack opens from one side), measures nothing, as it moves the
    load's line of action by nothing.  The protocol's observation weights give the same."""
    from cslbench.protocols.lattice import uniaxial

    size = np.asarray(small.shape.size)
    x = small.positions - 0.5 * size  # from the centre
    gauge, eps = 0.5 * size[2], 3e-4
    stretch = np.zeros((small.n_particles, 3))
    stretch[:, 2] = eps * small.positions[:, 2]
    assert gauge_strain(small, stretch, 2, gauge=gauge) == pytest.approx(eps, rel=1e-12)
    for theta_x, theta_y in [(1e-3, 0.0), (0.0, 2e-3), (1e-3, -5e-4)]:
        rotation = np.zeros((small.n_particles, 3))
        rotation[:, 2] = theta_x * x[:, 1] - theta_y * x[:, 0]  # small rotations about x and y
        upper = np.where(x[:, 2:3] > 0, rotation, 0.0)
        for u in (rotation, upper):
            assert abs(gauge_strain(small, u, 2, gauge=gauge)) < 1e-15
    protocol = uniaxial(small, 1e-3, 1.0, gauge=gauge)
    f_idx, f_w, q_idx, q_w = protocol.observations["gauge_strain"]
    u6 = np.zeros((small.n_particles, 6))
    u6[:, :3] = stretch + rotation
    assert np.sum(q_w * u6[q_idx[:, 0], q_idx[:, 1]]) == pytest.approx(eps, rel=1e-12)
