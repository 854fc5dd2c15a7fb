"""
# A lattice from a mix design

A CSL specimen is built from the concrete's mix design:

1. the mix gives how many coarse particles of each sieve size fill the specimen;
2. they are placed at random, largest first, without overlap;
3. surface nodes are added on the faces;
4. a Delaunay triangulation of all of them gives the struts;
5. a tessellation of the tetrahedra gives each strut its area and each particle its mass.

This tutorial builds a 40 × 40 × 80 mm prism of the Dilger mix (the paper's concrete) and
draws each step. It takes a few seconds. Lengths are in mm.
"""

import matplotlib.pyplot as plt
import numpy as np

from cslbench.lattice import MixDesign, Shape, build_lattice

mix = MixDesign.from_toml()  # cslbench/data/dilger_mix.toml, the paper's Table 1
shape = Shape((40.0, 40.0, 80.0))

# %%
# ## 1. The sieve curve and the particle counts
#
# Only the coarse aggregate is simulated: the sizes of the paper's Table 1, 51 % of the
# aggregate mass. The count of each size is n_i = j_i M_a/(ρ_a π D_i³/6), with M_a the
# aggregate mass in the specimen's volume (docs/equations.md, Geometry).

counts = mix.particle_counts(shape.volume)
sizes = np.asarray(mix.sieve_mm)
passing = 1.0 - np.cumsum(mix.mass_fraction)  # mass share of the aggregate finer than each size
fig, (ax, ax2) = plt.subplots(1, 2, figsize=(10, 3.8), constrained_layout=True)
ax.semilogx(sizes, 100 * passing, "o-")
ax.set(xlabel="sieve size D (mm)", ylabel="passing (% of the aggregate mass)", title="Dilger mix: coarse fractions")
ax.grid(alpha=0.3, which="both")
ax2.bar([f"{d:g}" for d in counts], list(counts.values()))
ax2.set(xlabel="particle diameter (mm)", ylabel="particles", title=f"counts for {shape.volume / 1e3:.0f} cm³")
print("particles per size (mm: count):", counts)
print(f"aggregate volume fraction of the simulated sizes: {mix.aggregate_volume_fraction:.3f}")

# %%
# ## 2. The particles and the struts
#
# `build_lattice` does all five steps. Its statistics say what came out.

data = build_lattice(shape, mix, seed=0)
stats = data.statistics()
for key in ("particles", "surface_nodes", "struts", "struts_by_kind", "aggregate_volume_fraction"):
    print(f"{key:>26}: {stats[key]}")

# %%
# A slice 6 mm thick through the middle of the prism: each particle as the circle where the
# slice cuts it, and the struts between particles that both lie in the slice.

y0, half = 20.0, 3.0
x, d = data.positions, data.diameters
agg = np.arange(data.n_particles) < data.n_aggregate
in_slice = np.abs(x[:, 1] - y0) <= half
fig, ax = plt.subplots(figsize=(4.2, 7), constrained_layout=True)
for i in np.flatnonzero(in_slice & agg):
    r = np.sqrt(max((d[i] / 2) ** 2 - (x[i, 1] - y0) ** 2, 0.0))  # radius of the cut
    ax.add_patch(plt.Circle((x[i, 0], x[i, 2]), r, color="tab:brown", alpha=0.5))
both = in_slice[data.ends].all(axis=1)
for a, b in data.ends[both]:
    ax.plot(x[[a, b], 0], x[[a, b], 2], "-", color="k", lw=0.4)
surf = in_slice & ~agg
ax.plot(x[surf, 0], x[surf, 2], "s", ms=2, color="tab:blue", label="surface nodes")
ax.set(xlim=(-2, 42), ylim=(-2, 82), aspect="equal", xlabel="x (mm)", ylabel="z (mm)", title="slice |y − 20| ≤ 3 mm")
ax.legend(loc="upper right", fontsize=8)

# %%
# Surface nodes (blue) sit on the faces with a fictitious diameter of 1.1 × the smallest
# particle. Struts to them carry the loads of the platens.

# %%
# ## 3. Strut lengths and areas, and what they add up to
#
# The tessellation cuts each tetrahedron into 24 pieces. Strut ij owns the double pyramid over
# its facets, so its area A is the facet area projected normal to it, and Σ A l/3 is the
# specimen's volume. Each particle's cell gives its mass.

fig, (ax, ax2) = plt.subplots(1, 2, figsize=(10, 3.8), constrained_layout=True)
ax.hist(data.length, bins=40)
ax.set(xlabel="strut length l (mm)", ylabel="struts", title="lengths")
ax2.hist(data.area, bins=40)
ax2.set(xlabel="strut area A (mm²)", ylabel="struts", title="tessellated areas")
print(f"Σ A l / 3 = {np.sum(data.area * data.length) / 3:.4f} mm³; the box: {shape.volume:.4f} mm³")
print(f"Σ m = {data.mass.sum():.4e} t; ρ V = {mix.density_t_mm3 * shape.volume:.4e} t")

# %%
# Both sums close to round-off. That is the check that the tessellation tiles the specimen.
# `cslbench lattice build --out DIR` writes the same lattice as `lattice.vtu` for ParaView,
# and `cslbench lattice export --format workbench` writes it as Chrono Workbench files
# (docs/lattices.md).
plt.show()
