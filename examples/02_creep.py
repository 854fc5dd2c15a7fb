"""
# Creep: the MS law, its Maxwell simplification, and the B3 curve

The cement paste creeps. The paper models this with the Microprestress–Solidification (MS)
theory (Eqs 11–20): an aging Kelvin chain plus a flow term. For a fast event it also offers a
simpler law, a single Maxwell element fitted to MS at the loading's own duration (Eq 21).

This tutorial shows, for one strut:

1. the MS law's compliance under a held stress against the strut-level B3 formula it
   approximates, loaded at 7, 28 and 365 days;
2. why the Maxwell law needs the loading duration: its viscosity changes by three orders of
   magnitude between a 180 s and a 0.03 s test, and with it the stress–strain curve;
3. relaxation under a held strain, where the two laws part.
"""

import matplotlib.pyplot as plt
import numpy as np

import cslbench
import materials
from cslbench import protocols
from cslbench.jobs.strut_creep import compliance_figure, creep_test
from integrators import StrutControl

DAY = 86400.0
ps = materials.load_parameters()
strut = cslbench.SingleStrut()  # l_a = 6 mm of aggregate, l_c = 4 mm of mortar

# %%
# ## 1. Compliance under a held stress
#
# `creep_test` holds 2 MPa on the strut from the age t0 for 10⁴ days and records the
# compliance J(t) = ε(t)/σ. The grey lines are the strut-level B3 compliance: the mortar's B3
# function in series with the elastic aggregate. The MS law is integrated exactly over each
# step, and should lie on B3: so closely that its lines hide the grey ones.

results = []
for t0 in (7.0, 28.0, 365.0):
    r = creep_test("ms", stress_MPa=2.0, age_days=t0, duration_days=1e4)
    err = np.max(np.abs(r.data["compliance_per_MPa"] / r.data["b3_compliance_per_MPa"] - 1))
    print(
        f"t0 = {t0:5g} d: J(1e4 d) = {r.data['compliance_per_MPa'].iloc[-1]:.4e} /MPa, "
        f"largest deviation from B3: {100 * err:.3f} %"
    )
    results.append(r)
fig = compliance_figure(results)

# %%
# Older concrete creeps less: the curves loaded later lie lower. That is the aging that the
# solidification part of the theory describes.

# %%
# ## 2. Why the Maxwell law needs the loading duration
#
# A single Maxwell element has a modulus E*_c and a viscosity η*_c. The paper takes them
# tangent to the MS compliance at half the loading duration: E*_c = 1/(J − t J̇), η*_c = 1/J̇.
# A test that lasts 180 s and one that lasts 0.03 s see very different constants. Here are
# Dilger's three loading durations, each as constant-rate compression of one strut, Maxwell
# (dashed) against the full MS law (solid).

fig, (ax, ax2) = plt.subplots(1, 2, figsize=(11, 4), constrained_layout=True)
for t_load in (180.0, 1.8, 0.03):
    pr = protocols.constant_rate("compression", t_load, 1.2e-3, alpha=ps.csl.alpha, strain_step=1e-5)
    ms = cslbench.run(
        strut, materials.MS.from_parameters(ps, (t_load / 200, t_load)), StrutControl(), pr, progress=False
    )
    mx = cslbench.run(strut, materials.Maxwell.from_ms(ps, t_load), StrutControl(), pr, progress=False)
    ms, mx = ms.data, mx.data
    rel = np.abs(mx["effective_stress_MPa"] - ms["effective_stress_MPa"])[1:] / ms["effective_stress_MPa"][1:]
    e_star, eta = materials.maxwell_equivalent(t_load, ps.ms)
    print(
        f"t_load = {t_load:6g} s: E*_c = {e_star:6.0f} MPa, η*_c = {eta:.3e} MPa·s; largest difference {100 * rel.max():.2f} %"
    )
    (line,) = ax.plot(ms["effective_strain"] * 1e3, ms["effective_stress_MPa"], label=f"MS, {t_load:g} s")
    ax.plot(
        mx["effective_strain"] * 1e3,
        mx["effective_stress_MPa"],
        "--",
        color=line.get_color(),
        label=f"Maxwell, {t_load:g} s",
    )
    ax2.semilogy(ms["effective_strain"][1:] * 1e3, 100 * rel, color=line.get_color(), label=f"{t_load:g} s")
ax.set(xlabel="effective strain (‰)", ylabel="effective stress (MPa)", title="constant-rate compression, one strut")
ax2.set(xlabel="effective strain (‰)", ylabel="|Maxwell − MS| / MS (%)", title="how far the simplification is")
for a in (ax, ax2):
    a.grid(alpha=0.3, which="both")
    a.legend(fontsize=8)

# %%
# From the 180 s test to the 0.03 s one, the viscosity η*_c falls by a factor of 3000 and the
# modulus E*_c rises by 8 %. Each Maxwell element stays within a few per cent of MS over its own test.
# The 180 s test is softer because the paste creeps during it. A Maxwell law built for one
# duration and used at another would be wrong by the gap between these curves. So the bench
# builds it from each run's loading duration (`registry.build_law(..., protocol)`).

# %%
# ## 3. Relaxation under a held strain
#
# Hold ε_N = 2·10⁻⁵ for 1000 days. MS relaxes slowly, in log-time. The Maxwell element, tuned for
# a 180 s test, relaxes as a single exponential of time constant τ = η/E. It is right near its
# own time scale and wrong over years.

pr = protocols.relaxation(2e-5, 1e3 * DAY, per_decade=10)
ms = cslbench.run(
    strut,
    materials.MS.from_parameters(ps, (protocols.DEFAULT_CREEP_START_S, 1e3 * DAY)),
    StrutControl(),
    pr,
    progress=False,
).data.iloc[1:]
mx_law = materials.Maxwell.from_ms(ps, 180.0)
mx = cslbench.run(strut, mx_law, StrutControl(), pr, progress=False).data.iloc[1:]
tau = float(mx_law.modulus_and_time(strut.struts)[1][0])
fig, ax = plt.subplots(figsize=(6.4, 4.2), constrained_layout=True)
ax.semilogx(ms["time_s"] / DAY, ms["stress_N_MPa"], label="MS (t0 = 28 d)")
ax.semilogx(mx["time_s"] / DAY, mx["stress_N_MPa"], "--", label=f"Maxwell (180 s), τ = {tau / DAY:.3g} d")
ax.set(xlabel="time after loading (days)", ylabel="σ_N (MPa) at ε_N = 2e-5", title="relaxation of one strut")
ax.grid(alpha=0.3, which="both")
ax.legend()
print(
    f"MS: {ms['stress_N_MPa'].iloc[0]:.3f} → {ms['stress_N_MPa'].iloc[-1]:.3f} MPa over 1000 days; Maxwell τ = {tau:.4g} s"
)
plt.show()
