"""What the converged inertia-free integrator costs: the wall time of ``quasistatic`` (load steps
relaxed to equilibrium, steps cut where the load bends, snap-backs crossed as events) against
``dynamic-relaxation`` (the earlier ``quasistatic``: damped pseudo-dynamics over 50 periods),
measured in one run on the same lattices, with what each answer is worth: its peak and, for the
notched specimen, how much of the load after the peak is out of balance (``imbalance_ratio``)
and the work of fracture with its breakdown.

    python benchmarks/quasistatic.py [--prism-scale 0.15] [--notched-scale 0.3] [--json FILE]

Cases: the 0.15 prism in compression at 3.3e-5/s to 80 % past the peak (``dilger-calibrated``);
the 0.3 notched specimen, hinged, at 1e-4 mm/s to 1 % of the peak (or 1e-2 strain).  The
baseline is ``dynamic-relaxation`` on the same case in the same run.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import record

from cslbench.jobs.lattice import lattice_run
from cslbench.specimens import Notched
from cslbench.studies.notched import fracture_energy

PRISM = {"specimen": "prism", "mode": "compression", "rate": 3.3e-5, "stop_fraction": 0.8}
NOTCHED = {
    "specimen": "notched",
    "mode": "tension",
    "rate": 1.494e-6,
    "platen": "hinged",
    "max_strain": 1e-2,
    "stop_fraction": 0.01,
}
INTEGRATORS = ("dynamic-relaxation", "quasistatic")


def _case(name, scale, inputs, integrator) -> dict:
    start = time.perf_counter()
    res = lattice_run(params="dilger-calibrated", particles_scale=scale, snapshots=0, integrator=integrator, **inputs)
    seconds = time.perf_counter() - start
    d = res.data
    k = int(np.argmax(np.abs(d["sigma_A_MPa"])))
    out = {
        "case": name,
        "integrator": integrator,
        "particles_scale": scale,
        "seconds": seconds,
        "rows": len(d),
        "peak_MPa": float(abs(d["sigma_A_MPa"].iloc[k])),
        "worst_imbalance_after_peak": float(d["imbalance_ratio"].iloc[k:].max()),
    }
    if "load_N" in d:
        out.update(fracture_energy(d, Notched().scaled(scale).ligament_area_mm2))
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--prism-scale", type=float, default=0.15)
    ap.add_argument("--notched-scale", type=float, default=0.3)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    records = []
    for name, scale, inputs in (
        ("prism, compression 3.3e-5/s", args.prism_scale, PRISM),
        ("notched, hinged, 1e-4 mm/s", args.notched_scale, NOTCHED),
    ):
        for integrator in INTEGRATORS:
            records.append(_case(name, scale, inputs, integrator))
        base = records[-2]["seconds"]
        records[-1]["ratio_to_dynamic_relaxation"] = records[-1]["seconds"] / base
    print(f"{'case':<30}{'integrator':<20}{'seconds':>9}{'ratio':>7}{'peak':>10}{'imbalance':>11}{'W_F N/m':>9}")
    for r in records:
        print(
            f"{r['case']:<30}{r['integrator']:<20}{r['seconds']:>9.1f}"
            f"{r.get('ratio_to_dynamic_relaxation', 1.0):>7.2f}{r['peak_MPa']:>10.4g}"
            f"{r['worst_imbalance_after_peak']:>11.1e}{r.get('fracture_energy_N_per_m', float('nan')):>9.2f}"
        )
    if args.json:
        records = record.write(args.json, records)
    return records


if __name__ == "__main__":
    main()
