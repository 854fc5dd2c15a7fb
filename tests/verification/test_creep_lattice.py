"""Lattice creep: load-controlled quasi-static equilibrium under the MS law, against the
strut-level B3 curve (exact for a lattice whose struts share one creep function)."""

import tomllib

import numpy as np
import pandas as pd
import pytest

import materials
from cslbench import registry
from cslbench.protocols.lattice import sustained
from cslbench.studies import creep_study
from cslbench.studies.creep import DAY, FIRST_HELD_S
from integrators import Newton
from integrators.errors import ConvergenceError


@pytest.fixture(scope="module")
def small_creep(tmp_path_factory):
    out = tmp_path_factory.mktemp("creep")
    # the strength only sets the load here: dynamic relaxation's is cheaper and close enough
    res = creep_study(
        size="small",
        stress_fraction=0.1,
        duration_days=10.0,
        per_decade=2,
        static="dynamic-relaxation",
        processes=False,
        out=out,
    )
    return out, res


def test_uniform_lattice_creeps_like_its_strut(small_creep):
    """Aging linear viscoelasticity with one creep function for every strut (all at the
    same l_a/l; shear compliances 1/α of the normal ones, as the elastic ones): the lattice's
    compliance is that function times the elastic lattice's, so its creep coefficient is
    the strut's B3 curve (docs/equations.md, Microprestress–Solidification creep), independent of the lattice's structure."""
    out, res = small_creep
    t = pd.read_csv(out / "creep.csv")
    held = t["time_after_loading_d"] >= FIRST_HELD_S / DAY * (1 - 1e-9)
    err = np.abs(t["creep_coefficient_uniform"] - t["b3_creep_coefficient"])[held]
    assert t.loc[held, "b3_creep_coefficient"].iloc[-1] > 0.1  # a creep large enough to test
    assert err.max() < 2e-3, err.max()


def test_creep_study_holds_the_load_and_creeps(small_creep):
    out, res = small_creep
    t = res["table"]
    assert res["strength_MPa"] > 10.0 and res["stress_MPa"] == pytest.approx(-0.1 * res["strength_MPa"])
    held = t["time_after_loading_d"] >= FIRST_HELD_S / DAY * (1 - 1e-9)
    np.testing.assert_allclose(t.loc[held, "stress_MPa"], res["stress_MPa"], rtol=2e-5)
    J = t.loc[held, "compliance_per_MPa"].to_numpy()
    assert np.all(J > 0) and np.all(np.diff(J) > 0)  # compliance grows under a held compressive stress
    # the heterogeneous lattice creeps, but its aggregate-rich struts carry more load as the rest creep
    phi = t["creep_coefficient"].iloc[-1]
    assert 0 < phi < t["creep_coefficient_uniform"].iloc[-1]
    report = (out / "report.md").read_text()
    assert "creep.png" in report and "B3" in report
    assert (out / "creep.png").stat().st_size > 0


def test_load_control_beyond_strength_is_a_clear_error(bar):
    data, spec = bar
    law = registry.laws.get("csl").build(materials.load_parameters())
    load = sustained(data, -500.0, 1e3, gauge=60.0, per_decade=1)
    with pytest.raises(ConvergenceError, match="load control: sigma_A_MPa"):
        Newton(max_cuts=0, max_iter=6, switch_after=6).integrate(spec, law, load, progress=False)


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"stress_MPa": 0.0}, "stress_MPa"),
        ({"ramp": 0.0}, "ramp"),
        ({"start": 2e3}, "start"),
        ({"per_decade": 0}, "per_decade"),
    ],
)
def test_sustained_rejects_bad_input(bar, kwargs, name):
    data = bar[0]
    args = {"stress_MPa": -1.0, "duration": 1e3, **kwargs}
    with pytest.raises(ValueError, match=name):
        sustained(data, args.pop("stress_MPa"), args.pop("duration"), gauge=60.0, **args)


def test_parameter_set_accepts_overrides():
    ps = materials.parameter_set({"ms.age_at_loading_days": 90.0})
    assert ps.ms.age_at_loading_days == 90.0
    assert materials.parameter_set(ps) is ps
    with pytest.raises(ValueError, match="ParameterSet"):
        materials.parameter_set(ps, alpha=0.3)
    with pytest.raises(ValueError, match="params"):
        materials.parameter_set(3.0)


def test_a_creep_run_of_the_creep_study_replays_from_its_spec(small_creep, tmp_path):
    """A creep run of the study, run again from the spec.toml of its cache entry by ``cslbench
    run``: the same rows, byte for byte (issue 29, one case of each study).  Its strength run is
    a ``lattice`` spec, whose replay ``tests/unit/test_spec.py`` checks; the two creep runs
    differ in ``uniform`` only (one field of one spec kind), so one of them is replayed."""
    from helpers import replays_byte_for_byte

    out, res = small_creep
    entries = sorted(p for p in (out / "cache").iterdir() if (p / "spec.toml").is_file())
    kinds = {e: tomllib.loads((e / "spec.toml").read_text())["test"]["kind"] for e in entries}
    assert sorted(kinds.values()) == ["lattice", "lattice-creep", "lattice-creep"]
    entry = next(e for e in entries if kinds[e] == "lattice-creep")
    assert replays_byte_for_byte(entry, tmp_path / "replay"), entry.name
