"""Creep of a single strut: stress held from a given age, compliance against B3."""

from __future__ import annotations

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


def held_stress_refusal(test) -> str | None:
    """Why the strut of the creep test ``test`` (``spec.CreepTest``) cannot hold its
    ``stress_MPa`` (at or beyond its compressive strength σ_c, or its tensile strength σ_t), or
    None where it can.  ``run_creep_test`` refuses such a test; a calibration asks before its
    first run."""
    ps, stress_MPa = test.parameters, test.stress_MPa
    if stress_MPa < 0 and -stress_MPa >= ps.csl.sigma_c:
        # under compression the boundary hardens (K_c > 0), so the run would go on, to tens of per cent
        # of strain, instead of failing as a tensile over-strength load does
        return (
            f"stress_MPa = {stress_MPa:g} MPa is beyond the strut's compressive "
            f"strength sigma_c = {ps.csl.sigma_c:g} MPa: a creep test holds a stress below it"
        )
    if stress_MPa >= ps.csl.sigma_t:
        # the loading ramp's rate raises the strength (Eq 10) and may carry the stress, but held
        # the strain rate falls, the rate factor with it to 1, and the strut fails in the hold
        return (
            f"stress_MPa = {stress_MPa:g} MPa is beyond the strut's tensile strength sigma_t = "
            f"{ps.csl.sigma_t:g} MPa, to which its strength falls once the stress is held: a creep "
            "test holds a stress below it"
        )
    return None


def run_creep_test(test) -> Result:
    """The creep test ``test`` (``spec.CreepTest``) run; its result carries the test (its
    ``save`` writes ``spec.toml``)."""
    ps = test.parameters
    refusal = held_stress_refusal(test)
    if refusal is not None:
        raise PhysicsRefused(refusal)
    pr = protocols.creep(test.stress_MPa, test.duration_days * DAY, per_decade=test.per_decade)
    material = registry.build_law(test.law, ps, pr, solver=test.solver)
    strut = SingleStrut(test.l_a + test.l_c, test.l_a, test.l_a)
    res = run(strut, material, StrutControl(refine=test.refine), pr, law_name=test.law)
    d = res.data.iloc[2:].reset_index(drop=True)  # drop the virgin row and the loading ramp
    t = d["time_s"].to_numpy() / DAY
    d.insert(0, "time_after_loading_d", d["time_s"] / DAY)
    d["compliance_per_MPa"] = d["strain_N"] / test.stress_MPa
    d["b3_compliance_per_MPa"] = materials.strut_creep_compliance(t, ps.ms, ps.csl.E_a, test.l_a, test.l_c)
    res.meta["creep"] = {
        "stress_MPa": test.stress_MPa,
        "age_at_loading_days": test.age_days,
        "l_a_mm": test.l_a,
        "l_c_mm": test.l_c,
        "solver": test.solver if test.law == "ms" else None,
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
