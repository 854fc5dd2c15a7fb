"""The elementary functions of ``materials.elementary``, and a check of the installed jaxlib's
own elementwise kernels that the laws use."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import materials  # noqa: F401  (float64)
from materials.effective import coupling_angle
from materials.elementary import atan_from_hypot

WIDE = {"xla_cpu_prefer_vector_width": 512}
"""The compiler option under which this machine's jaxlib 0.10.2 gets most elements of
``jnp.arctan`` wrong (jax-ml/jax#39352 reports it at the default options on other machines)."""


def _ulps(got, want):
    """|got − want| in units of the last place of want."""
    return np.abs(got - want) / np.spacing(np.abs(want))


def _pairs(n=10**6, seed=1):
    """(y, x >= 0): magnitudes spread over 10^±10 in both, and a dense sweep through ±π/4."""
    rng = np.random.default_rng(seed)
    y = np.concatenate([rng.normal(size=n) * 10.0 ** rng.uniform(-10, 10, n), np.linspace(-3, 3, n)])
    x = np.concatenate([np.abs(rng.normal(size=n)) * 10.0 ** rng.uniform(-10, 10, n), np.ones(n)])
    return y, x


def test_atan_from_hypot_within_four_ulp_of_numpy():
    """With r from ``np.hypot`` (correctly rounded) and from √(y² + x²) as the laws form ε."""
    y, x = _pairs()
    want = np.arctan2(y, x)
    ok = want != 0
    for r in (np.hypot(y, x), np.sqrt(y * y + x * x)):
        got = np.asarray(jax.jit(atan_from_hypot)(y, x, r))
        assert np.max(_ulps(got[ok], want[ok])) <= 4.0
        assert np.all(got[~ok] == 0)


def test_atan_from_hypot_special_values():
    """Zero shear gives ±π/2 and the tie ±π/4 (to 1 ulp), r = 0 gives 0, the ends of the
    documented range (r² normal) stay accurate, NaN propagates."""
    y = np.array([3.0, -3.0, 2.0, -2.0, 0.0, 0.0, 1e-150, -2e-150, 1e150, -3e150])
    x = np.array([0.0, 0.0, 2.0, 2.0, 5.0, 0.0, 3e-150, 0.0, 2e150, 1e150])
    r = np.hypot(y, x)
    got = np.asarray(atan_from_hypot(jnp.asarray(y), jnp.asarray(x), jnp.asarray(r)))
    want = np.arctan2(y, x)
    nz = want != 0
    assert np.max(_ulps(got[nz], want[nz])) <= 1.0
    assert np.all(got[~nz] == 0)
    nan = np.asarray(
        atan_from_hypot(
            jnp.asarray([np.nan, 1.0, 1.0]), jnp.asarray([1.0, np.nan, 1.0]), jnp.asarray([np.nan, np.nan, np.nan])
        )
    )
    assert np.all(np.isnan(nan))


def _angle(y, x):
    return atan_from_hypot(y, x, jnp.sqrt(x * x + y * y))


@pytest.mark.parametrize(
    "y, x",
    [
        (0.0, 2.0),
        (1.5, 1.5),
        (-1.5, 1.5),
        (0.3, 2.0),
        (-0.3, 2.0),
        (1.9, 2.0),
        (5.0, 2.0),
        (-5.0, 2.0),
        (4.0, 0.0),
        (-4.0, 1e-3),
        (1e-8, 3.0),
    ],
)
def test_atan_from_hypot_derivatives(y, x):
    """∂ω/∂y = x/(x² + y²), ∂ω/∂x = −y/(x² + y²) over the half-plane, with r a function of
    (y, x) as in the laws (the tangent of the mixed-control Newton goes through here); each
    component to 1e-14 of the gradient's norm 1/r (a component that is zero, ∂ω/∂y at x = 0,
    comes out as rounding of that size)."""
    dy, dx = jax.grad(_angle, argnums=(0, 1))(jnp.asarray(y), jnp.asarray(x))
    r2 = x * x + y * y
    assert float(dy) == pytest.approx(x / r2, rel=1e-14, abs=1e-14 / np.sqrt(r2))
    assert float(dx) == pytest.approx(-y / r2, rel=1e-14, abs=1e-14 / np.sqrt(r2))


def test_atan_from_hypot_derivative_is_finite_at_zero_strain():
    """Newton starts from virgin struts: through the laws' effective strain, ω at ε = 0 must
    have a finite derivative (its value there is a convention: the direction is unset), in
    forward mode (the integrators' tangents) and in reverse mode (where an unguarded √ of
    the untaken branch would turn the zero cotangent into NaN)."""
    from materials.effective import effective_strain

    for mode in (jax.jacfwd, jax.jacrev):
        jac = mode(lambda e: effective_strain(e, 0.25)[3])(jnp.zeros((1, 3)))
        assert np.all(np.isfinite(np.asarray(jac))), mode
        # and the function's own guards, with r an independent argument at r = 0
        zero = jnp.zeros(())
        grads = mode(atan_from_hypot, argnums=(0, 1, 2))(zero, zero, zero)
        assert np.all(np.isfinite(np.asarray(grads))), mode


def test_coupling_angle_right_at_the_vector_width_that_breaks_jnp_arctan():
    """ω of 10⁵ struts compiled with ``WIDE`` and with the default options is NumPy's
    arctan2 to 4 ulp.  With ``jnp.arctan`` in its place this fails on this project's machine.
    (The two compilations agree bit for bit here; that is not asserted, since another CPU's
    code generator may contract a multiply-add differently at the two widths.)"""
    y, x = _pairs(50_000, seed=2)
    r = np.sqrt(y * y + x * x)
    want = np.arctan2(y, x)
    ok = want != 0
    for opts in (WIDE, None):
        got = np.asarray(jax.jit(coupling_angle, compiler_options=opts)(y, x, r))
        assert np.max(_ulps(got[ok], want[ok])) <= 4.0, opts


_X = np.random.default_rng(3).uniform(-3.0, 3.0, 100_003)
KERNELS = {
    "sqrt": (jnp.sqrt, np.sqrt, np.abs(_X)),
    "exp": (jnp.exp, np.exp, _X),
    "expm1": (jnp.expm1, np.expm1, _X),
    "log": (jnp.log, np.log, np.abs(_X) + 1e-3),
    "log1p": (jnp.log1p, np.log1p, np.abs(_X)),
    "sin": (jnp.sin, np.sin, _X),
    "cos": (jnp.cos, np.cos, _X),
    "sinh": (jnp.sinh, np.sinh, _X),
    "cosh": (jnp.cosh, np.cosh, _X),
    "tanh": (jnp.tanh, np.tanh, _X),
}
"""XLA's elementwise kernels that the laws and integrators call (``grep jnp.`` over materials/,
integrators/, cslbench/), with arguments in their domains."""


@pytest.mark.parametrize("name", sorted(KERNELS))
def test_installed_jaxlib_kernels_agree_with_numpy(name):
    """A check of the installation, not of our code: each kernel over 10⁵ float64 values (long
    enough for the vector loops that jax-ml/jax#39352 broke for atan) within 4 ulp of NumPy's
    libm (the two libms' rounding differs by a few ulp; that bug's errors are O(1))."""
    jf, nf, arg = KERNELS[name]
    got, want = np.asarray(jax.jit(jf)(arg)), nf(arg)
    ok = want != 0
    assert np.max(_ulps(got[ok], want[ok])) <= 4.0, name
