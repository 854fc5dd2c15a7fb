"""Run results: a tidy DataFrame plus JSON metadata, saved side by side."""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd


@dataclass
class Result:
    """What a run produced.

    Attributes:
        data: one row per recorded time; columns carry units in their names
            (``time_s``, ``strain_N``, ``stress_N_MPa``, ``effective_stress_MPa``...).
        meta: law, parameters, specimen, protocol, integrator, versions, wall time.
    """

    data: pd.DataFrame
    meta: dict = field(default_factory=dict)

    def save(self, directory) -> Path:
        """Write ``results.csv`` and ``meta.json`` into ``directory`` (created); returns it."""
        d = Path(directory)
        d.mkdir(parents=True, exist_ok=True)
        self.data.to_csv(d / "results.csv", index=False, float_format="%.10g")
        (d / "meta.json").write_text(json.dumps(self.meta, indent=2, default=_json_default) + "\n")
        return d

    @classmethod
    def load(cls, directory) -> "Result":
        d = Path(directory)
        return cls(pd.read_csv(d / "results.csv"), json.loads((d / "meta.json").read_text()))

    def plot(self, axes=None):
        """Three panels: σ_N-ε_N, σ_T-ε_T and effective σ-ε. Returns the figure."""
        import matplotlib.pyplot as plt

        if axes is None:
            fig, axes = plt.subplots(1, 3, figsize=(12, 3.6), constrained_layout=True)
        else:
            fig = np.ravel(axes)[0].figure
        df = self.data
        label = self.meta.get("law", {}).get("name")
        pairs = [("strain_N", "stress_N_MPa", "normal"), ("strain_T", "stress_T_MPa", "shear"),
                 ("effective_strain", "effective_stress_MPa", "effective")]
        for ax, (x, y, title) in zip(np.ravel(axes), pairs):
            if x in df and y in df:
                ax.plot(df[x], df[y], label=label)
            ax.set_xlabel(x.replace("_", " ") + " (-)")
            ax.set_ylabel(y.replace("_MPa", "").replace("_", " ") + " (MPa)")
            ax.set_title(title)
            ax.grid(alpha=0.3)
        if label:
            np.ravel(axes)[-1].legend()
        return fig


def _json_default(o):
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")
