"""Where a benchmark figure came from: commit, date, machine and versions, stamped on every record.

A timing means little without the machine it ran on and the code it timed, so every product
benchmark writes its records through ``write`` below, which adds these keys to each one.
"""

from __future__ import annotations

import datetime
import json
import os
import platform
import subprocess
from pathlib import Path


def _commit() -> str | None:
    """The checked-out commit (with ``+dirty`` if the tree has changes), None outside git."""
    root = Path(__file__).resolve().parents[1]
    try:
        sha = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True, check=True, timeout=10
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=root,
            capture_output=True,
            text=True,
            timeout=10,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return None
    return sha + ("+dirty" if dirty else "")


def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def provenance() -> dict:
    """Commit, UTC date, machine (cores, CPU model, JAX device) and package versions."""
    import jax

    from cslbench.driver import versions

    device = jax.devices()[0]
    return {
        "commit": _commit(),
        "date": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "machine": {
            "cores": os.cpu_count(),
            "cpu": _cpu_model(),
            "system": platform.system(),
            "device": f"{device.platform}: {device.device_kind}",
        },
        "versions": versions(),
    }


def write(path, records: list[dict]) -> list[dict]:
    """Add ``provenance()`` to each record and write the list as JSON to ``path``; returns it."""
    stamp = provenance()
    out = [{**r, **stamp} for r in records]
    Path(path).write_text(json.dumps(out, indent=2) + "\n")
    return out


RESULTS = Path(__file__).resolve().parent / "results"
PAGE = Path(__file__).resolve().parents[1] / "docs" / "performance.md"

# (file, title, command, columns: (header, key, format))
TABLES = [
    (
        "strut_laws",
        "Strut laws: one update of a batch of random struts, JAX against plain NumPy",
        "python benchmarks/strut_laws.py --json benchmarks/results/strut_laws.json",
        [
            ("law", "law", "{}"),
            ("struts", "struts", "{:,}"),
            ("JAX updates/s", "strut_updates_per_s", "{:.2e}"),
            ("NumPy updates/s", "baseline_strut_updates_per_s", "{:.2e}"),
            ("ratio", "speedup", "{:.2f}"),
        ],
    ),
    (
        "creep_laws",
        "Creep laws: strut steps per second",
        "python benchmarks/creep_laws.py --json benchmarks/results/creep_laws.json",
        [
            ("law", "law", "{}"),
            ("solver", "solver", "{}"),
            ("struts", "struts", "{:,}"),
            ("strut steps/s", "strut_steps_per_s", "{:.2e}"),
        ],
    ),
    (
        "lattice_build",
        "Lattice build: seconds per stage",
        "python benchmarks/lattice_build.py --json benchmarks/results/lattice_build.json",
        [("stage", "stage", "{}"), ("particles", "particles", "{:,}"), ("seconds", "seconds", "{:.3f}")],
    ),
    (
        "lattice_step",
        "Explicit lattice step (rate-dependent CSL), JAX against the same step in NumPy/SciPy",
        "python benchmarks/lattice_step.py --json benchmarks/results/lattice_step.json",
        [
            ("particles", "particles", "{:,}"),
            ("struts", "struts", "{:,}"),
            ("JAX s/step", "jax_seconds_per_step", "{:.3e}"),
            ("NumPy s/step", "numpy_seconds_per_step", "{:.3e}"),
            ("ratio", "speedup", "{:.2f}"),
            ("Newton s/load step", "newton_seconds_per_load_step", "{:.2f}"),
        ],
    ),
    (
        "calibration",
        "Calibration at 0.15 scale: forward runs, a forward run with its Jacobian (p = 3), a whole calibration",
        "python benchmarks/calibration.py --whole --json benchmarks/results/calibration.json",
        [
            ("case", "case", "{}"),
            ("seconds", "seconds", "{:.1f}"),
            ("ratio to forward", "ratio_to_forward", "{:.2f}"),
            ("goal", "goal_ratio", "≤ {}"),
            ("evaluations", "evaluations", "{}"),
            ("stop", "stop", "{}"),
        ],
    ),
    (
        "calibration_evaluation",
        "Calibration: an evaluation at a new point against its runs alone (one seed; a two-seed ensemble on the fit's Dask cluster, and on a fresh cluster as before the fit kept one), and a Jacobian's secant steps on two workers against the same steps one by one",
        "python benchmarks/calibration.py --evaluation-only --json benchmarks/results/calibration_evaluation.json",
        [
            ("case", "case", "{}"),
            ("evaluation (s)", "seconds", "{:.1f}"),
            ("baseline (s)", "run_seconds", "{:.1f}"),
            ("ratio", "ratio_to_run", "{:.2f}"),
            ("goal", "goal_ratio", "≤ {}"),
        ],
    ),
    (
        "quasistatic",
        "Inertia-free runs: the converged equilibrium integrator against dynamic relaxation, same cases",
        "python benchmarks/quasistatic.py --json benchmarks/results/quasistatic.json",
        [
            ("case", "case", "{}"),
            ("integrator", "integrator", "{}"),
            ("seconds", "seconds", "{:.1f}"),
            ("ratio", "ratio_to_dynamic_relaxation", "{:.2f}"),
            ("peak (MPa)", "peak_MPa", "{:.4g}"),
            ("worst imbalance after the peak", "worst_imbalance_after_peak", "{:.1e}"),
            ("work of fracture (N/m)", "fracture_energy_N_per_m", "{:.2f}"),
            ("end / peak", "end_fraction_of_peak", "{:.3f}"),
        ],
    ),
    (
        "dif_sweep",
        "Study sweep: the small DIF study with 1 and 2 Dask workers",
        "python benchmarks/dif_sweep.py --json benchmarks/results/dif_sweep.json",
        [
            ("workers", "workers", "{}"),
            ("runs", "runs", "{}"),
            ("wall (s)", "wall_s", "{:.1f}"),
            ("efficiency", "efficiency", "{:.2f}"),
        ],
    ),
]


def _cell(fmt: str, value) -> str:
    if value is None:
        return ""
    try:
        return fmt.format(value)
    except (TypeError, ValueError):
        return str(value)


def render() -> str:
    """The performance page: one table per committed record file, with its provenance."""
    out = [
        "# Performance",
        "",
        "The current figures of the product benchmarks, rendered from the records committed in",
        "`benchmarks/results/` by `python benchmarks/record.py` (a test checks this page matches them).",
        "Each benchmark times JAX against a baseline measured in the same run; on a shared machine",
        "only such ratios are meaningful. What each benchmark measures: `benchmarks/README.md`;",
        "the decisions they informed: [performance decisions](notes/performance-decisions.md).",
        "",
    ]
    for name, title, command, columns in TABLES:
        path = RESULTS / f"{name}.json"
        if not path.is_file():
            continue
        records = json.loads(path.read_text())
        out += [f"## {title}", "", f"`{command}`", ""]
        first = records[0]
        if "commit" in first:
            m = first["machine"]
            v = first["versions"]
            out += [
                f"Commit `{(first['commit'] or 'unknown')[:12]}`, {first['date']}, {m['cores']} cores "
                f"({m['cpu']}), {m['device']}, jax {v.get('jax')}, jaxlib {v.get('jaxlib')}.",
                "",
            ]
        else:
            out += [
                "Recorded before the records carried their commit and machine: the project's 2-core CPU machine.",
                "",
            ]
        out.append("| " + " | ".join(h for h, _, _ in columns) + " |")
        out.append("|" + "---|" * len(columns))
        for r in records:
            out.append("| " + " | ".join(_cell(fmt, r.get(key)) for _, key, fmt in columns) + " |")
        out.append("")
    return "\n".join(out)


if __name__ == "__main__":
    PAGE.write_text(render())
    print(f"wrote {PAGE}")
