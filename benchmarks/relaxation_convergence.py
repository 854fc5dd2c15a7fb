"""How the quasi-static dynamic relaxation converges with its drive time, against explicit
dynamics at a slow rate and Newton equilibrium, on the tests' 30 x 30 x 120 mm bar.

    python benchmarks/relaxation_convergence.py [--periods 40 100 160] [--json FILE]

Tension at 0.2/s (≈ 27 wave transits to the peak), CSL and rate-dependent CSL: the σ_A
peak of explicit dynamics and of DynamicRelaxation at each ``periods`` (ζ = 0.2), with
σ_A − σ_R before the peak; Newton (``QuasiStatic``) equilibrium, the inertia-free reference,
to its last converged step before the snap-back: the rate-independent CSL (any rate gives the
same curve; 1.25e-6 strain steps) and the rate-dependent one at 0.2/s (2.5e-6 and 1.25e-6
strain steps, ``rtol`` 1e-5: at the default 1e-6 the residual stalls at ~1.3e-6 of the
reaction once struts soften). About 30 min on 2 cores, most of it the last Newton run.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

import materials
from cslbench.lattice import LatticeSpecimen, MixDesign, Shape, build_lattice
from cslbench.lattice.loading import uniaxial
from integrators import ConvergenceError, DynamicRelaxation, ExplicitDynamics, QuasiStatic

RATE, E_MAX = 0.2, 2.5e-4


def peak(out):
    a = out["sigma_A_MPa"]
    k = int(np.argmax(a))
    return float(a[k]), float(out["gauge_strain"][k]), float(np.max(np.abs(a - out["sigma_R_MPa"])[: k + 1]))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--periods", type=float, nargs="+", default=[40.0, 100.0, 160.0])
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    data = build_lattice(Shape((30.0, 30.0, 120.0)), MixDesign.from_toml(), seed=1)
    spec = LatticeSpecimen.from_data(data)
    ps = materials.load_parameters()
    load = lambda: uniaxial(data, RATE, E_MAX / RATE, gauge=60.0, ramp=0.05 * E_MAX / RATE, stop_fraction=0.5)
    records = []
    print(f"{'law':<9}{'integrator':<22}{'peak MPa':>10}{'strain':>11}{'|A-R| MPa':>11}")
    for name, law in (("csl", materials.CSL(ps.csl)), ("csl-rate", materials.RateCSL(ps.csl))):
        runs = [("explicit", ExplicitDynamics(record_every=10))]
        runs += [(f"relaxation {p:g}", DynamicRelaxation(periods=p, record_every=20)) for p in args.periods]
        for label, integ in runs:
            p, e, d = peak(integ.integrate(spec, law, load()))
            records.append({"law": name, "integrator": label, "peak_MPa": p, "strain_at_peak": e, "max_A_minus_R": d})
            print(f"{name:<9}{label:<22}{p:>10.3f}{e:>11.3e}{d:>11.3f}", flush=True)
    # (law, its rate, strain step, QuasiStatic options); the rate-dependent law twice, as the
    # last step before the snap-back moves with the step
    newton = (("csl", materials.CSL(ps.csl), 1e-3, 1.3e-4, 1.25e-6, {}),
              ("csl-rate", materials.RateCSL(ps.csl), RATE, 2.2e-4, 2.5e-6, {"rtol": 1e-5, "max_cuts": 3}),
              ("csl-rate", materials.RateCSL(ps.csl), RATE, 2.2e-4, 1.25e-6, {"rtol": 1e-5, "max_cuts": 4}))
    for name, law, rate, e_end, de, options in newton:
        integ = QuasiStatic(steps=round(e_end / de), **options)
        try:
            out = integ.integrate(spec, law, uniaxial(data, rate, e_end / rate, gauge=60.0))
        except ConvergenceError as err:
            out = err.partial
        p, e, d = peak(out)
        label = f"newton {de:g} (last step)"
        records.append({"law": name, "integrator": label, "peak_MPa": p, "strain_at_peak": e, "max_A_minus_R": d})
        print(f"{name:<9}{label:<22}{p:>10.3f}{e:>11.3e}{d:>11.3f}", flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(records, indent=2) + "\n")
    return records


if __name__ == "__main__":
    main()
