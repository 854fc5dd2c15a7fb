"""The single-strut reproducer of a lattice failure (written by ``integrators.failure``), read back."""

from __future__ import annotations

import json
from pathlib import Path

from ..protocols import StrutProtocol, from_csv
from ..specimens import SingleStrut


def read_reproducer(path) -> tuple[dict, SingleStrut, StrutProtocol]:
    """``(info, strut, protocol)`` of the reproducer JSON ``path``: its record, one strut of
    the failed strut's geometry, and its recorded strain history, one step per recorded
    lattice step (``cslbench.jobs.replay_failure`` runs it)."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"reproducer = {str(path)!r}: no such file")
    info = json.loads(path.read_text())
    g = info["geometry"]
    strut = SingleStrut(g["length_mm"], g["d1_mm"], g["d2_mm"], g["area_mm2"])
    return info, strut, from_csv(path.parent / info["history"], steps_per_segment=1)
