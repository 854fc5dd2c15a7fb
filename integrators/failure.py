"""Failure replay of a lattice run: which strut broke first, when, and its own history.

When the explicit loop finds a non-finite state at the end of a chunk, the chunk is run
again from its start recording, per step, whether any strut went non-finite; the first
such strut's strain history is then recorded from t = 0 (the run is deterministic) and
written as a single-strut reproducer:

    DIR/strut_<id>_history.csv   time_s, strain_N, strain_M, strain_L (one row per step)
    DIR/strut_<id>.json          strut id, particles, geometry, law, step, time, strain,
                                 stress and state before and at the failure

``cslbench.jobs.replay.replay_failure`` (or ``cslbench strut --history ... --steps-per-segment 1``)
drives one strut of the same geometry through that history.
"""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

import jax
import numpy as np

from .errors import NonFiniteStateError


def registered_name(material) -> str:
    """The name ``material``'s class is registered under in the entry-point group
    ``cslbench.laws`` (what ``cslbench strut --law`` takes), else the class name."""
    from importlib import metadata

    cls = type(material)
    for ep in metadata.entry_points(group="cslbench.laws"):
        if ep.value == f"{cls.__module__}:{cls.__qualname__}":
            return ep.name
    return cls.__name__


def _plain(tree) -> dict:
    """JSON view of a per-strut state slice: {leaf path: float or list} (NaN as 'nan')."""

    def leaf(x):
        a = np.asarray(x, dtype=float)
        vals = [v if np.isfinite(v) else str(v) for v in a.ravel().tolist()]
        return vals[0] if a.ndim == 0 else vals

    return {jax.tree_util.keystr(path) or "value": leaf(x) for path, x in jax.tree_util.tree_flatten_with_path(tree)[0]}


def strut_history(run_chunk, first, chunks: int, per_chunk: int, last_steps: int, strut: int):
    """Time, strain, stress and state of one strut at every step from t = 0 through
    ``chunks`` full chunks and ``last_steps`` steps of the next (replayed)."""
    carry, parts = first, []
    for c in range(chunks + 1):
        n = per_chunk if c < chunks else last_steps
        if n == 0:
            break
        carry, ys = run_chunk(c, carry, n, strut)
        parts.append(jax.tree_util.tree_map(lambda x: np.asarray(x)[:n], ys))
    return jax.tree_util.tree_map(lambda *xs: np.concatenate(xs), *parts)


def locate_failure(
    run_chunk,
    first,
    prev,
    chunk: int,
    per_chunk: int,
    done: int,
    steps: int,
    specimen,
    material,
    partial: dict,
    failure_dir=None,
) -> NonFiniteStateError:
    """Locate the first non-finite strut in the failing chunk, write its reproducer and
    return the error to raise (message: strut id, step, time, strain, state, files)."""
    _, (any_bad, first_bad) = run_chunk(chunk, prev, steps, -1)
    any_bad = np.asarray(any_bad)
    if not any_bad.any():
        # a non-finite displacement or force without a non-finite strut (e.g. a blown-up
        # mass): nothing to reproduce on one strut
        return NonFiniteStateError(
            f"non-finite lattice state in steps {done + 1}-{done + steps} (no strut "
            "state became non-finite first: check masses and the time step)",
            partial,
        )
    j = int(np.argmax(any_bad))
    k = int(np.asarray(first_bad)[j])
    t, strain, stress, state = strut_history(run_chunk, first, chunk, per_chunk, j + 1, k)
    g = specimen.struts
    l, l1, l_a = (float(np.asarray(a)[k]) for a in (g.l, g.l1, g.l_a))
    d1 = 2.0 * l_a * l1 / l
    ends = specimen.ends
    out = Path(failure_dir) if failure_dir is not None else Path(tempfile.mkdtemp(prefix="cslbench-failure-"))
    out.mkdir(parents=True, exist_ok=True)
    csv = out / f"strut_{k}_history.csv"
    rows = np.column_stack([np.concatenate([[0.0], t]), np.vstack([np.zeros(3), strain])])
    np.savetxt(csv, rows, delimiter=",", header="time_s,strain_N,strain_M,strain_L", comments="", fmt="%.17g")
    name = registered_name(material)
    info = {
        "strut": k,
        "particles": [int(e) for e in np.asarray(ends)[k]],
        "step": done + j + 1,
        "time_s": float(t[-1]),
        "strain": strain[-1].tolist(),
        "stress_before_MPa": stress[-2].tolist() if len(stress) > 1 else [0.0, 0.0, 0.0],
        "stress_MPa": _plain(stress[-1]),
        "state_before": _plain(jax.tree_util.tree_map(lambda x: x[-2] if len(x) > 1 else x[-1], state)),
        "state": _plain(jax.tree_util.tree_map(lambda x: x[-1], state)),
        "geometry": {"length_mm": l, "d1_mm": d1, "d2_mm": 2.0 * l_a - d1, "area_mm2": float(np.asarray(g.area)[k])},
        "law": name,
        "law_class": type(material).__name__,
        "history": csv.name,
    }
    js = out / f"strut_{k}.json"
    js.write_text(json.dumps(info, indent=2) + "\n")
    geo = info["geometry"]
    err = NonFiniteStateError(
        f"strut {k} became non-finite at step {info['step']} (t = {info['time_s']:.6g} s) with strain (N, M, L) = "
        f"{np.array2string(strain[-1], precision=6)}; stress before {np.array2string(stress[-2] if len(stress) > 1 else stress[-1], precision=6)} MPa; "
        f"state before {info['state_before']}.  Single-strut reproducer: {js} (replay: cslbench strut --law {name} "
        f"--history {csv} --steps-per-segment 1 --strut-length {geo['length_mm']:.6g} --diameters "
        f"{geo['d1_mm']:.6g} {geo['d2_mm']:.6g} --out DIR)",
        partial,
    )
    err.strut, err.reproducer = k, js
    return err
