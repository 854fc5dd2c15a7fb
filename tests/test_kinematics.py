"""Rigid-particle kinematics: rigid-body motion, the paper's 2-D formulas, virtual work."""

import jax.numpy as jnp
import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from cslbench import SingleStrut
from cslbench.kinematics import strut_forces, strut_frames, strut_strains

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
