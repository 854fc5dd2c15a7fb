"""Replay a lattice failure on one strut (the reproducer written by ``integrators.failure``)."""

from __future__ import annotations

import json
from pathlib import Path

from integrators import NonFiniteStateError, StrutControl

from .driver import run
from .protocols import from_csv
from .specimens import SingleStrut


def replay_failure(path, material):
    """Drive one strut of the failed strut's geometry through its recorded strain history
    (one step per recorded lattice step) with ``material``.

    Returns ``(info, outcome)``: the reproducer's JSON (dict) and either the
    ``NonFiniteStateError`` the replay raised (the failure reproduced) or the ``Result``
    (it did not: the failure needs the lattice around the strut)."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"reproducer = {str(path)!r}: no such file")
    info = json.loads(path.read_text())
    g = info["geometry"]
    strut = SingleStrut(g["length_mm"], g["d1_mm"], g["d2_mm"], g["area_mm2"])
    protocol = from_csv(path.parent / info["history"], steps_per_segment=1)
    try:
        return info, run(strut, material, StrutControl(), protocol, progress=False)
    except NonFiniteStateError as err:
        return info, err
