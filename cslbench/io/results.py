"""Run results: a tidy table, JSON metadata and per-strut fields, saved side by side."""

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
            (strut: ``time_s``, ``strain_N``, ``stress_N_MPa``, ``effective_stress_MPa``...;
            lattice: ``time_s``, ``nominal_strain``, ``gauge_strain``, ``sigma_A_MPa``,
            the energies in N·mm...).
        meta: law, parameters, specimen, protocol, integrator, versions, wall time.
        snapshots: per-strut fields at the snapshot times, ``[(time_s, {name: (n,) array})]``
            (a lattice run's crack openings ``crack_opening_mm``; empty for a strut).
        lattice: the ``LatticeData`` the fields live on (VTK output), None for a strut.
        tangents: with derivatives asked for (``lattice_run(free=...)``), {observation:
            (rows, p) array}, each recorded observation's derivative with respect to the
            logarithms of the p free parameters; None otherwise (not written by ``save``).
    """

    data: pd.DataFrame
    meta: dict = field(default_factory=dict)
    snapshots: list = field(default_factory=list)
    lattice: object = None
    tangents: dict | None = None
    spec: object = None
    """The test that gave it (``cslbench.spec``), written as ``spec.toml``; None: none kept."""
    written: list = field(default_factory=list, repr=False)
    """The files the last ``save`` wrote."""

    @property
    def is_lattice(self) -> bool:
        return "sigma_A_MPa" in self.data

    def save(self, directory, *, figure: bool = False, overwrite: bool = False) -> Path:
        """Write ``results.csv``, ``meta.json``, with a ``spec`` its ``spec.toml``, and, with snapshots and a lattice,
        ``vtk/cracks_NNN.vtu`` + ``vtk/times.csv`` into ``directory`` (created); with
        ``figure`` also the plot (``curves.png`` for a strut, ``stress_strain.png`` for a
        lattice).  Returns the directory; ``written`` lists every file written.

        A folder that holds anything (another run's results, the user's own files) is refused
        (``ValueError``) unless ``overwrite``, which replaces the files earlier cslbench jobs
        wrote there and keeps the others, as ``--overwrite`` does; inside a command's own
        checked folder nothing is asked."""
        from .output import claim, staged

        target = claim(directory, overwrite=overwrite)
        with staged(target) as d:
            names = self._write(d, figure)
        self.written = [target / n for n in names]
        return target

    def _write(self, d: Path, figure: bool) -> list[str]:
        written = [d / "results.csv", d / "meta.json"]
        # every float as its shortest round-trip text, read back bit for bit (``load``): a run on a
        # Dask worker measures what the same run in this process gives (10 digits did not, and a
        # fit's secants magnified the difference)
        self.data.to_csv(written[0], index=False)
        written[1].write_text(json.dumps(self.meta, indent=2, default=json_default) + "\n")
        if self.spec is not None:
            written.append(d / "spec.toml")
            written[-1].write_text(self.spec.toml())
        if self.snapshots and self.lattice is not None:
            from .vtk import write_vtk

            (d / "vtk").mkdir(exist_ok=True)
            for i, (_, values) in enumerate(self.snapshots):
                written.append(write_vtk(self.lattice, d / "vtk" / f"cracks_{i:03d}.vtu", strut_fields=values))
            (d / "vtk" / "times.csv").write_text(
                "file,time_s\n" + "".join(f"cracks_{i:03d}.vtu,{t:.10g}\n" for i, (t, _) in enumerate(self.snapshots))
            )
            written.append(d / "vtk" / "times.csv")
        if figure:
            import matplotlib.pyplot as plt

            fig = self.plot()
            written.append(d / ("stress_strain.png" if self.is_lattice else "curves.png"))
            fig.savefig(written[-1], dpi=120)
            plt.close(fig)
        return [p.relative_to(d).as_posix() for p in written]

    @classmethod
    def load(cls, directory) -> Result:
        d = Path(directory)
        return cls(pd.read_csv(d / "results.csv"), json.loads((d / "meta.json").read_text()))

    def plot(self, axes=None):
        """A strut: three panels, σ_N-ε_N, σ_T-ε_T and effective σ-ε, strains in ‰ (a
        component that stays at round-off, the shear of pure tension, is said, not drawn).
        A lattice: σ_A and σ_R against the gauge strain (‰), compression shown positive.
        Returns the figure."""
        import matplotlib

        matplotlib.use("Agg", force=False)
        import matplotlib.pyplot as plt

        if self.is_lattice:
            return self._plot_lattice(axes)
        if axes is None:
            fig, axes = plt.subplots(1, 3, figsize=(12, 3.6), constrained_layout=True)
        else:
            fig = np.ravel(axes)[0].figure
        df = self.data
        label = self.meta.get("law", {}).get("name")
        pairs = [
            ("strain_N", "stress_N_MPa", "normal"),
            ("strain_T", "stress_T_MPa", "shear"),
            ("effective_strain", "effective_stress_MPa", "effective"),
        ]
        scale = float(np.max(np.abs(df["effective_stress_MPa"]))) if "effective_stress_MPa" in df else 0.0
        for ax, (x, y, title) in zip(np.ravel(axes), pairs):
            if x in df and y in df:
                if float(np.max(np.abs(df[y]))) <= 1e-9 * max(scale, 1e-300):
                    ax.text(0.5, 0.5, f"no {title} stress in this run", ha="center", transform=ax.transAxes)
                else:
                    ax.plot(df[x] * 1e3, df[y], label=label)
            ax.set_xlabel(x.replace("_", " ") + " (‰)")
            ax.set_ylabel(y.replace("_MPa", "").replace("_", " ") + " (MPa)")
            ax.set_title(title)
            ax.grid(alpha=0.3)
        if label and np.ravel(axes)[-1].lines:  # not where the panel only says "no effective stress"
            np.ravel(axes)[-1].legend()
        return fig

    def _plot_lattice(self, ax=None):
        import matplotlib.pyplot as plt

        if ax is None:
            fig, ax = plt.subplots(figsize=(6, 4), constrained_layout=True)
        else:
            fig = ax.figure
        df = self.data
        k = int(np.argmax(np.abs(df["sigma_A_MPa"].to_numpy())))
        compression = float(df["sigma_A_MPa"].iloc[k]) < 0
        sign = -1.0 if compression else 1.0
        ax.plot(sign * df["gauge_strain"] * 1e3, sign * df["sigma_A_MPa"], label="σ_A (driven end)")
        ax.plot(sign * df["gauge_strain"] * 1e3, sign * df["sigma_R_MPa"], "--", label="σ_R (fixed end)")
        gauge = sign * df["gauge_strain"].to_numpy()
        if k < len(gauge) - 1 and np.any(np.diff(gauge[k:]) < 0):
            # past the peak the crack opens outside the gauge and the material between the gauge points
            # unloads: the gauge strain falls while the driven end still moves on (a snap-back)
            ax.text(
                0.98,
                0.02,
                "past the peak the gauge strain may fall (snap-back):\nthe crack opens outside the gauge",
                ha="right",
                va="bottom",
                fontsize=7,
                transform=ax.transAxes,
            )
        ax.set_xlabel(("−" if compression else "") + "gauge strain (‰)")
        ax.set_ylabel(("−" if compression else "") + "nominal stress (MPa)")
        title = self.meta.get("title")
        if title:
            ax.set_title(title)
        ax.grid(alpha=0.3)
        ax.legend()
        return fig


def json_default(o):
    """``json.dumps`` default for NumPy scalars and arrays and paths."""
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def write_json(path, obj) -> Path:
    """Write ``obj`` as indented JSON (NumPy values as plain numbers) to ``path``; returns it."""
    path = Path(path)
    path.write_text(json.dumps(obj, indent=2, default=json_default) + "\n")
    return path
