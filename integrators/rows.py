"""What a run returns: ``Rows``, its recorded table and what came with it, and the
``Recorder`` the loop fills row by row."""

from __future__ import annotations

from typing import NamedTuple

import equinox as eqx
import numpy as np

STOP_REASONS = ("end", "stop", "interrupted", "failed")
"""Why a run ended: ``end`` it reached the protocol's end; ``stop`` the protocol's stop event
fired (e.g. the load fell below a fraction of its peak); ``interrupted`` a signal stopped it
(``Rows.interrupted`` names it); ``failed`` an ``IntegrationError`` ended it (``err.partial``)."""


class Snapshot(NamedTuple):
    """The struts at one recorded time."""

    time_s: float
    strain: np.ndarray
    """(s, 3) strut strains (N, M, L)."""
    stress: np.ndarray
    """(s, 3) strut stresses, MPa."""
    fields: dict = {}
    """Per-strut fields (name -> (s,)) the integrator measured itself (a load stepper's
    dissipation per strut, N·mm)."""


class Final(NamedTuple):
    """The state a run ended in (to continue it, or to inspect it)."""

    q: np.ndarray
    """(p, 6) particle displacements and rotations, mm and rad."""
    state: object
    """The law's state of every strut (its own pytree)."""
    strain: np.ndarray | None = None
    """(s, 3) strut strains where the integrator keeps them."""
    stress: np.ndarray | None = None
    """(s, 3) strut stresses, MPa, where the integrator keeps them."""


class Rows(eqx.Module):
    """The rows of one run.

    ``columns``: name -> array with one entry per recorded row (``time_s`` first; the
    observations, energies and diagnostics each integrator documents; a strut run's
    ``strain`` and ``stress`` are (rows, 3)); ``rows[name]`` reads one.  ``tangents``: the
    derivative rows of the observations, {name: (rows, p)}, where derivatives were propagated.
    ``info``: facts of the run that are not rows (the explicit step ``dt_s``, the time scales
    of a relaxation...), which the result's metadata records.
    """

    columns: dict
    snapshots: tuple = ()
    tangents: dict | None = None
    stop_reason: str = "end"
    interrupted: str | None = None
    info: dict = eqx.field(default_factory=dict)
    final: Final | None = None

    def __check_init__(self):
        if self.stop_reason not in STOP_REASONS:
            raise ValueError(f"stop_reason = {self.stop_reason!r} must be one of {STOP_REASONS}")

    def __getitem__(self, name: str) -> np.ndarray:
        return self.columns[name]

    def __contains__(self, name: str) -> bool:
        return name in self.columns

    def get(self, name: str, default=None):
        """The column ``name``, ``default`` where there is none."""
        return self.columns.get(name, default)

    def __len__(self) -> int:
        """The number of recorded rows."""
        return len(self.columns["time_s"]) if "time_s" in self.columns else 0


class Recorder:
    """The rows of a running run, appended a block at a time; ``rows[name]`` is the list of
    the column's values so far (what a protocol's stop and jump events read)."""

    def __init__(self, first: dict, tangents: dict | None = None):
        self.columns = {k: [v] for k, v in first.items()}
        self.tangents = None if tangents is None else {k: [v] for k, v in tangents.items()}

    def append(self, row: dict, tangents: dict | None = None) -> None:
        for k, v in row.items():
            self.columns[k].append(v)
        if tangents is not None:
            for k, v in tangents.items():
                self.tangents[k].append(v)

    def __getitem__(self, name: str) -> list:
        return self.columns[name]

    def __contains__(self, name: str) -> bool:
        return name in self.columns

    def rows(self, blocks: bool = False, **fields) -> Rows:
        """The complete rows as a ``Rows`` (``fields`` its other fields): the columns cut to
        the last row every column has (an interrupt may land between two appends of the same
        step), the tangents to the rows kept.  ``blocks``: each append was a block of rows
        (a leading axis), joined rather than stacked."""
        join = np.concatenate if blocks else np.asarray
        cols = {k: join(v) for k, v in self.columns.items()}
        n = min((len(v) for v in cols.values()), default=0)
        cols = {k: v[:n] for k, v in cols.items()}
        tangents = None
        if self.tangents is not None:
            tangents = {k: np.stack(v[:n]) for k, v in self.tangents.items()}
        return Rows(columns=cols, tangents=tangents, **fields)
