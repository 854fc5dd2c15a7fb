"""Replay a lattice failure on one strut."""

from __future__ import annotations

from integrators import NonFiniteStateError, StrutControl

from ..driver import run
from ..io.reproducer import read_reproducer


def replay_failure(path, material):
    """Drive one strut of the failed strut's geometry through its recorded strain history
    (``cslbench.io.read_reproducer``) with ``material``.

    Returns ``(info, outcome)``: the reproducer's JSON (dict) and either the
    ``NonFiniteStateError`` the replay raised (the failure reproduced) or the ``Result``
    (it did not: the failure needs the lattice around the strut)."""
    info, strut, protocol = read_reproducer(path)
    try:
        return info, run(strut, material, StrutControl(), protocol, progress=False)
    except NonFiniteStateError as err:
        return info, err
