"""
# One strut: strength, softening and its energy, the rate effect

A CSL lattice is made of struts, each joining two aggregate particles. Everything the
lattice does starts with one strut, so this tutorial loads one strut in four ways:

1. along several directions, to trace its elastic domain;
2. in tension to complete separation, to check the energy it dissipates;
3. at different rates, to see the rate-dependent cohesion;
4. with three laws side by side, under a cyclic tension-shear history.

Units are N, mm, s and MPa throughout. The strut is 10 mm long between two 6 mm particles
(`cslbench.SingleStrut()`), and the parameters are the paper's printed set.
"""

import matplotlib.pyplot as plt
import numpy as np

import cslbench
import materials
from cslbench import protocols
from cslbench.jobs.compare import Case, run_cases
from integrators import StrutControl
from materials.strength import rate_factor, strength_limit

ps = materials.load_parameters()  # the paper's set, docs/parameters.md
csl = ps.csl
strut = cslbench.SingleStrut()
law = materials.CSL(csl)


def run(law, protocol):
    return cslbench.run(strut, law, StrutControl(), protocol, progress=False).data


# %%
# ## 1. The elastic domain
#
# A strut carries a normal stress σ_N and a shear stress σ_T. Its strength depends on the
# mix of the two: the coupling angle ω, with tan ω = ε_N/(√α ε_T), runs from −90° (pure
# compression) through 0° (pure shear) to 90° (pure tension). `strength_limit(ω)` is σ0(ω),
# the effective stress at which the strut starts to crack (Eqs 5–6, docs/equations.md).
# Loading the strut along a fixed ω until it fails should reach that limit, as the dots show.

omega = np.linspace(-np.pi / 2, np.pi / 2, 400)
sigma0 = np.asarray(strength_limit(omega, csl))
finite = np.isfinite(sigma0)
fig, ax = plt.subplots(figsize=(6, 4.5), constrained_layout=True)
# effective stress σ = √(σ_N² + σ_T²/α): σ_N = σ sin ω, σ_T = √α σ cos ω
ax.plot(
    np.sqrt(csl.alpha) * sigma0[finite] * np.cos(omega[finite]),
    sigma0[finite] * np.sin(omega[finite]),
    "k-",
    label="σ0(ω): the strength limit",
)
for deg in (90, 60, 30, 0):
    pr = protocols.monotonic(np.radians(deg), 1e-5, max_strain=4e-3, alpha=csl.alpha, strain_step=4e-6)
    d = run(law, pr)
    k = int(np.argmax(d["effective_stress_MPa"]))
    ax.plot(d["stress_T_MPa"], d["stress_N_MPa"], lw=1, label=f"ω = {deg}°")
    ax.plot(d["stress_T_MPa"][k], d["stress_N_MPa"][k], "o", color=ax.lines[-1].get_color())
ax.set_xlabel("σ_T (MPa)")
ax.set_ylabel("σ_N (MPa)")
ax.set_title("stress paths to failure and the strength limit")
ax.set_xlim(0, None)
ax.set_ylim(-20, 10)
ax.grid(alpha=0.3)
ax.legend(fontsize=8)

print(f"σ_t = {csl.sigma_t:g} MPa, σ_s = {csl.sigma_s:g} MPa, α = {csl.alpha:g}")

# %%
# In tension the strut cracks at σ_N = σ_t; in pure shear at σ_T = σ_s. Under compression
# (σ_N < 0, below the axis) it needs far more shear: the limit opens out as friction does.

# %%
# ## 2. Softening in tension, and the energy it takes
#
# Past its peak the strut softens. The softening modulus is set from the strut length l and
# the fracture energy G_t, so that separating a strut completely dissipates G_t per unit
# area (N/mm), whatever its length. The work done per unit area is l ∫ σ_N dε_N, and at the
# end of the test nothing elastic is left, so it should equal G_t.

pr = protocols.monotonic("tension", 1e-5, max_strain=2e-2, alpha=csl.alpha, strain_step=2e-6)
d = run(law, pr)
length = float(strut.struts.l[0])
work = length * np.trapezoid(d["stress_N_MPa"], d["strain_N"])
print(f"peak σ_N = {d['stress_N_MPa'].max():.3f} MPa (σ_t = {csl.sigma_t:g} MPa)")
print(f"work per unit area l ∫σ dε = {work:.5f} N/mm; G_t = {csl.G_t:g} N/mm ({100 * (work / csl.G_t - 1):+.3f} %)")

fig, ax = plt.subplots(figsize=(6, 4), constrained_layout=True)
ax.plot(d["strain_N"] * 1e3, d["stress_N_MPa"])
ax.fill_between(d["strain_N"] * 1e3, d["stress_N_MPa"], alpha=0.2, label=f"l × area = {work * 1e3:.2f} N/m")
ax.set_xlabel("ε_N (‰)")
ax.set_ylabel("σ_N (MPa)")
ax.set_xlim(0, 3)
ax.set_title("one strut in tension: peak, then softening")
ax.grid(alpha=0.3)
ax.legend()

# %%
# The area under the curve, times the strut length, is G_t to a few parts in 10⁵. The rest is
# the strain step.

# %%
# ## 3. The rate effect
#
# The rate-dependent law (`RateCSL`, Eqs 7–10) scales the strength by a factor
# F = 1 + c1 asinh(l ε̇/c0) that grows with the strut's own strain rate. With the printed c0 the
# factor is already above 1 at 1e-5/s, so even the slow curve peaks above σ_t. A loading 1000
# times faster is stronger still. A sudden 1000× jump of the rate on the descending branch lifts
# the stress at once to the fast loading's branch, and a 1000× drop brings it down to the slow
# one: the strut-level root of the paper's rate-jump tests on the notched specimen, where the
# jump up turns the specimen's softening into a second rise.

rate_law = materials.RateCSL(csl)
for r in (1e-5, 1e-2):
    print(f"F at {r:g}/s on this strut: {float(rate_factor(r, length, csl.c0, csl.c1)):.3f}")
kw = dict(max_strain=1.5e-3, alpha=csl.alpha, strain_step=1e-6)
cases = {
    "1e-5/s": protocols.monotonic("tension", 1e-5, **kw),
    "1e-2/s": protocols.monotonic("tension", 1e-2, **kw),
    "1e-5 → 1e-2/s at 2e-4": protocols.rate_jump("tension", 1e-5, 1000.0, 2e-4, **kw),
    "1e-2 → 1e-5/s at 2e-4": protocols.rate_jump("tension", 1e-2, 1e-3, 2e-4, **kw),
}
fig, ax = plt.subplots(figsize=(6, 4), constrained_layout=True)
for label, pr in cases.items():
    d = run(rate_law, pr)
    jump = "→" in label
    ax.plot(d["strain_N"] * 1e3, d["stress_N_MPa"], "-" if jump else "--", lw=1.2 if jump else 2.2, label=label)
    print(f"{label:>24}: peak {d['stress_N_MPa'].max():.3f} MPa")
ax.set_xlabel("ε_N (‰)")
ax.set_ylabel("σ_N (MPa)")
ax.set_title("rate-dependent CSL strut in tension")
ax.grid(alpha=0.3)
ax.legend()

# %%
# ## 4. The laws side by side
#
# `cslbench.jobs.compare` runs the same history with several laws and sums up each. Here is
# a cyclic tension-shear history with three laws: CSL without rate effect, with it, and a
# weaker, more rate-sensitive variant made from the same file with two overrides.

variant = materials.load_parameters(**{"csl.sigma_t": 4.5, "csl.c1": 0.1})
pr = protocols.cyclic("tension-shear", 1e-3, [1e-4, 2e-4, 4e-4], unload_to=2e-5, alpha=csl.alpha)
cmp_cases = [
    Case("csl", materials.CSL(csl), "tension-shear", 1e-3, pr),
    Case("csl-rate", materials.RateCSL(csl), "tension-shear", 1e-3, pr),
    Case("csl-rate (variant)", materials.RateCSL(variant.csl), "tension-shear", 1e-3, pr),
]
curves, summary, _ = run_cases(cmp_cases, strut)
print(summary[["label", "peak_effective_stress_MPa", "work_density_MPa"]].to_string(index=False))
fig, ax = plt.subplots(figsize=(6, 4), constrained_layout=True)
for label, c in curves.groupby("label", sort=False):
    ax.plot(c["effective_strain"] * 1e3, c["effective_stress_MPa"], label=label)
ax.set_xlabel("effective strain (‰)")
ax.set_ylabel("effective stress (MPa)")
ax.set_title("cyclic tension-shear, three laws")
ax.grid(alpha=0.3)
ax.legend()

# %%
# Unloading follows the elastic slope back down. In this law the softening boundary is a
# function of the current effective strain (Eq 4 as docs/equations.md reads it), not of the
# largest strain reached. So a strut reloaded after unloading climbs the elastic slope until it
# meets the boundary at its current strain. In the third cycle that is where the first cycle
# unloaded: the reload runs up the first cycle's unloading line, and the strut softens along the
# branch from there a second time. The rate factor at 1e-3/s lifts the `csl-rate` curves above the
# rate-independent one. Copy this block, swap a law or an override, and you have a
# model-comparison script.
plt.show()
