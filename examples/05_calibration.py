"""
# Calibrating one parameter to one target, and reading the report

The paper's conclusion is that a meso-scale model should be calibrated "through an inverse
analysis of the structural simulation": fit the strut parameters so that the lattice, not a
single strut, reproduces what was measured. `cslbench calibrate` does this. It runs the
lattice, measures the targets, and steps the free parameters with the targets' derivatives.

Here is the smallest such fit: the strut tensile strength σ_t, fitted so that a small prism
pulled apart at 1/s with inertia reaches a tensile strength of 7.5 MPa. The prism is a tenth of
the paper's volume (particles_scale 0.1: 208 particles, 432 surface nodes), so each evaluation is a run of a few
seconds. A real calibration targets quasi-static strengths with the inertia-free integrator at
a larger scale, the same way, and takes minutes an evaluation (docs/calibration.md).
"""

import shutil
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import pandas as pd

from cslbench.calibration import calibrate

# %%
# ## 1. The target
#
# A targets file holds one `[[target]]` table per measured quantity: what is measured, under
# which run, its value and the relative tolerance within which it counts as met.

work = Path(tempfile.mkdtemp())  # removed at the end
targets = work / "targets.toml"
_ = targets.write_text(
    """
[[target]]
name = "f_t at 1/s"
quantity = "strength"        # peak |σ_A| of a prism, MPa
mode = "tension"
rate_per_s = 1.0
integrator = "explicit"      # with inertia; the quasi-static default is "quasistatic"
value = 7.5
tolerance = 0.03
"""
)

# %%
# ## 2. The fit
#
# `--free csl.sigma_t` frees one parameter of the paper's set. The fit works in its logarithm,
# so it stays positive, and stops when every target is met. The command line is
#
# ```
# cslbench calibrate --targets targets.toml --free csl.sigma_t --particles-scale 0.1 --seed 0 --out DIR
# ```
#
# and the Python call below is the same.

out = work / "fit"
res = calibrate(targets=targets, free="csl.sigma_t", particles_scale=0.1, seed=0, out=out)
print("stop:", res["reason"])
print(f"fitted: csl.sigma_t = {res['parameters'].csl.sigma_t:.4f} MPa (the printed set: 6 MPa)")
print("files:", sorted(p.name for p in out.iterdir() if p.is_file()))

# %%
# ## 3. Reading the report
#
# `report.md` opens with the stop and the targets: the value before and after, and whether each
# is met. Its next tables give the parameters and their bounds, and the sensitivities
# ∂target/∂log p. It also says how each derivative was taken, by forward-mode JAX through the
# run or by a secant, and why. The last table compares the change of each step that the
# derivatives predicted with the change measured. A ratio near 1 means the derivatives
# describe the response, and the fit can trust its steps.

report = (out / "report.md").read_text()
print(report.split("## Files")[0])

# %%
# `history.csv` has one row per evaluation (a point's values, or its derivatives). Here is the target and the parameter along the
# fit: σ_t falls, and the prism's strength follows it almost in proportion. The sensitivity in
# the report (in brackets, ∂log f/∂log σ_t, 0.9 to 1) says so.

h = pd.read_csv(out / "history.csv")
h = h[h["kind"] == "values"].reset_index(drop=True)  # "jacobian" rows: the same point, its derivative
value = "f_t at 1/s"
fig, ax = plt.subplots(figsize=(6, 4), constrained_layout=True)
ax.plot(h["csl.sigma_t"], h[value], "o-")
for k, row in h.iterrows():
    ax.annotate(str(k + 1), (row["csl.sigma_t"], row[value]), textcoords="offset points", xytext=(4, 4), fontsize=8)
ax.axhspan(7.5 * 0.97, 7.5 * 1.03, color="tab:green", alpha=0.2, label="target ± tolerance")
ax.set(xlabel="csl.sigma_t (MPa)", ylabel="prism tensile strength at 1/s (MPa)", title="the evaluations, in order")
ax.grid(alpha=0.3)
ax.legend()

# %%
# The fitted set is a complete parameter file, `params.toml`, whose header records the fit.
# Any command takes it: `cslbench lattice run --params DIR/params.toml ...`. Judge it on what it
# was not fitted to, such as another rate or the compressive strength. A fit to one seed's
# lattice is also a fit to that sample, so rerun it on another seed before trusting it.
print((out / "params.toml").read_text().split("[csl]")[0])
shutil.rmtree(work)
plt.show()
