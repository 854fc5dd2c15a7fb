"""The studies at the paper's size (slow: ``pytest -m slow``; an hour or more on 2 cores).

Set ``CSLBENCH_STUDY_DIR`` to a folder to keep (and reuse) the runs' caches there, e.g. the
folders the README's study commands wrote; the assertions are the physical ones of the
small versions."""

import os

import numpy as np
import pandas as pd
import pytest

from cslbench.studies import creep_study, dif_study, notched_study
from cslbench.studies.creep import DAY, FIRST_HELD_S

pytestmark = pytest.mark.slow


@pytest.fixture
def study_dir(tmp_path):
    root = os.environ.get("CSLBENCH_STUDY_DIR")
    return (lambda name: os.path.join(root, name)) if root else (lambda name: tmp_path / name)


@pytest.mark.parametrize("mode", ["compression", "tension"])
def test_dif_paper(study_dir, mode):
    res = dif_study(mode=mode, n_rates=5, seeds=2, size="paper", out=study_dir(f"dif_{mode}"))
    # known limit: at 1e-9/s the Maxwell modulus is so low that seed 0's longest surface strut
    # exceeds l_s and the law refuses it (README); nothing else may fail
    assert all("l_s" in rec["error"] for rec in res["failed"]) and len(res["failed"]) <= 1
    t = res["table"].groupby("rate_per_s")[["dif_inertia", "dif_no_inertia"]].mean().reset_index()
    assert t["dif_no_inertia"].iloc[0] == pytest.approx(1.0, abs=0.05)
    assert np.all(t["dif_inertia"] >= 0.97)  # 1 or above, or a few per cent below the inertia-free peak (README)
    assert t["dif_inertia"].iloc[-1] > 1.2 and t["dif_no_inertia"].iloc[-1] > 1.05
    assert t["dif_inertia"].iloc[-1] >= t["dif_no_inertia"].iloc[-1]
    assert np.all(np.diff(t["dif_no_inertia"]) > -0.02)  # the rate effect grows with the rate


def test_notched_paper(study_dir):
    res = notched_study(size="paper", out=study_dir("notched"))
    t = res["table"].set_index("case")
    assert t["failed"].fillna("").eq("").all()
    assert t.loc["fast", "peak_load_N"] > t.loc["slow", "peak_load_N"]
    assert t.loc["fast", "fracture_energy_N_per_m"] > t.loc["slow", "fracture_energy_N_per_m"]
    up = t.loc["jump_up"]
    assert up["max_load_after_jump_N"] > up["load_at_jump_N"]


def test_creep_paper(study_dir):
    res = creep_study(size="paper", out=study_dir("creep"))
    t = res["table"]
    held = t["time_after_loading_d"] >= FIRST_HELD_S / DAY * (1 - 1e-9)
    assert np.abs(t["creep_coefficient_uniform"] - t["b3_creep_coefficient"])[held].max() < 2e-3
    assert np.all(np.diff(t.loc[held, "compliance_per_MPa"]) > 0)
    np.testing.assert_allclose(t.loc[held, "stress_MPa"], res["stress_MPa"], rtol=2e-5)
    assert pd.notna(res["strength_MPa"]) and res["strength_MPa"] > 10
