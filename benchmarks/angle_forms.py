"""What each form of the coupling angle ω costs the explicit lattice step, and how wrong
``jnp.arctan`` is at the vector width where this machine's jaxlib breaks it.

    python benchmarks/angle_forms.py [--particles 20000] [--steps 20] [--calls 20] [--blocks K]
                                     [--json FILE]

The CSL laws compute ω = atan2(ε_N, √α ε_T) with ``materials.elementary.atan_from_hypot``
(the quarter-angle identity from ε: arithmetic, one square root), because jaxlib 0.10.2 gets
``jnp.arctan`` wrong on the CPU on some machines (jax-ml/jax#39352).  The two previous forms are
swapped into ``materials.effective.coupling_angle`` while one chunk each is traced: the case-split
form of 2026-12-17 (``case_split_angle``: min/max swap, π/4 shift, Cephes' rational) and, before
it, atan(ε_N/(√α ε_T)) by ``jnp.arctan`` (±π/2 at zero shear); the library's chunk is traced as
it is.  All are ``--steps``-step chunks of
``ExplicitDynamics`` (``lattice_step.chunk_call``, the benchmark's cube pulled at 1/s; ``--blocks``
strut blocks, default the automatic count), called in turn ``--calls`` times in one process
(``strut_blocks.alternate_calls``).  Reported: fastest and median ms/step of each form, their
ratios, the final displacements' difference, and for 10⁵ angles (``_pairs``) the largest error in
ulp of NumPy's arctan2 of each form, compiled with XLA's default options and with
``xla_cpu_prefer_vector_width=512``, where this machine's ``jnp.arctan`` is wrong in most
elements (measured, not asserted here; ``tests/test_elementary.py`` asserts the library's form).
"""

from __future__ import annotations

import contextlib
import sys
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from strut_blocks import compare_forms, forms_main  # noqa: E402

import materials.effective as effective  # noqa: E402
from materials.elementary import _ATAN_P, _ATAN_Q, _horner  # noqa: E402

WIDE = {"xla_cpu_prefer_vector_width": 512}


def arctan_angle(e_n, sa_et, eps=None):
    """The first coupling angle: atan(ε_N/(√α ε_T)) by ``jnp.arctan``, ±π/2 at zero shear."""
    shear = sa_et > 0.0
    return jnp.where(shear, jnp.arctan(e_n / jnp.where(shear, sa_et, 1.0)), jnp.sign(e_n) * (0.5 * jnp.pi))


_PIO2_HI = 1.57079632679489661923  # π/2 rounded to double ...
_PIO2_LO = 6.123233995736765886130e-17  # ... and what the rounding left out
_MID = 0.66  # the rational's range: above it, atan(t) = π/4 + atan((t - 1)/(t + 1))


def case_split_angle(y, x, r=None):
    """The second coupling angle (``materials.elementary.atan_ratio`` of 2026-12-17; ``r`` is
    not used): atan2(y, x) for x >= 0, in [-π/2, π/2], ±π/2 where x = 0 < |y|, 0 at (0, 0),
    within 2 ulp of NumPy's ``arctan2``.

    The reduction: t = min(|y|, x)/max(|y|, x) in [0, 1] (|ω| > π/4 takes π/2 minus the angle
    of the swapped pair), and t > 0.66 takes π/4 + atan((min − max)/(min + max)), so one
    division gives the reduced argument.  Below π/4 and 0.66 the ratio y/x keeps its sign,
    so dω/dy = 1/x at y = 0 needs no convention for the derivative of |y| there (Newton
    differentiates through ω), and ties |y| = x take the mid branch with both arguments in
    it (no min/max tie rule).
    """
    a = jnp.abs(y)
    swap = a > x
    lo = jnp.where(swap, x, a)
    hi = jnp.where(swap, a, x)
    mid = lo > _MID * hi
    plain = ~(swap | mid)
    num = jnp.where(mid, lo - hi, jnp.where(plain, y, lo))
    den = jnp.where(mid, lo + hi, jnp.where(hi == 0.0, 1.0, hi))
    t = num / den
    z = t * t
    w = t + t * (z * _horner(z, _ATAN_P) / _horner(z, _ATAN_Q, monic=True))
    w = jnp.where(mid, 0.5 * _PIO2_HI + (w + 0.5 * _PIO2_LO), w)
    w = jnp.where(swap, _PIO2_HI - (w - _PIO2_LO), w)
    # the plain branch carries y's sign already; the others were computed on |y|
    return jnp.where(plain | (y >= 0.0), w, -w)


FORMS = {"atan_from_hypot": effective.coupling_angle, "case_split": case_split_angle, "jnp.arctan": arctan_angle}


@contextlib.contextmanager
def angle_form(name):
    """``materials.effective.coupling_angle`` replaced by ``FORMS[name]`` while tracing; restored."""
    saved = effective.coupling_angle
    effective.coupling_angle = FORMS[name]
    try:
        yield
    finally:
        effective.coupling_angle = saved


def angle_errors(n=100_000, seed=2):
    """Largest error (ulp of NumPy's arctan2) of each form over n (y, x >= 0) pairs, compiled with
    the default options and with ``WIDE``; and the fraction of elements off by more than 4 ulp."""
    rng = np.random.default_rng(seed)
    y = rng.normal(size=n) * 10.0 ** rng.uniform(-5, 5, n)
    x = np.abs(rng.normal(size=n)) * 10.0 ** rng.uniform(-5, 5, n)
    r = np.sqrt(y * y + x * x)  # as the laws' effective strain: from its square
    want = np.arctan2(y, x)
    out = {}
    for name, fn in FORMS.items():
        for label, opts in (("default", None), ("width_512", WIDE)):
            got = np.asarray(jax.jit(fn, compiler_options=opts)(y, x, r))
            ulps = np.abs(got - want) / np.spacing(np.abs(want))
            out[f"{name}/{label}"] = {"max_ulp": float(ulps.max()), "fraction_wrong": float(np.mean(ulps > 4))}
    return out


def compare(particles=20_000, steps=20, calls=20, blocks=None, seed=0):
    rec = compare_forms(tuple(FORMS), angle_form, particles, steps, calls, blocks, seed)
    return {**rec, "angle_errors": angle_errors()}


def _report_errors(rec):
    print("ω of 10⁵ pairs against NumPy's arctan2:")
    for k, e in rec["angle_errors"].items():
        print(f"  {k:22s} max {e['max_ulp']:.3g} ulp, {100 * e['fraction_wrong']:.1f} % off by > 4 ulp")


def main(argv=None):
    return forms_main(__doc__, compare, argv, _report_errors)


if __name__ == "__main__":
    sys.exit(main() and 0)
