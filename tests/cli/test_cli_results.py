"""The command line, the main job, and saved results."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import cslbench
import materials
from cslbench import protocols
from cslbench.cli import main
from integrators import StrutControl

CONTRACT_COLUMNS = ["time_s", "strain_N", "strain_M", "strain_L", "stress_N_MPa", "stress_M_MPa", "stress_L_MPa"]


def test_strut_command_contract(tmp_path):
    out = tmp_path / "run"
    assert (
        main(
            [
                "strut",
                "--law",
                "csl-rate",
                "--direction",
                "tension",
                "--rate",
                "1e-3",
                "1e-1",
                "--max-strain",
                "1e-3",
                "--out",
                str(out),
                "--no-progress",
            ]
        )
        == 0
    )
    df = pd.read_csv(out / "results.csv")
    assert set(CONTRACT_COLUMNS) <= set(df.columns)
    assert sorted(df["rate_per_s"].unique()) == [1e-3, 1e-1]
    fast = df[df["rate_per_s"] == 1e-1]["stress_N_MPa"].max()
    slow = df[df["rate_per_s"] == 1e-3]["stress_N_MPa"].max()
    assert fast > slow > 6.0
    meta = json.loads((out / "meta.json").read_text())
    assert meta["law"] == "csl-rate" and meta["parameters"]["csl"]["sigma_t"] == 6.0
    assert meta["runs"][0]["protocol"]["kind"] == "monotonic"
    assert (out / "curves.png").stat().st_size > 0


def test_strut_command_degrees_history_and_errors(tmp_path, capsys):
    assert (
        main(
            [
                "strut",
                "--law",
                "elastic",
                "--direction",
                "30",
                "--rate",
                "1",
                "--max-strain",
                "1e-4",
                "--out",
                str(tmp_path / "a"),
                "--no-figure",
            ]
        )
        == 0
    )
    om = pd.read_csv(tmp_path / "a" / "results.csv")["omega_rad"].iloc[-1]
    assert om == pytest.approx(np.radians(30.0))
    h = tmp_path / "h.csv"
    h.write_text("time_s,strain_N,stress_M_MPa,strain_L\n0,0,0,0\n1,2e-5,1.0,0\n")
    assert main(["strut", "--law", "csl", "--history", str(h), "--out", str(tmp_path / "b"), "--no-figure"]) == 0
    df = pd.read_csv(tmp_path / "b" / "results.csv")
    assert df["stress_M_MPa"].iloc[-1] == pytest.approx(1.0, rel=1e-9)
    assert main(["strut", "--law", "csl", "--direction", "95", "--rate", "1", "--out", str(tmp_path / "c")]) == 2
    assert "[-90, 90]" in capsys.readouterr().err
    assert main(["strut", "--law", "csl", "--direction", "tension", "--rate", "-1", "--out", str(tmp_path / "c")]) == 2
    assert (
        main(
            [
                "strut",
                "--law",
                "csl",
                "--direction",
                "tension",
                "--rate",
                "1",
                "--strut-length",
                "4",
                "--out",
                str(tmp_path / "c"),
            ]
        )
        == 2
    )
    assert "overlap" in capsys.readouterr().err


def test_set_overrides_reach_the_law(tmp_path, capsys):
    """``--set``: σ_t = 4 MPa peaks at 4 MPa; a 40 mm strut (longer than l_s) is refused
    until ``csl.long_strut_margin`` is set, and then peaks at r σ_t, r = √(m l_s/l) with
    l_s = 2αE0 G_s/σ_s² (docs/equations.md, Rate-independent CSL)."""
    h = 1e-7  # strain step: the peak is caught to within E0 h below the strength
    base = [
        "strut",
        "--law",
        "csl",
        "--direction",
        "tension",
        "--rate",
        "1e-3",
        "--max-strain",
        "2e-4",
        "--strain-step",
        str(h),
        "--no-figure",
        "--no-progress",
    ]
    p = materials.load_parameters().csl
    E0 = {l: l / (6.0 / p.E_a + (l - 6.0) / p.E_c) for l in (10.0, 40.0)}  # Eq 2, default 6 mm particles
    assert main(base + ["--set", "csl.sigma_t=4", "--out", str(tmp_path / "a")]) == 0
    peak = pd.read_csv(tmp_path / "a" / "results.csv")["stress_N_MPa"].max()
    assert 4.0 - 1.01 * E0[10.0] * h < peak <= 4.0 * (1 + 1e-12)
    long = base + ["--strut-length", "40", "--out", str(tmp_path / "b")]
    assert main(long) == 2 and "long_strut_margin" in capsys.readouterr().err
    assert main(long + ["--set", "csl.long_strut_margin=0.99"]) == 0
    r = np.sqrt(0.99 * (2 * p.alpha * E0[40.0] * p.G_s / p.sigma_s**2) / 40.0)
    peak = pd.read_csv(tmp_path / "b" / "results.csv")["stress_N_MPa"].max()
    assert r * p.sigma_t - 1.01 * E0[40.0] * h < peak <= r * p.sigma_t * (1 + 1e-12)
    assert main(base + ["--set", "sigma_t", "--out", str(tmp_path / "c")]) == 2
    assert "KEY=NUMBER" in capsys.readouterr().err


def test_python_m_cslbench_is_the_command():
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-m", "cslbench", "--help"], capture_output=True, text=True, check=True)
    assert "lattice" in out.stdout


def test_help_explains_options():
    out = subprocess.run([sys.executable, "-m", "cslbench.cli", "strut", "--help"], capture_output=True, text=True)
    assert out.returncode == 0
    for opt in ("--law", "--direction", "--rate", "--strut-length", "--max-strain", "--params", "--out", "mm", "1/s"):
        assert opt in out.stdout


def test_demo_main_job(tmp_path):
    """The README's main job, as the CLI runs it."""
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out)]) == 0
    curves = pd.read_csv(out / "results.csv")
    summary = pd.read_csv(out / "summary.csv")
    assert set(summary["direction"]) == {"tension", "shear", "tension-shear", "compression"}
    assert len(summary) == 4 * 5
    assert set(curves["label"]) == {"elastic", "csl", "csl-rate 3.3e-05/s", "csl-rate 0.0033/s", "csl-rate 0.2/s"}
    # the strut-level strength increase is the rate factor of Eq 10 (l = 10 mm)
    p = materials.load_parameters().csl
    t = summary[summary["direction"] == "tension"].set_index("label")["peak_effective_stress_MPa"]
    F = 1 + p.c1 * np.arcsinh(10.0 * 0.2 / p.c0)
    assert t["csl-rate 0.2/s"] / t["csl"] == pytest.approx(F, rel=2e-2)
    meta = json.loads((out / "meta.json").read_text())
    assert len(meta["runs"]) == 20 and meta["versions"]["jax"]
    assert (out / "comparison.png").stat().st_size > 10_000


def test_result_save_load_roundtrip(tmp_path, paper):
    pr = protocols.monotonic("shear", 1e-2, max_strain=5e-4, alpha=paper.csl.alpha)
    res = cslbench.run(cslbench.SingleStrut(), materials.CSL(paper.csl), StrutControl(), pr)
    assert res.meta["law"]["params"]["G_s"] == paper.csl.G_s
    assert res.meta["wall_time_s"] > 0 and res.meta["specimen"]["length_mm"] == 10.0
    back = cslbench.Result.load(res.save(tmp_path / "r"))
    # bit for bit: results.csv keeps every float's round-trip text
    for name in res.data.columns:
        np.testing.assert_array_equal(back.data[name].to_numpy(), res.data[name].to_numpy(), err_msg=name)
    assert back.meta["protocol"]["kind"] == "monotonic"
    fig = back.plot()
    assert len(fig.axes) == 3


@pytest.mark.parametrize("study", ["notched", "paper"])
def test_study_commands_reach_their_study(tmp_path, monkeypatch, capsys, study):
    """The study commands open their folder (reused to resume) and call their study; the study
    itself is replaced by a stand-in here (the real runs are the slow tests')."""
    import importlib

    seen = {}

    def stand_in(**kwargs):
        seen.update(kwargs)
        Path(kwargs["out"]).mkdir(exist_ok=True)
        return {
            "table": pd.DataFrame(
                {"case": ["slow"], "peak_load_N": [1.0], "fracture_energy_N_per_m": [1.0], "failed": [""]}
            )
        }

    name = f"{study}_study"
    monkeypatch.setattr(importlib.import_module(f"cslbench.studies.{study}"), name, stand_in)
    out = tmp_path / "study"
    for _ in range(2):  # a second call into the same folder resumes (no --overwrite needed)
        assert main(["study", study, "--out", str(out)]) == 0
    assert Path(seen["out"]) == out
    if study == "paper":
        assert seen["params"] == "dilger-calibrated" and seen["size"] == "small" and seen["convergence"] is False
