"""Chrono Workbench geometry in and out (``cslbench.io.workbench``): a round trip of a bench
prism, the published regular single tetrahedron against a hand computation, the CSL layout,
and bad files refused naming the file and the line."""

import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from cslbench.analysis import uniaxial_elastic
from cslbench.io.workbench import SUFFIXES, WorkbenchFileError, read_workbench, write_workbench
from cslbench.lattice import prism
from cslbench.specimens.lattice import stiffness_matrix

DATA = Path(__file__).parents[1] / "data" / "workbench"
REG_TET = DATA / "LDPM_debugRegTet"
E0, ALPHA = 30000.0, 0.25


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    data = prism(0, size=(40.0, 40.0, 80.0))
    prefix = tmp_path_factory.mktemp("wb") / "prism"
    write_workbench(data, prefix)
    return data, prefix


def _rel(a, b):
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / np.max(np.abs(np.asarray(a))))


def test_round_trip_keeps_the_lattice(exported):
    """Export -> import of a bench prism: the same particles, struts, areas, masses and volume
    to round-off (the files carry 17 digits)."""
    data, prefix = exported
    back = read_workbench(prefix)
    assert (back.n_particles, back.n_aggregate, len(back.ends)) == (data.n_particles, data.n_aggregate, len(data.ends))
    assert np.array_equal(back.ends, data.ends) and np.array_equal(back.tets, data.tets)
    for name in ("positions", "diameters", "length", "area", "l1", "frames", "centres", "mass", "inertia"):
        assert _rel(getattr(data, name), getattr(back, name)) <= 1e-12, name
    assert back.tet_volume == pytest.approx(data.tet_volume, rel=1e-12)
    assert np.sum(back.area * back.length) / 3 == pytest.approx(data.shape.volume, rel=1e-12)
    assert back.shape.size == pytest.approx(data.shape.size, rel=1e-12)
    assert back.source.startswith("workbench")


def test_round_trip_keeps_the_elastic_response(exported):
    """The imported lattice's uniaxial elastic E and Poisson's ratio are the original's."""
    data, prefix = exported
    back = read_workbench(prefix)
    k = np.tile([E0, ALPHA * E0, ALPHA * E0], (len(data.ends), 1))
    a, b = uniaxial_elastic(data, k), uniaxial_elastic(back, k)
    assert b["E_MPa"] == pytest.approx(a["E_MPa"], rel=1e-9) and b["nu"] == pytest.approx(a["nu"], rel=1e-9)


def test_files_follow_the_workbench_layout(exported):
    """12 facets a tetrahedron, 19 columns with integer ids, 3 vertices a facet, d = 0 for the
    surface nodes; every facet's pArea x l / 3 is its Vol (its two pyramids), as in the
    Workbench's files."""
    data, prefix = exported
    rows = lambda key: np.loadtxt(f"{prefix}{SUFFIXES[key]}", comments="//", ndmin=2)
    facets, verts, particles = rows("facets"), rows("vertices"), rows("particles")
    assert facets.shape == (12 * len(data.tets), 19) and verts.shape == (3 * len(facets), 3)
    assert np.array_equal(facets[:, 0], np.repeat(np.arange(len(data.tets)), 12))
    assert np.array_equal(facets[:, 1], 3 * np.arange(len(facets)))
    assert np.all(particles[data.n_aggregate :, 4] == 0) and np.all(particles[: data.n_aggregate, 4] > 0)
    length = np.linalg.norm(
        data.positions[data.tets[:, [0, 0, 0, 1, 1, 2]]] - data.positions[data.tets[:, [1, 2, 3, 2, 3, 3]]], axis=2
    )
    l_facet = np.repeat(length, 2, axis=1).ravel()
    assert facets[:, 5] * l_facet / 3 == pytest.approx(facets[:, 4], rel=1e-10, abs=1e-14)
    p, q, s = facets[:, 9:12], facets[:, 12:15], facets[:, 15:18]
    assert np.allclose(np.einsum("fi,fi->f", p, q), 0, atol=1e-12) and np.allclose(np.cross(p, q), s, atol=1e-12)
    text = Path(f"{prefix}{SUFFIXES['facets']}").read_text()
    assert "\n\n" not in text  # a blank line is a bogus facet to Chrono's reader


def test_published_regular_tetrahedron_against_a_hand_computation():
    """The Workbench's debug tetrahedron (FERIS's copy): 4 particles of 0.6 mm at the vertices of
    a regular tetrahedron of edge 1 mm.  By hand: V = 1/(6√2) = √2/12 mm³; the facets of each
    edge lie in its bisecting plane (equal particles: the points are the centroids and the
    midpoint), a kite of area √2/24 mm², so each of the 6 struts has A = √2/24 and Σ A l = 3V;
    each particle's cell is V/4.  A uniform dilation ε (u = ε x, θ = 0) stretches every strut
    by ε without shear: energy ½ E0 ε² Σ A l = E0 ε² √2/8, the bulk modulus E0/3 (CSL's
    K = E0/3 for any α).  A rigid rotation stores nothing."""
    data = read_workbench(REG_TET)
    V = math.sqrt(2) / 12
    assert (data.n_particles, data.n_aggregate, len(data.ends)) == (4, 4, 6)
    assert data.length == pytest.approx(np.ones(6), rel=1e-9)
    assert data.area == pytest.approx(np.full(6, math.sqrt(2) / 24), rel=1e-8)
    assert data.tet_volume == pytest.approx(V, rel=1e-9)
    assert data.mass == pytest.approx(np.full(4, data.mix.density_t_mm3 * V / 4), rel=1e-8)
    K = stiffness_matrix(data, np.tile([E0, ALPHA * E0, ALPHA * E0], (6, 1)))
    eps = 1e-4
    q = np.zeros((4, 6))
    q[:, :3] = eps * data.positions
    energy = 0.5 * q.ravel() @ (K @ q.ravel())
    assert energy == pytest.approx(E0 * eps**2 * math.sqrt(2) / 8, rel=1e-8)
    assert energy / V == pytest.approx(4.5 * (E0 / 3) * eps**2, rel=1e-8)  # W/V = (9/2) K ε²
    omega = np.array([1e-3, -2e-3, 5e-4])
    q[:, :3], q[:, 3:] = np.cross(omega, data.positions), omega
    assert abs(q.ravel() @ (K @ q.ravel())) <= 1e-12 * energy


def _as_csl(prefix: Path, out: Path) -> Path:
    """The same geometry with CSL facets: 24 columns, the edge first, rows sorted by edge, the
    edges in -data-edges.dat, Cx..Cz and pAreaT the edge's (the Workbench's gen_CSL_facetData)."""
    tets = np.loadtxt(f"{prefix}{SUFFIXES['tets']}", comments="//", dtype=np.int64, ndmin=2)
    f = np.loadtxt(f"{prefix}{SUFFIXES['facets']}", comments="//", ndmin=2)
    local = np.array([[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3]])[np.arange(12) // 2]
    pair = np.sort(np.take_along_axis(tets[f[:, 0].astype(int)], np.tile(local, (len(tets), 1)), axis=1), axis=1)
    edges, eid = np.unique(pair, axis=0, return_inverse=True)
    eid = eid.ravel()
    total = np.bincount(eid, weights=f[:, 5])
    centre = np.stack([np.bincount(eid, weights=f[:, 5] * f[:, 6 + i]) for i in range(3)], axis=1) / total[:, None]
    rows = np.column_stack([eid, f[:, :9], centre[eid], total[eid], f[:, 9:]])[np.argsort(eid, kind="stable")]
    new = out / prefix.name
    for key in ("nodes", "particles", "tets", "vertices"):
        shutil.copy(f"{prefix}{SUFFIXES[key]}", f"{new}{SUFFIXES[key]}")
    np.savetxt(f"{new}-data-edges.dat", edges, fmt="%d", header="// Edge Data File", comments="")
    np.savetxt(f"{new}{SUFFIXES['facets']}", rows, fmt="%.17g", header="// Facet Data File (CSL)", comments="")
    return new


def test_csl_facets_give_the_same_lattice(exported, tmp_path):
    data, prefix = exported
    back = read_workbench(_as_csl(prefix, tmp_path))
    assert np.array_equal(back.ends, data.ends) and "CSL" in back.source
    assert _rel(data.area, back.area) <= 1e-12 and _rel(data.mass, back.mass) <= 1e-12


def _copy(tmp_path):
    out = tmp_path / "t"
    for suffix in SUFFIXES.values():
        shutil.copy(f"{REG_TET}{suffix}", f"{out}{suffix}")
    return out


def _edit(path, old, new):
    text = Path(path).read_text()
    assert old in text
    Path(path).write_text(text.replace(old, new, 1))


@pytest.mark.parametrize(
    "key, old, new, match",
    [
        (
            "facets",
            "0 0 1 2 0.009820927516",
            "0 0 1 2",
            r"data-facets.dat, line 21: 18 columns; a facet line \(LDPM, CSL\) has 19 or 24",
        ),
        ("tets", "\n0 1 2 3", "\n0 1 2 7", r"data-tets.dat, line 20: node numbers \[0.0, 1.0, 2.0, 7.0\] must be"),
        (
            "particles",
            "0.28867513459481287 0.8164965809277259 0.6",
            "0.28867513459481287 0.8164965809277259 -0.6",
            r"line 9: diameter d = -0.6",
        ),
        ("facets", "\n0 33 34 35", "\n1 33 34 35", r"tetrahedron \[1.0\] must be integers in \[0, 1\)"),
        ("facets", "\n0 33 34 35", "\n0 33 34 99", r"vertex ids .* \(36 facet vertices\)"),
        ("vertices", "0.5 0.5773502692 0.4082482905", "0.5 0.5773502692 0.9", r"line 31: Vol = .* do not match"),
        ("nodes", "0.5 0.2886751346 0.8164965809", "0.5 0.2886751346 0.9", r"particle 3 .* is not node 3"),
        ("facets", "0.009820927516 0.02946278255", "0.009820927516 -0.02946278255", r"line 21: pArea = -0.0294628"),
        (
            "facets",
            "0.009820927516 0.02946278255",
            "0.009820927516 29.46278255",
            r"line 21: pArea = 29.4628 .* 3 Vol/l",
        ),
        (
            "particles",
            "1 1.0 0.0 0.0 0.6",
            "1 1.0 0.0 0.0 1.5",
            r"lines 6 and 7: particles 0 and 1 share facets but overlap",
        ),
        ("particles", "1 1.0 0.0 0.0 0.6", "0 1.0 0.0 0.0 0.6", r"lines 6 and 7: particle 0 is given twice"),
    ],
)
def test_bad_files_name_the_file_and_line(tmp_path, key, old, new, match):
    prefix = _copy(tmp_path)
    read_workbench(prefix)  # the copy reads
    _edit(f"{prefix}{SUFFIXES[key]}", old, new)
    with pytest.raises(WorkbenchFileError, match=match):
        read_workbench(prefix)


def test_missing_file_and_facet_counts(tmp_path):
    prefix = _copy(tmp_path)
    Path(f"{prefix}{SUFFIXES['vertices']}").rename(f"{prefix}-data-facetsVerticesNew.dat")
    with pytest.raises(WorkbenchFileError, match=r"facetsVertices.dat: no such file .*VerticesNew.dat .* not indexed"):
        read_workbench(prefix)
    prefix = _copy(tmp_path)
    lines = Path(f"{prefix}{SUFFIXES['facets']}").read_text().splitlines()
    Path(f"{prefix}{SUFFIXES['facets']}").write_text("\n".join(lines[:-1]) + "\n")
    with pytest.raises(WorkbenchFileError, match="12 per tetrahedron.*tetrahedron 0 has 11"):
        read_workbench(prefix)


def test_a_byte_order_mark_and_windows_lines_are_read(tmp_path):
    prefix = _copy(tmp_path)
    for suffix in SUFFIXES.values():
        path = Path(f"{prefix}{suffix}")
        path.write_bytes(b"\xef\xbb\xbf" + path.read_bytes().replace(b"\n", b"\r\n"))
    assert len(read_workbench(prefix).ends) == 6


def test_export_is_all_or_nothing(exported, tmp_path):
    data, _ = exported
    prefix = tmp_path / "p"
    Path(f"{prefix}{SUFFIXES['facets']}").write_text("mine")
    with pytest.raises(ValueError, match="exists"):
        write_workbench(data, prefix)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p-data-facets.dat"]  # nothing else written
    assert Path(f"{prefix}{SUFFIXES['facets']}").read_text() == "mine"


def test_cli_import_and_bad_prefix(tmp_path):
    """``lattice import`` writes lattice.vtu and lattice.json; a missing file is exit 2 naming it."""
    run = lambda *a: subprocess.run([sys.executable, "-m", "cslbench", *a], capture_output=True, text=True)
    ok = run("lattice", "import", str(REG_TET), "--out", str(tmp_path / "im"))
    assert ok.returncode == 0, ok.stderr
    assert (tmp_path / "im" / "lattice.json").is_file() and (tmp_path / "im" / "lattice.vtu").is_file()
    bad = run("lattice", "import", str(tmp_path / "nothing"), "--out", str(tmp_path / "x"))
    assert bad.returncode == 2 and "nothing-data-nodes.dat: no such file" in bad.stderr
    assert not (tmp_path / "x").exists()
    given = run("lattice", "elastic", "--geometry", str(REG_TET), "--seed", "3", "--out", str(tmp_path / "y"))
    assert given.returncode == 2 and "--seed 3 does not apply" in given.stderr
    # one tetrahedron has no lateral face to measure Poisson's ratio on: refused, not NaN
    tet = run("lattice", "elastic", "--geometry", str(REG_TET), "--out", str(tmp_path / "z"))
    assert tet.returncode == 2 and "Poisson's ratio cannot be measured" in tet.stderr and "Warning" not in tet.stderr
    # the geometry's own folder as --out: --overwrite would clear the geometry before it is read
    own = _copy(tmp_path)
    same = run("lattice", "import", str(own), "--out", str(own.parent), "--overwrite")
    assert same.returncode == 2 and "is the folder of the geometry" in same.stderr
    assert Path(f"{own}{SUFFIXES['nodes']}").is_file()


@pytest.mark.slow
def test_an_imported_geometry_runs_as_the_original(exported, tmp_path):
    """``lattice_run(geometry=PREFIX)``: the exported prism pulled apart with inertia gives the
    rows of the original lattice under the same loading (gauge half the height): the same to
    round-off while the struts are elastic.  Once they crack, the 1e-16 differences of the
    areas (Σ pArea against 3 Σ V / l) decide which of two nearly equal struts breaks first and
    grow (measured: 1e-9 of the peak at the first cracks, 0.03 % at the peak, 1 % late in the
    softening), so the peak is compared to 1 %."""
    import materials
    from cslbench import registry
    from cslbench.driver import run
    from cslbench.jobs import lattice_run
    from cslbench.protocols.lattice import uniaxial
    from cslbench.specimens import LatticeSpecimen
    from integrators import ExplicitDynamics

    data, prefix = exported
    rate, strain = 2.0, 6e-4
    res = lattice_run(
        geometry=prefix,
        mode="tension",
        rate=rate,
        max_strain=strain,
        stop_fraction=0.5,
        snapshots=0,
        out=tmp_path / "r",
    )
    duration = strain / rate
    loading = uniaxial(data, rate, duration, gauge=40.0, ramp=0.1 * duration, stop_fraction=0.5)
    law = registry.build_law("csl-rate", materials.parameter_set(None), loading)
    ref = run(LatticeSpecimen.from_data(data), law, ExplicitDynamics(record_every=10), loading).data
    assert res.meta["specimen_name"].startswith("workbench") and (tmp_path / "r" / "results.csv").is_file()
    a = np.interp(ref["time_s"], res.data["time_s"], res.data["sigma_A_MPa"])
    b = ref["sigma_A_MPa"].to_numpy()
    elastic = b < 0.5 * b.max()
    elastic[np.argmax(b) :] = False
    assert elastic.sum() >= 5 and np.max(np.abs(a - b)[elastic]) <= 1e-9 * b.max()
    assert res.data["sigma_A_MPa"].max() == pytest.approx(b.max(), rel=0.01)
