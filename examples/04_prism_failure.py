"""
# A small prism to failure, with and without inertia

The paper's central point is that much of concrete's measured dynamic strength increase is
structural inertia, not material behaviour. This tutorial pulls a small lattice prism apart at
2/s twice, both times with the rate-dependent CSL law:

- with inertia (`ExplicitDynamics`): the particles have mass, and the driven end's stress σ_A
  and the fixed end's σ_R differ while stress waves cross the specimen;
- without inertia (`quasistatic`, the bench's recommended inertia-free integrator): every
  recorded row is an equilibrium, so σ_A = σ_R, and the law still sees each step's own rate.

It then checks the energy balance of the dynamic run and draws the crack pattern at failure.
The prism is 40 × 40 × 80 mm (307 particles and 492 surface nodes), loaded along z with frictionless ends; the
gauge is its central 40 mm.
"""

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import LineCollection

import cslbench
import materials
from cslbench.lattice import MixDesign, Shape, build_lattice
from cslbench.protocols.lattice import uniaxial
from cslbench.specimens import LatticeSpecimen
from integrators import Equilibrium, ExplicitDynamics
from integrators.explicit import ENERGIES

data = build_lattice(Shape((40.0, 40.0, 80.0)), MixDesign.from_toml(), seed=0)
spec = LatticeSpecimen.from_data(data)
law = materials.RateCSL(materials.load_parameters().csl)
rate, end_strain = 2.0, 6e-4  # 1/s; the run stops earlier, at half the peak past it
duration = end_strain / rate
loading = uniaxial(data, rate, duration, gauge=40.0, ramp=0.1 * duration, stop_fraction=0.5)
print(f"{data.n_aggregate} particles, {len(data.ends)} struts")

# %%
# ## 1. The two runs
#
# The explicit run takes time steps of 0.8 × the lattice's stable step, a few hundred of them
# to the stop. The inertia-free run takes 12 load steps, each relaxed to equilibrium. Near the
# peak it cuts its steps where the load bends, which is why it records more rows than 12.

dynamic = cslbench.run(spec, law, ExplicitDynamics(record_every=10), loading, progress=False)
# the inertia-free run to 0.7 of its peak: each load step past it iterates longer
to_07 = uniaxial(data, rate, duration, gauge=40.0, ramp=0.1 * duration, stop_fraction=0.7)
static = cslbench.run(spec, law, Equilibrium(steps=12), to_07, progress=False)
dyn, sta = dynamic.data, static.data
dt = dynamic.meta["dt_s"]
print(f"explicit: dt = {dt * 1e6:.3g} µs, {dyn['time_s'].iloc[-1] / dt:.0f} steps; quasistatic: {len(sta)} rows")
for name, d in (("with inertia", dyn), ("without inertia", sta)):
    k = int(np.argmax(d["sigma_A_MPa"]))
    print(f"{name:>16}: peak σ_A = {d['sigma_A_MPa'][k]:.3f} MPa at gauge strain {d['gauge_strain'][k]:.3g}")

fig, ax = plt.subplots(figsize=(6.5, 4.2), constrained_layout=True)
ax.plot(dyn["gauge_strain"] * 1e3, dyn["sigma_A_MPa"], label="σ_A, with inertia (driven end)")
ax.plot(dyn["gauge_strain"] * 1e3, dyn["sigma_R_MPa"], "--", label="σ_R, with inertia (fixed end)")
ax.plot(sta["gauge_strain"] * 1e3, sta["sigma_A_MPa"], "o-", ms=3, label="σ*, without inertia")
ax.set(xlabel="gauge strain (‰)", ylabel="nominal stress (MPa)", title="prism in tension at 2/s")
ax.grid(alpha=0.3)
ax.legend(fontsize=8)

# %%
# Up to the peak the two runs are close: the specimen is small and 2/s is a modest rate, so
# inertia adds little here. σ_R lags σ_A by the time a wave takes to cross the specimen. Past
# the peak they part. Without inertia the load falls at almost constant gauge strain: the crack
# opens mostly above the central 40 mm gauge (z ≈ 55–70 mm, in the picture below), so the gauge
# unloads while the crack opens. With inertia, the particles' momentum carries the gauge on
# while the stress falls. The paper's figures go to
# 10/s on the 240 mm prism, where inertia lifts the peak (`cslbench study dif`).

# %%
# ## 2. Where the work goes
#
# In the dynamic run, the work of the driven end goes into elastic energy, kinetic energy and
# the energy the struts dissipate as they crack. Their sum should match the work at every row.

fig, ax = plt.subplots(figsize=(6.5, 4.2), constrained_layout=True)
t = dyn["time_s"] * 1e6
for key in ENERGIES[:4]:
    ax.plot(t, dyn[key], label=key.replace("_Nmm", "").replace("_", " "))
stored = sum(dyn[k] for k in ENERGIES[1:])
ax.plot(t, stored, ":", color="k", label="elastic + kinetic + dissipated")
ax.set(xlabel="time (µs)", ylabel="energy (N·mm)", title="energy balance, with inertia")
ax.grid(alpha=0.3)
ax.legend(fontsize=8)
W = dyn["external_work_Nmm"].to_numpy()
print(f"balance error at the end: {abs(W[-1] - stored.iloc[-1]) / W[-1]:.1e} of the external work")

# %%
# ## 3. The crack pattern at failure
#
# Each snapshot holds every strut's crack opening w (mm), its inelastic strain times its length.
# Drawn on the x–z plane, the struts that opened by more than 5 µm show the crack. The VTK
# files of `cslbench lattice run` hold the same field for ParaView (docs/lattices.md).

_, fields = dynamic.snapshots[-1]
w = np.asarray(fields["crack_opening_mm"])
x = data.positions
segments = x[data.ends][:, :, [0, 2]]
fig, ax = plt.subplots(figsize=(4.2, 7), constrained_layout=True)
ax.add_collection(LineCollection(segments, colors="0.85", linewidths=0.3))
open_ = w > 5e-3
order = np.argsort(w[open_])
lines = LineCollection(segments[open_][order], array=w[open_][order] * 1e3, cmap="inferno_r", linewidths=1.5)
ax.add_collection(lines)
fig.colorbar(lines, ax=ax, label="crack opening (µm)")
ax.set(xlim=(-2, 42), ylim=(-2, 82), aspect="equal", xlabel="x (mm)", ylabel="z (mm)")
ax.set_title(f"struts open > 5 µm: {int(open_.sum())} of {len(w)}")
print(f"largest opening {w.max() * 1e3:.1f} µm; {int(open_.sum())} struts open by more than 5 µm")

# %%
# One band of open struts crosses the prism: the macro-crack. Its position depends on the
# particles, so another seed puts it elsewhere.
plt.show()
