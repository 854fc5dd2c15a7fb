"""What each form of the struts' frame products costs the explicit lattice step.

    python benchmarks/frame_products.py [--particles 20000] [--steps 20] [--calls 20] [--blocks K]
                                        [--seed 0] [--json FILE]

Every step turns each strut's displacement jump into local strains, ε = R d / l, and its local
stresses into a global force, t = Rᵀ A σ, with R the strut's frame (rows n, m, ℓ).  Three forms
are traced into one ``--steps``-step chunk each of ``ExplicitDynamics`` (``lattice_step.chunk_call``,
the benchmark's cube pulled at 1/s; ``--blocks`` strut blocks, default the automatic count) and
called in turn ``--calls`` times in one process (``strut_blocks.alternate_calls``):

- ``fenced columns``, the library's (``cslbench.kinematics``, since 2026-12-17): each product as
  three elementwise products with the frame's columns or rows, inside ``kinematics.fenced``, a
  conditional that XLA's fusion cannot cross;
- ``batched dot``, the form it replaced: ``jnp.einsum`` of the (n, 3, 3) frames, which XLA
  compiles to a batched ``dot``;
- ``unfenced columns``: the library's products without the conditional, left to XLA's fusion.

The two others are swapped into ``cslbench.kinematics`` (its ``to_local``, ``to_global`` and
``fenced``) while their chunk is traced.  Reported: fastest and median ms/step of each form, the
ratios to the library's form and the final displacements' difference.  The forms differ only by
rounding.
"""

from __future__ import annotations

import contextlib
import sys
from pathlib import Path

import jax.numpy as jnp

sys.path.insert(0, str(Path(__file__).resolve().parent))
from strut_blocks import compare_forms, forms_main  # noqa: E402

import cslbench.kinematics as kinematics  # noqa: E402


def _unfenced(fn, *args):
    return fn(*args)


def _dot_local(frames, v):
    return jnp.einsum("sab,sb->sa", frames, v)


def _dot_global(frames, v):
    return jnp.einsum("sba,sb->sa", frames, v)


FORMS = {
    "fenced columns": {},
    "batched dot": {"to_local": _dot_local, "to_global": _dot_global, "fenced": _unfenced},
    "unfenced columns": {"fenced": _unfenced},
}


@contextlib.contextmanager
def frame_form(name):
    """``cslbench.kinematics``' functions replaced by ``FORMS[name]``'s while tracing; restored."""
    saved = {k: getattr(kinematics, k) for k in FORMS[name]}
    for k, fn in FORMS[name].items():
        setattr(kinematics, k, fn)
    try:
        yield
    finally:
        for k, fn in saved.items():
            setattr(kinematics, k, fn)


def compare(particles=20_000, steps=20, calls=20, blocks=None, seed=0):
    return compare_forms(tuple(FORMS), frame_form, particles, steps, calls, blocks, seed)


def main(argv=None):
    return forms_main(__doc__, compare, argv)


if __name__ == "__main__":
    sys.exit(main() and 0)
