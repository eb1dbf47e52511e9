"""Campaign report: outcomes apart from drawn inputs, worst cases with their rerun commands."""

from __future__ import annotations

import pytest

from flexbed.studies.campaign import CampaignSpec, rerun_command, run_campaign
from flexbed.studies.campaign_report import split_columns, worst_cases


def _row(i, kind, name, overrides, metrics, success=True, status="ok", error=None):
    return {"sample": i, "kind": kind, "name": name, "seed": 10 + i, "overrides": overrides,
            "status": status, "error": error, "metrics": metrics, "success": success}  # fmt: skip


ROWS = [
    _row(0, "corner", "Hmin", {"H": "0.5"}, {"q_final": 0.01, "actual_a1": 1.0, "H_min": 0.5}),
    _row(1, "random", "random", {"H": "1.2"}, {"q_final": -0.2, "actual_a1": 1.1, "H_min": 0.5}),
    _row(2, "random", "random", {"H": "1.9"}, {"q_final": 0.05, "actual_a1": 0.9, "H_min": 0.5}),
    _row(3, "random", "random", {"H": "0.7"}, {}, success=False, status="diverged", error="boom"),
]


def test_outcomes_and_drawn_inputs_are_separate_and_constants_dropped():
    cols = split_columns(ROWS)
    assert list(cols.inputs) == ["H", "actual_a1"]
    assert cols.inputs["H"] == [0.5, 1.2, 1.9, 0.7]
    assert list(cols.outcomes) == ["q_final", "success"]  # H_min is the same everywhere
    assert cols.outcomes["q_final"][3] is None


def test_worst_cases_list_failures_first_then_the_worst_of_each_outcome():
    worst = worst_cases(ROWS, split_columns(ROWS))
    assert [r["sample"] for r, _ in worst] == [3, 1]
    assert worst[0][1].startswith("diverged: boom")
    assert "q_final = -0.2 rad" in worst[1][1]


def test_report_of_a_real_campaign(tmp_path):
    spec = CampaignSpec("vts.hyst_nograv", 3, seed=1, duration=0.05)
    result = run_campaign(spec, tmp_path, workers=1)
    report = (tmp_path / "report.md").read_text()
    assert f"**Success: {result.summary['success']} of 5" in report
    assert "| `H` | kg·m² |" in report  # the drawn input, with its unit
    assert "| `peak_abs_tau` | N·m |" in report  # an outcome, with its unit
    worst = worst_cases(result.rows, split_columns(result.rows))
    assert worst and rerun_command(spec, worst[0][0]) in report
    assert "flexbed run vts.hyst_nograv --seed" in report
    for png in ("histograms.png", "sensitivity.png"):
        assert (tmp_path / png).stat().st_size > 10_000


def test_ranks_with_many_ties_match_scipy_and_both_paths_of_sensitivity_agree():
    import numpy as np
    from scipy import stats

    from flexbed.studies.campaign_report import Columns, rank_correlation, sensitivity_pairs

    rng = np.random.default_rng(5)
    x = rng.integers(0, 7, 500).astype(float)  # runs of ties of every length
    y = x + rng.integers(0, 3, 500)
    expected = stats.spearmanr(x, y).statistic
    assert rank_correlation(list(x), list(y)) == pytest.approx(expected, abs=1e-12)
    gaps = [None if i % 7 == 0 else v for i, v in enumerate(y)]  # ranked pair by pair
    cols = Columns({"x": list(x)}, {"y": list(y), "gaps": gaps})
    got = {o: rho for _, o, rho in sensitivity_pairs(cols)}
    assert got["y"] == pytest.approx(expected, abs=1e-12)
    keep = [i % 7 != 0 for i in range(500)]
    assert got["gaps"] == pytest.approx(
        stats.spearmanr(x[keep], y[keep]).statistic, abs=1e-12
    )
