"""The report figures' choices: units on the axes, log axes for geometric grids, no round-off
panels, explained empty panels, the sensitivity ranking, the fit's labels and parameters, the
Popov zoom inside the main plot. The statistics are checked against scipy (independent)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from scipy import stats

from flexbed.analysis.identify.report import channel_label, parameter_lines
from flexbed.analysis.stability.report import zoom_limits
from flexbed.studies.campaign_report import (
    Columns,
    plot_outcomes,
    plot_sensitivity,
    rank_correlation,
    round_off,
    sensitivity_pairs,
)
from flexbed.studies.sweep import SweepSpec, parse_grid
from flexbed.studies.sweep_report import _why_empty, axis_label, geometric, plot_sweep
from flexbed.traces.verdict import metric_unit


def test_geometric_grids_get_a_log_axis():
    assert geometric([30, 300]) and geometric([1, 2, 4, 8]) and geometric([0.1, 1.0, 10.0])
    assert not geometric([1, 2, 3]) and not geometric([0, 10]) and not geometric([-1, 1])
    assert not geometric([5]) and not geometric(None)


def test_axes_carry_quantity_and_unit():
    assert axis_label("L", "parameter", "VTSParams") == "L [1/s]"
    assert axis_label("q_final", "metric") == "q_final [rad]"
    assert axis_label("saturated_fraction", "metric") == "saturated_fraction [fraction]"
    assert axis_label("no_such_metric", "metric") == "no_such_metric"
    assert metric_unit("peak_abs_tau") == "N·m" and metric_unit("settling_time_2") == "s"


def test_an_empty_panel_says_why():
    rows = [{"metrics": {"settling_time_q": None}}, {"metrics": {"settling_time_q": None}}]
    assert "never settled" in _why_empty("settling_time_q", rows)
    assert "no finite value" in _why_empty("q_final", [{"metrics": {"q_final": math.nan}}])


def test_sweep_figures_are_written_for_a_geometric_grid_with_an_empty_metric(tmp_path):
    spec = SweepSpec.of("vts.hyst_grav", parse_grid(["L=30,300"]))
    rows = [
        {"status": "ok", "overrides": {"L": v}, "metrics": {"q_final": q, "settling_time_q": None}}
        for v, q in (("30", 0.05), ("300", 0.01))
    ]
    (path,) = plot_sweep(spec, rows, tmp_path, ["q_final", "settling_time_q"])
    assert path.name == "sweep_L.png" and path.stat().st_size > 10_000


def test_round_off_spreads_get_no_panel():
    assert round_off([1.0, 1.0 + 1e-13, 1.0 - 1e-13]) and round_off([1e-13, -1e-13, 0.0, 0.0])
    assert not round_off([1.0, 1.001]) and not round_off([None, 2.0])
    assert round_off([0.0, 0.0])


def test_rank_correlation_matches_scipy():
    rng = np.random.default_rng(3)
    x = rng.normal(size=40)
    y = x**3 + 0.3 * rng.normal(size=40)
    y[5] = y[7]  # a tie
    expected = stats.spearmanr(x, y).statistic
    assert rank_correlation(list(x), list(y)) == pytest.approx(expected, abs=1e-12)
    with_gaps = [*x[:10], None]
    assert rank_correlation(with_gaps, [*y[:10], 1.0]) == pytest.approx(
        stats.spearmanr(x[:10], y[:10]).statistic, abs=1e-12
    )
    assert rank_correlation([1.0, 1.0, 1.0], [1.0, 2.0, 3.0]) is None


def _columns():
    rng = np.random.default_rng(0)
    H = rng.uniform(0.5, 2.0, 30)
    m = rng.uniform(0.0, 1.0, 30)
    outcomes = {
        "q_final": list(0.1 * H + 0.001 * rng.normal(size=30)),  # strongly tied to H
        "peak_abs_x": list(m + 0.5 * rng.normal(size=30)),  # weakly tied to m
        "r_final": list(2000.0 + 1e-12 * rng.normal(size=30)),  # round-off only
        "success": [1.0] * 30,
    }
    return Columns({"H": list(H), "payload_mass": list(m)}, outcomes)


def test_sensitivity_pairs_strongest_first_and_figures(tmp_path):
    cols = _columns()
    pairs = sensitivity_pairs(cols)
    assert pairs[0][:2] == ("H", "q_final") and pairs[0][2] > 0.95
    assert all(abs(a[2]) >= abs(b[2]) for a, b in itertools.pairwise(pairs))
    assert not any(o == "r_final" for _, o, _ in pairs)  # round-off: no pair, no panel
    rows = [{"sample": i, "kind": "random", "name": "random", "success": True, "status": "ok"}
            for i in range(30)]  # fmt: skip
    assert plot_sensitivity(rows, cols, [], tmp_path / "s.png", "t") == tmp_path / "s.png"
    assert plot_outcomes(rows, cols, tmp_path / "h.png", "t") == tmp_path / "h.png"


def test_fit_labels_are_physical_and_parameters_have_sigma():
    assert channel_label("plant/joint_torque/torsion", "") == "joint torque τ [N·m]"
    assert channel_label("controller/internals/torsion", "rad").startswith("encoder torsion")
    assert channel_label("force", "N") == "force [N]"  # a lab file's column
    doc = {
        "parameters": {
            "k": {"value": 1.0e4, "stderr": 12.0, "unit": "N·m/rad", "fixed": False},
            "D": {"value": 5.0, "stderr": None, "unit": "", "fixed": True},
        },
        "fit": {"normalised": 0.0123},
        "validation": None,
    }
    assert parameter_lines(doc) == [
        "k = 1e+04 ± 12 N·m/rad",
        "D = 5 (fixed)",
        "fit: RMS/std(y) = 0.0123",
    ]


def test_popov_zoom_lies_inside_the_main_plot():
    main_x, main_y = (-0.2, 4.0), (-1.0, 0.5)
    zx, zy = zoom_limits(main_x, main_y, 2.5, 3.0)  # asked wider than the main plot
    assert main_x[0] <= zx[0] < zx[1] <= main_x[1] and main_y[0] <= zy[0] < zy[1] <= main_y[1]
    assert zx[1] - zx[0] < main_x[1] - main_x[0] and zy[1] - zy[0] < main_y[1] - main_y[0]
    assert zoom_limits(main_x, main_y, 0.1, 0.2) == ((-0.1, 0.1), (-0.2, 0.2))
