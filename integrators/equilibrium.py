"""How far a lattice state is from equilibrium: the load it carries and the forces out of
balance, measured the same way by every lattice integrator (the rows ``residual_ratio`` and
``imbalance_ratio``)."""

from __future__ import annotations

import numpy as np


def load(f, pdof) -> float:
    """Half the summed |reaction forces| on the prescribed translations (N, moments left
    out): the load carried from the driven to the held end."""
    return 0.5 * float(np.abs(f[pdof[pdof % 6 < 3]]).sum())


def net_free_force(f, free) -> float:
    """|Σ f| over the free translations (N): internal forces sum to zero, so this is the net
    reaction out of balance — for a uniaxial test, the driven and the held ends' loads apart
    (inertia and drag in a dynamic run, the residual in a load-stepped one)."""
    t = free[free % 6 < 3]
    return float(np.linalg.norm(np.bincount(t % 6, weights=f[t], minlength=3)))


def ratios(f, free, pdof, peak: float) -> tuple[float, float]:
    """(max |free-DOF force|, net free force) over ``peak``, the largest load so far (N)."""
    scale = max(peak, 1e-300)
    return float(np.abs(f[free]).max()) / scale, net_free_force(f, free) / scale
