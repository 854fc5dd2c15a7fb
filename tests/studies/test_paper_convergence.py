"""``study paper --convergence``: the whole study at --refine K and 2K, each number beside its
change.  The studies themselves are the slow tests'; here the table's arithmetic and the files
are checked against values set by hand."""

import numpy as np
import pandas as pd
import pytest

from cslbench.studies import paper


def _table(printed, calibrated):
    return pd.DataFrame(
        {
            "quantity": ["f_c (MPa)", "E (GPa)", "notched work of fracture, slow (N/m)"],
            "paper": ["≈ 22", "—", "47.46"],
            "printed": printed,
            "calibrated": calibrated,
        }
    )


def test_the_change_is_the_fine_value_over_the_coarse_less_one():
    coarse = _table([50.0, 100.0, 0.0], [22.0, np.nan, 40.0])
    fine = _table([55.0, 99.0, 1.0], [22.22, 21.0, 38.0])
    t = paper.convergence_table(coarse, fine, refine=1)
    assert list(t.columns) == [
        "quantity", "paper", "printed", "printed_refine_2", "printed_change",
        "calibrated", "calibrated_refine_2", "calibrated_change",
    ]  # fmt: skip
    np.testing.assert_allclose(t["printed_change"][:2], [0.1, -0.01], rtol=1e-12)
    assert np.isnan(t["printed_change"][2])  # a coarse 0: no relative change
    np.testing.assert_allclose(t["calibrated_change"][[0, 2]], [0.01, -0.05], rtol=1e-12)
    assert np.isnan(t["calibrated_change"][1])  # a number missing at K
    assert list(t["printed_refine_2"]) == [55.0, 99.0, 1.0]


def test_tables_of_other_quantities_are_refused():
    other = _table([1.0, 2.0, 3.0], [1.0, 2.0, 3.0]).iloc[::-1].reset_index(drop=True)
    with pytest.raises(ValueError, match="same quantities"):
        paper.convergence_table(_table([1.0, 2.0, 3.0], [1.0, 2.0, 3.0]), other, refine=1)


def test_a_convergence_study_runs_both_resolutions_and_reports_the_change(tmp_path, monkeypatch):
    """Both resolutions run into their own folders; paper.csv and report.md carry each number
    at K = 2 and 4 and its change in per cent; the figures are the finer runs'."""
    calls = []

    def single(*, refine, out, **kwargs):
        calls.append((refine, out, kwargs))
        out.mkdir(parents=True)
        t = _table([50.0, 100.0, 40.0], [22.0, 21.0, 40.0]) if refine == 2 else _table(
            [51.0, 100.0, 42.0], [22.11, 21.0, 40.4])  # fmt: skip
        return {"table": t, "figures": ["fig2a_stress_strain.png"], "wall_time_s": 1.0}

    monkeypatch.setattr(paper, "_single", single)
    res = paper.paper_study(refine=2, convergence=True, out=tmp_path / "p")
    assert [(k, o.name) for k, o, _ in calls] == [(2, "refine-2"), (4, "refine-4")]
    assert calls[0][2]["params"] == "dilger-calibrated" and calls[0][2]["size"] == "small"
    t = pd.read_csv(tmp_path / "p" / "paper.csv")
    np.testing.assert_allclose(t["printed_change"], [0.02, 0.0, 0.05], rtol=1e-5)
    np.testing.assert_allclose(t["calibrated_change"], [0.005, 0.0, 0.01], rtol=1e-5)
    report = (tmp_path / "p" / "report.md").read_text()
    assert "| f_c (MPa) | ≈ 22 | 50 | 51 | +2.0 % | 22 | 22.1 | +0.5 % |" in report
    assert "`--refine 2` and at `--refine 4`" in report and "![refine-4/fig2a_stress_strain.png]" in report
    assert res["figures"] == ["refine-4/fig2a_stress_strain.png"]
