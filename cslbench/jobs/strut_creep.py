"""Creep of a single strut: stress held from a given age, compliance against B3."""

from __future__ import annotations

import numpy as np

import materials
from integrators import StrutControl

from .. import protocols, registry
from ..driver import run
from ..errors import PhysicsRefused
from ..io.results import Result
from ..specimens import SingleStrut

DAY = protocols.SECONDS_PER_DAY


def creep_test(law="ms", **options) -> Result:
    """Hold ``stress_MPa`` (normal) on a strut with aggregate length ``l_a`` and mortar
    length ``l_c`` (mm; l = l_a + l_c, equal particles d = l_a) from age ``age_days``
    for ``duration_days`` (the options of ``spec.CreepTest``: also ``solver``, ``per_decade``,
    ``params``, ``refine``).  The result's table adds ``time_after_loading_d``,
    ``compliance_per_MPa`` = strain_N/stress and the strut-level B3 curve
    ``b3_compliance_per_MPa`` (docs/equations.md §5); ``refine`` K: K substeps per time step
    (``StrutControl.refine``)."""
    from ..spec.creep import CreepTest

    return run_creep_test(CreepTest.create(law=law, **options))


def run_creep_test(test) -> Result:
    """The creep test ``test`` (``spec.CreepTest``) run; its result carries the test (its
    ``save`` writes ``spec.toml``)."""
    law, stress_MPa, age_days, l_a, l_c = test.law, test.stress_MPa, test.age_days, test.l_a, test.l_c
    solver, per_decade, duration_days = test.solver, test.per_decade, test.duration_days
    ps = test.parameters
    if stress_MPa < 0 and -stress_MPa >= ps.csl.sigma_c:
        # under compression the boundary hardens (K_c > 0), so the run would go on, to tens of per cent
        # of strain, instead of failing as a tensile over-strength load does
        raise PhysicsRefused(
            f"stress_MPa = {stress_MPa:g} MPa is beyond the strut's compressive "
            f"strength sigma_c = {ps.csl.sigma_c:g} MPa: a creep test holds a stress below it"
        )
    pr = protocols.creep(stress_MPa, duration_days * DAY, per_decade=per_decade)
    material = registry.build_law(law, ps, pr, solver=solver)
    strut = SingleStrut(l_a + l_c, l_a, l_a)
    if stress_MPa > 0:
        # an upper bound of the strut's tensile strength: σ_t raised by the rate factor at the
        # loading ramp's rate (Eq 10); above it the ramp itself breaks the strut
        E0 = float(np.asarray(material.elastic_stiffness(strut.struts))[0, 0])
        ramp_rate = stress_MPa / E0 / float(pr.time[1] - pr.time[0])
        ceiling = ps.csl.sigma_t * float(materials.strength.rate_factor(ramp_rate, l_a + l_c, ps.csl.c0, ps.csl.c1))
        if stress_MPa >= ceiling:
            raise PhysicsRefused(
                f"stress_MPa = {stress_MPa:g} MPa is beyond the strut's tensile strength "
                f"sigma_t = {ps.csl.sigma_t:g} MPa, {ceiling:.3g} MPa even at the loading ramp's rate "
                f"({ramp_rate:.3g} 1/s): a creep test holds a stress below it"
            )
    res = run(strut, material, StrutControl(refine=test.refine), pr, law_name=law)
    d = res.data.iloc[2:].reset_index(drop=True)  # drop the virgin row and the loading ramp
    t = d["time_s"].to_numpy() / DAY
    d.insert(0, "time_after_loading_d", d["time_s"] / DAY)
    d["compliance_per_MPa"] = d["strain_N"] / stress_MPa
    d["b3_compliance_per_MPa"] = materials.strut_creep_compliance(t, ps.ms, ps.csl.E_a, l_a, l_c)
    res.meta["creep"] = {
        "stress_MPa": stress_MPa,
        "age_at_loading_days": age_days,
        "l_a_mm": l_a,
        "l_c_mm": l_c,
        "solver": solver if law == "ms" else None,
    }
    return Result(d, res.meta, spec=test)


def compliance_figure(results, path=None):
    """Compliance against log time after loading, with the B3 curve of the first result."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.2), constrained_layout=True)
    ref = results[0].data
    ax.semilogx(
        ref["time_after_loading_d"],
        ref["b3_compliance_per_MPa"] * 1e6,
        color="0.2",
        lw=3,
        alpha=0.35,
        label="B3 (strut level, docs/equations.md, Microprestress–Solidification creep)",
    )
    for r in results:
        # a strut's creep run keeps its age under "creep", a lattice creep run at the top
        age = r.meta.get("creep", {}).get("age_at_loading_days", r.meta.get("age_at_loading_days"))
        ax.semilogx(
            r.data["time_after_loading_d"],
            r.data["compliance_per_MPa"] * 1e6,
            label=f"{r.meta['law']['name']} (t0 = {age:g} d)",
        )
    ax.set_xlabel("time after loading (days)")
    ax.set_ylabel("compliance ε_N/σ_N (10⁻⁶/MPa)")
    ax.set_title("strut creep under constant normal stress")
    ax.grid(alpha=0.3, which="both")
    ax.legend()
    if path is not None:
        fig.savefig(path, dpi=120)
        plt.close(fig)
    return fig
