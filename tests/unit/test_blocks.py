"""Strut blocks of the explicit step (integrators.blocks, LatticeSpecimen.split)."""

import jax.numpy as jnp
import numpy as np
import pytest

from integrators import ExplicitDynamics
from integrators.blocks import MIN_BLOCK_STRUTS, block_bounds, block_count, merge_struts, split_struts


def test_block_bounds_cover_the_struts_in_near_equal_ranges():
    assert block_bounds(10, 3) == (0, 3, 7, 10)
    for n, k in [(1, 1), (7, 7), (186_137, 4), (22_741, 2)]:
        b = np.asarray(block_bounds(n, k))
        assert b[0] == 0 and b[-1] == n and len(b) == k + 1
        sizes = np.diff(b)
        assert sizes.min() >= 1 and sizes.max() - sizes.min() <= 1


@pytest.mark.parametrize("bad", [0, 11, 2.5, True])
def test_block_bounds_refuse_bad_counts(bad):
    with pytest.raises(ValueError, match="blocks"):
        block_bounds(10, bad)


def test_block_count_rule():
    """One block per thread, at most one per MIN_BLOCK_STRUTS struts, at least one."""
    assert block_count(186_137, threads=2) == 2
    assert block_count(22_741, threads=2) == 2
    assert block_count(MIN_BLOCK_STRUTS - 1, threads=2) == 1
    assert block_count(10**6, threads=8) == 8
    assert block_count(3 * MIN_BLOCK_STRUTS, threads=8) == 3


def test_explicit_refuses_bad_block_counts():
    for bad in (0, -1, 1.5):
        with pytest.raises(ValueError, match="blocks"):
            ExplicitDynamics(blocks=bad)


def test_split_and_merge_round_trip_with_shared_leaves():
    """Per-strut leaves are sliced and joined again; a scalar or a leaf of another length
    (the MS law's microprestress, Kelvin times) goes whole to every block."""
    n, m = 11, 4
    rng = np.random.default_rng(0)
    tree = {
        "x": jnp.asarray(rng.normal(size=(n, 3))),
        "g": jnp.asarray(rng.normal(size=(n, 3, m))),
        "S": jnp.asarray(2.5),
        "tau": jnp.asarray(rng.normal(size=m)),
    }
    bounds = block_bounds(n, 3)
    parts = split_struts(tree, bounds)
    assert [p["x"].shape[0] for p in parts] == [4, 3, 4]
    for p, (lo, hi) in zip(parts, zip(bounds[:-1], bounds[1:])):
        np.testing.assert_array_equal(p["g"], tree["g"][lo:hi])
        assert p["S"] is tree["S"] and p["tau"] is tree["tau"]
    back = merge_struts(parts, bounds)
    for k in tree:
        np.testing.assert_array_equal(back[k], tree[k])


def test_blocks_are_the_lattice_in_parts(bar):
    """The blocks' strains are the lattice's, in order, and their forces add up to the
    lattice's (to rounding), for a random motion."""
    _, spec = bar
    rng = np.random.default_rng(1)
    p = spec.positions.shape[0]
    u, th = jnp.asarray(rng.normal(size=(p, 3)) * 1e-3), jnp.asarray(rng.normal(size=(p, 3)) * 1e-4)
    stress = jnp.asarray(rng.normal(size=(spec.struts.n, 3)))
    bounds = block_bounds(spec.struts.n, 3)
    blocks = spec.split(bounds)
    assert [b.first for b in blocks] == list(bounds[:-1])
    np.testing.assert_allclose(jnp.concatenate([b.strain(u, th) for b in blocks]), spec.strain(u, th), rtol=0, atol=0)
    f, m = spec.forces(stress)
    parts = [b.forces(s) for b, s in zip(blocks, split_struts(stress, bounds))]
    for whole, k in ((f, 0), (m, 1)):
        total = sum(part[k] for part in parts)
        np.testing.assert_allclose(total, whole, rtol=0, atol=1e-12 * float(jnp.abs(whole).max()))
