"""The calibration contract, checked from outside through the command line (slow: a few
minutes): a strength target with csl.G_s free ends with a set whose quasistatic run peaks within
the target's tolerance; the set is a complete one, usable by every command."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from cslbench.cli import main

TARGETS = Path(__file__).resolve().parents[1] / "cli" / "targets_strength.toml"


@pytest.mark.slow
def test_strength_target_is_met_by_the_quasistatic_run(tmp_path):
    out = tmp_path / "cal"
    argv = ["calibrate", "--targets", str(TARGETS), "--free", "csl.G_s", "--particles-scale", "0.1", "--seed", "0"]
    rc = main([*argv, "--params", "cusatis2011-si", "--max-iter", "12", "--out", str(out)])
    assert rc == 0
    for name in ("params.toml", "report.md", "history.csv", "convergence.png", "curves.png"):
        assert (out / name).is_file(), name
    assert "targets met" in (out / "report.md").read_text()
    run = tmp_path / "run"
    rc = main(
        [
            "lattice", "run", "--params", str(out / "params.toml"), "--specimen", "prism", "--mode", "compression",
            "--rate", "3.3e-5", "--integrator", "quasistatic", "--particles-scale", "0.1", "--seed", "0",
            "--snapshots", "0", "--out", str(run),
        ]
    )  # fmt: skip
    assert rc == 0
    peak = np.abs(pd.read_csv(run / "results.csv")["sigma_A_MPa"]).max()
    assert abs(peak / 22.0 - 1.0) <= 0.03, peak
    # a rerun computes nothing: every evaluation comes from the cache
    hist = pd.read_csv(out / "history.csv")
    rc = main([*argv, "--params", "cusatis2011-si", "--max-iter", "12", "--out", str(out)])
    assert rc == 0
    again = pd.read_csv(out / "history.csv")
    assert list(again["objective"]) == list(hist["objective"])
