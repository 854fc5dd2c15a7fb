"""One evaluation of the targets (``Evaluation``) and its cache entry: written whole and
checksummed, read back only when complete, so that an interrupted calibration resumes from
what it finished."""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np


@dataclass
class Evaluation:
    """The targets at one point: log-parameters ``x``, ``values`` (m,), ``jacobian`` (m, p)
    of d value / d log p (None for a values-only evaluation), ``curves`` per run, ``error``
    (why the runs failed, else None)."""

    x: np.ndarray
    values: np.ndarray
    jacobian: np.ndarray | None = None
    curves: dict = field(default_factory=dict)
    error: str | None = None
    wall_s: float = 0.0
    sources: list | None = None
    """Per target, where its row of ``jacobian`` came from (``"jax"`` or ``"secant: why"``)."""
    caveats: list | None = None
    """Per target, ``derivative_caveat`` read off this evaluation's own runs (None: not read):
    where it is a reason, a derivative run along the same path would not hold either."""
    scatter: list | None = None
    """Per target, the standard error of its mean over its seeds (0 for one seed; None: one
    seed for every target)."""

    def to_json(self) -> dict:
        return {
            "x": self.x.tolist(),
            "values": [None if not np.isfinite(v) else float(v) for v in self.values],
            "jacobian": None if self.jacobian is None else self.jacobian.tolist(),
            "curves": self.curves,
            "error": self.error,
            "wall_s": self.wall_s,
            "sources": self.sources,
            "caveats": self.caveats,
            **({"scatter": self.scatter} if self.scatter is not None else {}),
        }

    @classmethod
    def from_json(cls, d: dict) -> Evaluation:
        jac = d["jacobian"]
        return cls(
            np.asarray(d["x"], float),
            np.array([np.nan if v is None else v for v in d["values"]], float),
            None if jac is None else np.asarray(jac, float),
            d["curves"],
            d["error"],
            d["wall_s"],
            d.get("sources"),
            d.get("caveats"),
            d.get("scatter"),
        )


def _checksum(body: dict) -> str:
    return hashlib.sha256(json.dumps(body, sort_keys=True).encode()).hexdigest()


def write_entry(path: Path, ev: Evaluation) -> None:
    """``ev`` into the cache entry ``path``, checksummed, written whole or not at all."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(f".tmp{os.getpid()}")
    body = ev.to_json()
    tmp.write_text(json.dumps({"evaluation": body, "sha256": _checksum(body)}))
    tmp.replace(path)


def read_entry(path: Path) -> Evaluation | None:
    """The cached evaluation in ``path``, or None where the entry is not a complete one that
    this bench wrote (cut short, edited, from before entries were checksummed): it is then
    computed again, as the studies' entries are."""
    try:
        doc = json.loads(path.read_text())
        body = doc["evaluation"]
        if doc["sha256"] != _checksum(body):
            return None
        return Evaluation.from_json(body)
    except (OSError, ValueError, KeyError, TypeError):
        return None
