"""
# Writing your own law and plugging it in

A law is a small `equinox` module with three methods: its elastic stiffness, its initial
state, and `update`, which maps the strain of every strut to its stress and new state. Once
it exists, the bench runs it like the built-in laws, first from Python and then by name from
the command line and the studies, once a package registers it.

This tutorial writes a linear-softening strut law: elastic up to a peak stress, then a
straight line down to zero stress at a final strain (normal direction only). It is the law of
docs/extending.md.
"""

import os
import shutil
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

import cslbench
import materials
from cslbench import protocols, registry
from integrators import StrutControl

# %%
# ## 1. The law
#
# The source is kept in a string so that step 3 can install the same code as a package. Read it
# as an ordinary module. `update` must stay pure and traceable: `jnp` operations only, and no
# Python `if` on values, because JAX compiles it.

LAW_SOURCE = textwrap.dedent(
    '''
    from typing import ClassVar

    import jax.numpy as jnp

    import materials
    from materials.base import diagonal_stiffness, elastic_modulus


    class LinearSoftening(materials.AbstractMaterial):
        """Elastic up to sigma_peak, then linear softening to zero over eps_final (normal only)."""

        params: materials.CSLParameters  # alpha, E_a, E_c from [csl]
        sigma_peak: float  # MPa
        eps_final: float  # -

        parameter_section: ClassVar[str] = "linear_softening"

        @classmethod
        def build(cls, parameter_set, span=None, **options):
            table = parameter_set.section(cls.parameter_section)  # the raw [linear_softening] table
            for key in ("sigma_peak", "eps_final"):
                if not (isinstance(table.get(key), (int, float)) and table[key] > 0):
                    raise ValueError(f"[linear_softening] {key} = {table.get(key)!r} must be a number > 0")
            return cls(parameter_set.csl, float(table["sigma_peak"]), float(table["eps_final"]))

        @classmethod
        def parameter_names(cls):
            return ("csl.alpha", "csl.E_a", "csl.E_c", "linear_softening.sigma_peak", "linear_softening.eps_final")

        @property
        def alpha(self):
            return self.params.alpha

        def elastic_stiffness(self, struts):
            return diagonal_stiffness(elastic_modulus(struts, self.params.E_a, self.params.E_c), self.params.alpha)

        def init_state(self, struts):
            return jnp.zeros(struts.n)  # the largest normal strain reached

        def update(self, state, strain, t, dt, struts):
            k = self.elastic_stiffness(struts)
            reached = jnp.maximum(state, strain[:, 0])
            limit = jnp.clip(self.sigma_peak * (1 - reached / self.eps_final), 0.0, None)
            sigma_n = jnp.minimum(k[:, 0] * strain[:, 0], limit)
            return jnp.stack([sigma_n, k[:, 1] * strain[:, 1], k[:, 2] * strain[:, 2]], axis=1), reached
    '''
)
namespace = {}
exec(LAW_SOURCE, namespace)
LinearSoftening = namespace["LinearSoftening"]

# %%
# ## 2. Run it from Python, beside CSL
#
# Build it with the paper's `[csl]` parameters and a peak of 4 MPa, and load one strut in
# tension. The same protocol runs CSL. The linear law's work per unit area, l ∫σ dε, should be
# its triangle l σ_peak ε_final / 2, less the corner that the elastic branch cuts off: a check
# that the law does what it says.

ps = materials.load_parameters()
strut = cslbench.SingleStrut()
mine = LinearSoftening(ps.csl, 4.0, 2e-3)
pr = protocols.monotonic("tension", 1e-5, max_strain=3e-3, alpha=ps.csl.alpha, strain_step=2e-6)
fig, ax = plt.subplots(figsize=(6, 4), constrained_layout=True)
for label, law in (("linear softening (mine)", mine), ("csl", materials.CSL(ps.csl))):
    d = cslbench.run(strut, law, StrutControl(), pr, progress=False).data
    work = float(strut.struts.l[0]) * np.trapezoid(d["stress_N_MPa"], d["strain_N"])
    print(f"{label:>24}: peak {d['stress_N_MPa'].max():.3f} MPa, work {work * 1e3:.2f} N/m")
    ax.plot(d["strain_N"] * 1e3, d["stress_N_MPa"], label=label)
l = float(strut.struts.l[0])
print(f"the triangle l σ_peak ε_final / 2 = {l * 4.0 * 2e-3 / 2 * 1e3:.2f} N/m")
ax.set(xlabel="ε_N (‰)", ylabel="σ_N (MPa)", title="a strut in tension, two laws")
ax.grid(alpha=0.3)
ax.legend()

# %%
# The linear law peaks where its elastic line meets the softening line, just below 4 MPa, and
# falls to zero at 2·10⁻³, as written. Its work is the triangle's, less that corner. It is a
# law for monotonic loading only: unloaded from the softening branch, its stress stays constant
# until it meets the elastic line through the origin, then follows that line down.

# %%
# ## 3. Plug it in by name
#
# To use the law by name everywhere (`--law linear-softening` in every command and study), put
# it in a package and register it under the entry-point group `cslbench.laws` in that package's
# `pyproject.toml`:
#
# ```toml
# [project.entry-points."cslbench.laws"]
# linear-softening = "my_package.laws:LinearSoftening"
# ```
#
# `pip install -e .` of that package writes a `dist-info` folder with the entry point. The lines
# below write that folder by hand in a temporary directory and put it on the path, the same
# thing without pip. Then `cslbench laws` lists the law, and `cslbench compare` runs it beside
# CSL, with its own parameters given by `--set`.

site = Path(tempfile.mkdtemp())
(site / "my_package").mkdir()
(site / "my_package" / "__init__.py").write_text("")
(site / "my_package" / "laws.py").write_text(LAW_SOURCE)
dist = site / "my_package-0.1.dist-info"
dist.mkdir()
(dist / "METADATA").write_text("Metadata-Version: 2.1\nName: my-package\nVersion: 0.1\n")
(dist / "entry_points.txt").write_text("[cslbench.laws]\nlinear-softening = my_package.laws:LinearSoftening\n")
sys.path.insert(0, str(site))
registry.refresh()
print("registered laws:", registry.laws.names())

cmd = [sys.executable, "-m", "cslbench", "compare", "--laws", "linear-softening,csl", "--direction", "tension"]
cmd += ["--set", "linear_softening.sigma_peak=4", "--set", "linear_softening.eps_final=2e-3"]
cmd += ["--max-strain", "3e-3", "--out", str(site / "cmp")]
proc = subprocess.run(cmd, capture_output=True, text=True, env={**os.environ, "PYTHONPATH": str(site)})
print(proc.stdout.strip().splitlines()[-1] if proc.returncode == 0 else proc.stderr)
summary = pd.read_csv(site / "cmp" / "summary.csv")
print(summary[["label", "peak_effective_stress_MPa"]].to_string(index=False))

# %%
# The command line ran the plugin law by name, in a process of its own that found it through
# the entry point alone. The studies (`cslbench study dif --law linear-softening ...`) and
# `lattice run` take it the same way. Step 1 is all the code there is.
sys.path.remove(str(site))  # this tutorial's package off the path again, and its folder gone
registry.refresh()
shutil.rmtree(site)
plt.show()
