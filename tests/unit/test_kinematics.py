"""Rigid-particle kinematics: rigid-body motion, the paper's 2-D formulas, virtual work."""

import jax
import jax.numpy as jnp
import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from cslbench import SingleStrut
from cslbench.lattice import strut_frames
from cslbench.specimens.kinematics import (
    fenced,
    force_vectors,
    jump_strains,
    strut_forces,
    strut_strains,
    to_global,
    to_local,
)

vec = st.tuples(*[st.floats(-1.0, 1.0)] * 3).map(np.array)


def _random_struts(rng, n):
    x = rng.uniform(-50, 50, size=(n + 1, 3))
    ends = np.stack([np.arange(n), np.arange(1, n + 1)], axis=1)
    l = np.linalg.norm(x[ends[:, 1]] - x[ends[:, 0]], axis=1)
    l1 = l * rng.uniform(0.2, 0.8, size=n)
    frames = strut_frames(x[ends[:, 0]], x[ends[:, 1]])
    c = x[ends[:, 0]] + frames[:, 0] * l1[:, None]
    return x, ends, l, c, frames


@given(vec, vec, st.integers(0, 2**31 - 1))
def test_rigid_body_motion_gives_zero_strain(t, theta, seed):
    rng = np.random.default_rng(seed)
    x, ends, l, c, frames = _random_struts(rng, 12)
    theta = 1e-3 * theta  # small rotation, linearised kinematics
    u = t[None, :] + np.cross(theta[None, :], x)
    th = np.broadcast_to(theta, x.shape)
    eps = np.asarray(strut_strains(jnp.asarray(u), jnp.asarray(th), ends, x, c, frames, l))
    assert np.max(np.abs(eps)) <= 1e-14 * (1 + np.max(np.abs(u)) / l.min())


def test_frames_orthonormal_right_handed():
    rng = np.random.default_rng(1)
    x, ends, *_ = _random_struts(rng, 50)
    f = strut_frames(x[ends[:, 0]], x[ends[:, 1]])
    np.testing.assert_allclose(np.einsum("sij,skj->sik", f, f), np.broadcast_to(np.eye(3), f.shape), atol=1e-14)
    np.testing.assert_allclose(np.linalg.det(f), 1.0, atol=1e-14)


def test_single_strut_matches_paper_2d_formulas():
    """ε_N = (u2 - u1)/l, ε_M = (v2 - v1 - l2 φ2 - l1 φ1)/l with v along m and φ about ℓ."""
    sp = SingleStrut(12.0, 8.0, 4.0)
    n, m, ell = np.asarray(sp.frames[0])
    l, l1, l2 = 12.0, float(sp.struts.l1[0]), float(sp.struts.l2[0])
    assert l1 == 12.0 * 8 / 12 and l2 == 12.0 * 4 / 12
    u1, u2, v1, v2, phi1, phi2 = 0.01, 0.03, -0.02, 0.05, 1e-3, -2e-3
    u = np.stack([u1 * n + v1 * m, u2 * n + v2 * m])
    theta = np.stack([phi1 * ell, phi2 * ell])
    eps = np.asarray(sp.strain(jnp.asarray(u), jnp.asarray(theta)))[0]
    np.testing.assert_allclose(eps[0], (u2 - u1) / l, rtol=1e-14)
    np.testing.assert_allclose(eps[1], (v2 - v1 - l2 * phi2 - l1 * phi1) / l, rtol=1e-14)
    assert abs(eps[2]) < 1e-18


@given(st.integers(0, 2**31 - 1))
def test_forces_are_the_transpose_of_strains(seed):
    """Virtual work: Σ f·u + Σ M·θ = Σ A l σ·ε for arbitrary motions and stresses."""
    rng = np.random.default_rng(seed)
    x, ends, l, c, frames = _random_struts(rng, 15)
    area = rng.uniform(1, 50, size=len(l))
    u, th = rng.normal(size=x.shape), rng.normal(size=x.shape) * 0.01
    sigma = rng.normal(size=(len(l), 3))
    eps = np.asarray(strut_strains(jnp.asarray(u), jnp.asarray(th), ends, x, c, frames, l))
    f, mom = (np.asarray(a) for a in strut_forces(jnp.asarray(sigma), area, ends, x, c, frames, len(x)))
    external = np.sum(f * u) + np.sum(mom * th)
    internal = np.sum(area * l * np.sum(sigma * eps, axis=1))
    np.testing.assert_allclose(external, internal, rtol=1e-12)
    np.testing.assert_allclose(f.sum(axis=0), 0.0, atol=1e-12 * np.abs(f).max())  # equilibrium


def _frame_case(seed, n=200):
    """Random (n, 3, 3) matrices (not only rotations: the products must not rely on
    orthonormality), vectors, lengths and areas."""
    rng = np.random.default_rng(seed)
    return (rng.normal(size=(n, 3, 3)), rng.normal(size=(n, 3)), rng.uniform(1, 20, n), rng.uniform(1, 50, n))


def test_frame_products_are_the_matrix_products():
    frames, v, l, area = _frame_case(0)
    scale = np.abs(frames).max() * np.abs(v).max()
    np.testing.assert_allclose(
        np.asarray(to_local(frames, v)), np.einsum("sab,sb->sa", frames, v), rtol=0, atol=4e-16 * scale
    )
    np.testing.assert_allclose(
        np.asarray(to_global(frames, v)), np.einsum("sba,sb->sa", frames, v), rtol=0, atol=4e-16 * scale
    )
    np.testing.assert_allclose(
        np.asarray(jump_strains(frames, l, v)),
        np.einsum("sab,sb->sa", frames, v) / l[:, None],
        rtol=0,
        atol=4e-16 * scale,
    )
    np.testing.assert_allclose(
        np.asarray(force_vectors(frames, area, v)),
        np.einsum("sba,sb->sa", frames, area[:, None] * v),
        rtol=0,
        atol=4e-16 * scale * area.max(),
    )


def test_fence_is_a_conditional_that_returns_the_product_in_both_branches():
    """On the CPU the fenced product compiles to an XLA conditional (the fusion boundary the
    explicit step's speed relies on); both branches are the product, so a NaN in the probe
    (the predicate's false branch) changes nothing but the strain it enters."""
    frames, v, l, _ = _frame_case(1)
    f = jax.jit(jump_strains)
    hlo = f.lower(frames, l, v).compile().as_text()
    if jax.default_backend() == "cpu":
        assert "conditional(" in hlo
    want = np.einsum("sab,sb->sa", frames, v) / l[:, None]
    bad = frames.copy()
    bad[0, 0, 0] = np.nan
    got = np.array(f(bad, l, v))
    assert np.isnan(got[0, 0]) and np.isfinite(got).sum() == got.size - 1
    got[0, 0] = want[0, 0]
    np.testing.assert_allclose(got, want, rtol=0, atol=4e-16 * np.abs(want).max())
    assert np.asarray(fenced(lambda a, b: a + b, 2.0, 3.0)) == 5.0
    assert jump_strains(np.zeros((0, 3, 3)), np.zeros(0), np.zeros((0, 3))).shape == (0, 3)  # no probe element


def test_fenced_products_differentiate_transpose_and_vmap():
    """Forward and reverse derivatives through the conditional are the linear maps
    themselves (R/l and its transpose); ``vmap`` over the vectors gives the per-vector results."""
    frames, v, l, area = _frame_case(2, n=50)
    dv = np.random.default_rng(3).normal(size=v.shape)
    _, tangent = jax.jvp(lambda d: jump_strains(frames, l, d), (jnp.asarray(v),), (jnp.asarray(dv),))
    np.testing.assert_allclose(
        np.asarray(tangent), np.einsum("sab,sb->sa", frames, dv) / l[:, None], rtol=1e-14, atol=1e-15
    )
    g = jax.grad(lambda s: jnp.vdot(force_vectors(frames, area, s), jnp.asarray(dv)))(jnp.asarray(v))
    np.testing.assert_allclose(
        np.asarray(g), area[:, None] * np.einsum("sab,sb->sa", frames, dv), rtol=1e-14, atol=1e-13
    )
    batch = np.stack([v, dv])
    out = jax.vmap(lambda d: jump_strains(frames, l, d))(jnp.asarray(batch))
    for k in range(2):
        np.testing.assert_allclose(
            np.asarray(out[k]), np.einsum("sab,sb->sa", frames, batch[k]) / l[:, None], rtol=1e-14, atol=1e-15
        )
