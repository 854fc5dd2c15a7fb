"""Strut blocks: a lattice's struts split into contiguous ranges for the explicit step.

XLA's CPU backend runs each fused operation of a step on one thread; its thunk executor
runs *independent* operations at the same time.  An explicit step over all struts is one
chain of dependent operations (gather, frame products, law, forces), so a second core
finds almost nothing to do.  Split into k blocks, each with its own kinematics, law
update and force sums, the step has k independent chains, which the executor spreads
over its threads; the forces of the blocks are then added.  On one core the split only
adds work, so the automatic count follows the CPUs the process may use
(docs/notes/performance-decisions.md).  The result differs from the unsplit step only by the order in which each particle's strut
forces are summed (rounding).

Per-strut pytrees (law states, strains, stresses) travel as tuples of blocks:
``split_struts`` slices every leaf whose leading dimension is the struts (the
``AbstractMaterial`` contract) and ``merge_struts`` joins them again.
"""

from __future__ import annotations

import os

import jax
import jax.numpy as jnp
import numpy as np

MIN_BLOCK_STRUTS = 10_000
"""Fewest struts per block that the automatic block count allows: below this the
per-operation overhead of more, smaller operations outweighs the concurrency."""


def block_count(n_struts: int, threads: int | None = None) -> int:
    """Automatic number of strut blocks: one per thread of XLA's CPU pool (``threads``,
    default the CPUs this process may use), at most one per ``MIN_BLOCK_STRUTS`` struts,
    at least 1.  On other backends (GPU) 1: there each operation already runs in parallel."""
    if jax.default_backend() != "cpu":
        return 1
    if threads is None:
        threads = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    return max(1, min(threads, n_struts // MIN_BLOCK_STRUTS))


def block_bounds(n_struts: int, blocks: int) -> tuple[int, ...]:
    """Offsets (blocks + 1,) of ``blocks`` contiguous, nearly equal strut ranges."""
    if isinstance(blocks, bool) or not (isinstance(blocks, (int, np.integer)) and 1 <= blocks <= max(n_struts, 1)):
        raise ValueError(f"blocks = {blocks!r} must be an integer in [1, {n_struts}] (the number of struts)")
    return tuple(int(b) for b in np.linspace(0, n_struts, int(blocks) + 1).round().astype(int))


def _per_strut(x, n: int) -> bool:
    return getattr(x, "ndim", 0) >= 1 and x.shape[0] == n


def split_struts(tree, bounds: tuple[int, ...]) -> tuple:
    """``tree`` as one tree per block: leaves with the struts as leading dimension sliced,
    any other leaf (a state variable shared by all struts, such as the MS law's
    microprestress) given whole to every block."""
    n = bounds[-1]
    return tuple(
        jax.tree_util.tree_map(lambda a: a[lo:hi] if _per_strut(a, n) else a, tree)
        for lo, hi in zip(bounds[:-1], bounds[1:])
    )


def merge_struts(trees: tuple, bounds: tuple[int, ...]):
    """The inverse of ``split_struts``: per-strut leaves concatenated, shared ones taken from
    the first block (every block advances them alike)."""
    if len(trees) == 1:
        return trees[0]
    sizes = np.diff(bounds)

    def merge(*xs):
        if all(_per_strut(x, m) for x, m in zip(xs, sizes)):
            return jnp.concatenate(xs)
        return xs[0]

    return jax.tree_util.tree_map(merge, *trees)
