"""The creep and compare commands, the creep benchmark contract, and the examples."""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from cslbench.cli import main

ROOT = Path(__file__).resolve().parents[2]


def test_creep_command_contract(tmp_path):
    out = tmp_path / "creep"
    assert (
        main(
            [
                "creep",
                "--law",
                "ms",
                "--solver",
                "exponential",
                "--age-days",
                "28",
                "--stress-MPa",
                "2",
                "--duration-days",
                "1000",
                "--l-a",
                "6",
                "--l-c",
                "4",
                "--per-decade",
                "8",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    df = pd.read_csv(out / "results.csv")
    assert {"time_after_loading_d", "strain_N", "compliance_per_MPa"} <= set(df.columns)
    assert df["time_after_loading_d"].iloc[0] == pytest.approx(1e-6)
    assert df["time_after_loading_d"].iloc[-1] == pytest.approx(1e3)
    assert np.all(np.diff(np.log10(df["time_after_loading_d"])) > 0)
    np.testing.assert_allclose(df["compliance_per_MPa"], df["b3_compliance_per_MPa"], rtol=1e-2)
    assert (out / "compliance.png").stat().st_size > 0
    assert json.loads((out / "meta.json").read_text())["creep"]["age_at_loading_days"] == 28.0


def test_creep_command_errors(tmp_path, capsys):
    assert main(["creep", "--age-days", "0", "--out", str(tmp_path / "x")]) == 2
    assert "age" in capsys.readouterr().err
    assert main(["creep", "--l-c", "-1", "--out", str(tmp_path / "x")]) == 2


def test_compare_command_contract(tmp_path):
    out = tmp_path / "cmp"
    assert (
        main(
            [
                "compare",
                "--laws",
                "csl-rate,maxwell,ms",
                "--direction",
                "tension",
                "--rate",
                "1e-3",
                "--max-strain",
                "4e-4",
                "--strain-step",
                "4e-6",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    df = pd.read_csv(out / "results.csv")
    assert set(df["law"]) == {"csl-rate", "maxwell", "ms"}
    assert {"time_s", "strain_N", "stress_N_MPa", "stress_M_MPa"} <= set(df.columns)
    peaks = df.groupby("law")["stress_N_MPa"].max()
    # every law carries the rate-dependent cohesion: peaks above the static σ_t = 6 MPa
    assert peaks["ms"] > 6.0 and peaks["maxwell"] > 6.0
    assert (out / "comparison.png").stat().st_size > 0
    assert main(["compare", "--laws", "csl,bogus", "--out", str(out)]) == 2


@pytest.mark.slow
def test_creep_benchmark_json_contract(tmp_path):
    import creep_laws

    recs = creep_laws.main(["--sizes", "50", "--per-decade", "3", "--json", str(tmp_path / "c.json")])
    data = json.loads((tmp_path / "c.json").read_text())
    assert {(r["law"], r["solver"]) for r in data} == {("maxwell", "exact"), ("ms", "exponential"), ("ms", "diffrax")}
    assert all({"law", "solver", "struts", "strut_steps_per_s"} <= set(r) for r in data) and len(recs) == len(data)
    hist = {r["solver"]: r["final_compliance_per_MPa"] for r in data if r.get("history")}
    assert hist["exponential"] == pytest.approx(hist["diffrax"], rel=1e-3)


TUTORIALS = sorted(p.name for p in (ROOT / "examples").glob("[0-9][0-9]_*.py"))
"""The gallery's tutorials.  The docs build runs every one of them (mkdocs-gallery, with
``abort_on_example_error``), so here they run only with ``-m slow``, as a user runs a script."""


def test_every_tutorial_is_in_the_gallery():
    assert len(TUTORIALS) >= 6 and not [p.name for p in (ROOT / "examples").glob("*.py") if p.name not in TUTORIALS]


@pytest.mark.slow
@pytest.mark.parametrize("script", TUTORIALS)
def test_tutorials_run_as_scripts(tmp_path, script):
    proc = subprocess.run(
        [sys.executable, str(ROOT / "examples" / script)],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=600,
        env={**os.environ, "MPLBACKEND": "Agg"},
    )
    assert proc.returncode == 0, proc.stderr[-2000:]


@pytest.mark.slow
def test_prism_fracture_script_runs(tmp_path):
    """The script beside docs/results/fracture.csv, in its quick form."""
    proc = subprocess.run(
        [sys.executable, str(ROOT / "docs" / "results" / "prism_fracture.py"), "--out", str(tmp_path / "f")],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert (tmp_path / "f" / "fracture.csv").exists()
