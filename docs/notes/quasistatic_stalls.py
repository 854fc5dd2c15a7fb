"""Diagnose the load steps ``quasistatic`` accepts above rtol (docs/known-issues.md, "The prism's
strength gets secants"): the 0.1 prism in compression at 3.3e-5/s, ``dilger-calibrated``, seed 0.

At each of the first N steps accepted above rtol, the step is solved again
(1) over fractions of its length from the same start, (2) with no patience and 5000 iterations,
and the residual ratio each reaches is printed; the run then goes on as shipped.

    python docs/notes/quasistatic_stalls.py [LAW] [N]      (LAW: csl-rate (default) or csl; N: 3)
"""

import dataclasses
import sys

from cslbench.jobs.lattice import lattice_run
from integrators.load_stepping import LoadStepping

LAW = sys.argv[1] if len(sys.argv) > 1 else "csl-rate"
N = int(sys.argv[2]) if len(sys.argv) > 2 else 3
FRACTIONS = (1 / 2, 1 / 4, 1 / 8, 1 / 16, 1 / 64, 1 / 256, 1 / 1024)
shipped = LoadStepping._equilibrium
seen = []


def _ratio(res) -> str:
    status, _, _, _, iterations, r, scale = res
    return f"{status}, {iterations} iterations, residual ratio {r / scale:.2e}"


def diagnosed(self, state, u1, t1, dt):
    res = shipped(self, state, u1, t1, dt)
    _, _, _, _, _, r, scale = res
    if res[0] != "ok" or r <= 2 * self.tolerance * scale or len(seen) >= N:
        return res
    seen.append(float(t1))
    print(f"\nstep to t = {float(t1):.4f} s (dt {float(dt):.3e} s): {_ratio(res)}", flush=True)
    for s in FRACTIONS:  # the same start, a shorter step (the drive, the time and Δt scaled alike)
        part = shipped(self, state, state.u + s * (u1 - state.u), state.t + s * dt, s * dt)
        print(f"  {s:.5f} of the step: {_ratio(part)}", flush=True)
    patient = dataclasses.replace(self, patience=5000, max_iter=5000)
    print(f"  no patience, 5000 iterations: {_ratio(shipped(patient, state, u1, t1, dt))}", flush=True)
    if len(seen) == N:
        raise SystemExit(0)
    return res


LoadStepping._equilibrium = diagnosed
lattice_run(specimen="prism", mode="compression", rate=3.3e-5, params="dilger-calibrated", law=LAW,
            integrator="quasistatic", particles_scale=0.1, max_strain=1.6e-3, snapshots=0, seed=0)  # fmt: skip
