"""``SteppedRelaxation`` on the tests' 30 x 30 x 120 mm bar with the rate-dependent law,
against Newton and the lumped-mass stepped reference, over its settings.

    python benchmarks/stepped_settings.py [--json FILE]

Tension at 0.2/s to 2.5e-4 nominal strain, gauge 60 mm, stopped at 0.8 × the peak (as
``relaxation_convergence.py`` and ``stepped_relaxation.py``).  For the defaults and for one
setting changed at a time (load steps 50 / 100 / 200, momentum 0 / 0.9, patience 30 / 300):
the peak of σ_A and its gauge strain, σ_A at the strain where the fine Newton run stopped
(interpolated; Newton's own value and the reference's peak are read from
``docs/results/relaxation_convergence.json`` and ``stepped_relaxation.json``), the largest
|σ_A − σ_R| up to the peak, how many steps stopped above ``rtol`` and their largest residual
ratio, and the wall time.  The rate-independent ``DynamicRelaxation`` at 40 periods is
timed alongside for the cost.  About 6 min on 2 cores.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

import materials
from cslbench.lattice import LatticeSpecimen, MixDesign, Shape, build_lattice
from cslbench.lattice.loading import uniaxial
from integrators import DynamicRelaxation, SteppedRelaxation

RATE, E_MAX = 0.2, 2.5e-4
RESULTS = Path(__file__).resolve().parents[1] / "docs" / "results"
VARIANTS = [{}, {"steps": 50}, {"steps": 100}, {"momentum": 0.0}, {"momentum": 0.9}, {"patience": 30},
            {"patience": 300}]


def references():
    """(Newton's last converged (strain, σ_A) at 1.25e-6 steps, the lumped-mass reference's peak)."""
    newton = next(r for r in json.loads((RESULTS / "relaxation_convergence.json").read_text())
                  if r["law"] == "csl-rate" and r["integrator"] == "newton 1.25e-06 (last step)")
    ref = json.loads((RESULTS / "stepped_relaxation.json").read_text())["summary"]
    return (newton["strain_at_peak"], newton["peak_MPa"]), ref["peak_MPa"]


def summary(out, at_strain, rtol):
    a, g = out["sigma_A_MPa"], out["gauge_strain"]
    k = int(np.argmax(a))
    above = out["residual_ratio"][1:] > rtol
    return {"peak_MPa": float(a[k]), "strain_at_peak": float(g[k]),
            "sigma_A_at_newton_strain_MPa": float(np.interp(at_strain, g[: k + 1], a[: k + 1])),
            "max_A_minus_R_to_peak": float(np.max(np.abs(a - out["sigma_R_MPa"])[: k + 1])),
            "steps_above_rtol": int(above.sum()), "rows": len(a),
            "max_residual_ratio": float(out["residual_ratio"].max())}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    (e_newton, s_newton), ref_peak = references()
    data = build_lattice(Shape((30.0, 30.0, 120.0)), MixDesign.from_toml(), seed=1)
    spec = LatticeSpecimen.from_data(data)
    law = materials.RateCSL(materials.load_parameters().csl)
    load = uniaxial(data, RATE, E_MAX / RATE, gauge=60.0, stop_fraction=0.8)
    SteppedRelaxation(steps=2).integrate(spec, law, uniaxial(data, RATE, 1e-6, gauge=60.0), progress=False)  # compile
    records = []
    print(f"Newton (1.25e-6 steps) stopped at {e_newton:.4e} with {s_newton:.4f} MPa; lumped-mass reference peak "
          f"{ref_peak:.4f} MPa")
    print(f"{'settings':>18}{'peak':>9}{'at strain':>11}{'at Newton':>11}{'|A-R|':>8}{'>rtol':>7}{'max res':>9}"
          f"{'wall s':>8}")
    for change in VARIANTS:
        integ = SteppedRelaxation(**change)
        start = time.perf_counter()
        out = integ.integrate(spec, law, load, progress=False)
        rec = {"settings": integ.describe(), "change": change, **summary(out, e_newton, integ.rtol),
               "wall_s": time.perf_counter() - start}
        records.append(rec)
        name = ",".join(f"{k}={v}" for k, v in change.items()) or "defaults"
        print(f"{name:>18}{rec['peak_MPa']:>9.4f}{rec['strain_at_peak']:>11.4e}{rec['sigma_A_at_newton_strain_MPa']:>11.4f}"
              f"{rec['max_A_minus_R_to_peak']:>8.4f}{rec['steps_above_rtol']:>7}{rec['max_residual_ratio']:>9.3f}"
              f"{rec['wall_s']:>8.1f}", flush=True)
    start = time.perf_counter()
    DynamicRelaxation(periods=40.0).integrate(spec, law, load, progress=False)
    dr_wall = time.perf_counter() - start
    print(f"DynamicRelaxation(periods=40), same run: {dr_wall:.1f} s")
    if args.json:
        Path(args.json).write_text(json.dumps({"newton_last_step": {"strain": e_newton, "sigma_A_MPa": s_newton},
                                               "lumped_mass_reference_peak_MPa": ref_peak, "runs": records,
                                               "dynamic_relaxation_40_wall_s": dr_wall}, indent=2) + "\n")
    return records


if __name__ == "__main__":
    main()
