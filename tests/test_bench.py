"""``flexbed bench``'s summary: the targets' three ratios from one report, and ``--check``."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from flexbed.studies.bench import (
    CAMPAIGN_FLOOR_TARGET,
    bench_campaign,
    bench_scenario,
    format_table,
    summary,
    unmet_targets,
)


@pytest.fixture(scope="module")
def report():
    """A real (short) bench of smc.fig3, and a campaign entry with given wall times."""
    r = bench_scenario("smc.fig3", steps=300, repeats=1)
    campaign = {"scenario": "smc.fig3", "samples": 1000, "runs": 1008, "steps_per_run": 5000,
                "workers": 2, "auto_s": 12.0, "python_s": 120.0, "ratio": 0.1,
                "python_over_auto": 10.0, "bare_clock_off_us": 2.0, "floor_s": 10.08,
                "auto_over_floor": 12.0 / 10.08, "report_s": 1.0, "tables_equal": True}  # fmt: skip
    return {"results": [r], "campaign": campaign}


def test_summary_gives_the_three_ratios_of_one_run(report):
    got = summary(report)
    r = report["results"][0]
    rrd = got["rrd_over_bare_clock_off"]["smc.fig3"]
    assert rrd["value"] == r["split_us"]["rerun_file"] / r["bare_clock_off_us"]
    assert rrd["value"] > 0 and rrd["target"] == "≤ 1"
    comp = got["compiled_over_bare_clock_off"]["smc.fig3"]
    assert comp["value"] == r["compiled_ratio_clock_off"] and comp["target"] == "≤ 1.1"
    assert got["campaign_over_floor"] == {"value": 12.0 / 10.08, "target": "≤ 1.5", "met": True}
    assert got["campaign_python_over_auto"]["met"] and got["campaign_tables_equal"]
    text = format_table(report)
    assert "physics floor 10.1 s (1008 × 5000 steps × 2.00 µs bare† ÷ 2)" in text
    assert "campaign smc.fig3 ÷ physics floor: ×1.19 (target ≤ 1.5: met)" in text
    assert "rrd ÷ bare† a step (target ≤ 1): worst ×" in text


def test_check_lists_each_missed_campaign_target(report):
    slow = copy.deepcopy(report)
    slow["results"][0]["split_us"]["rerun_file"] = 0.5 * slow["results"][0]["bare_clock_off_us"]
    slow["results"][0].update(compiled_ratio_clock_off=1.0, hybrid_ratio_clock_off=2.0)
    assert unmet_targets(slow) == []  # every target met
    c = slow["campaign"]
    c.update(auto_s=20.0, auto_over_floor=20.0 / 10.08, python_over_auto=6.0, tables_equal=False)
    missed = unmet_targets(slow)
    assert missed == [
        f"campaign smc.fig3 ×1.98 its physics floor > {CAMPAIGN_FLOOR_TARGET:.2f}",
        "campaign smc.fig3 python ÷ auto ×6.00 < 8.00",
        "campaign smc.fig3: the auto and python tables differ",
    ]
    slow["results"][0]["split_us"]["rerun_file"] = 3 * slow["results"][0]["bare_clock_off_us"]
    assert unmet_targets(slow)[0] == "rrd on smc.fig3 ×3.00 bare† > 1.00"


@pytest.mark.slow
def test_bench_campaign_measures_its_floor_and_identical_tables(tmp_path):
    c = bench_campaign(tmp_path, "smc.fig3", 2, workers=2)
    assert c["runs"] == 10 and c["steps_per_run"] == 5000 and c["tables_equal"]
    assert c["floor_s"] == pytest.approx(10 * 5000 * c["bare_clock_off_us"] * 1e-6 / 2)
    assert c["auto_over_floor"] == c["auto_s"] / c["floor_s"] > 1  # processes start, too
    assert c["python_over_auto"] == c["python_s"] / c["auto_s"] and c["report_s"] > 0


def test_the_compiled_column_splits_into_the_loop_and_the_plants_laws(report):
    r = report["results"][0]
    s = r["split_us"]
    assert s["compiled_loop"] > 0 and s["compiled_laws"] >= 0
    assert s["compiled_loop"] + s["compiled_laws"] == pytest.approx(
        max(r["compiled_us"], s["compiled_loop"]), rel=1e-12
    )
    assert "smc.fig3: compiled ×" in format_table(report)
    assert "the loop without the plant's laws ×" in format_table(report)


def test_the_loop_without_laws_evaluates_no_law():
    """The split's no-laws run really has no plant callback: the joint torque (−qfrc_passive
    on the torsion dof, the law's alone) is 0 throughout, and the run with the laws has it."""
    from flexbed.studies.bench import bench_params
    from flexbed.studies.bench_timing import run_timed

    params = bench_params("vts.hyst_grav", 200)
    torques = {}
    for laws in (False, True):
        _, rec = run_timed("vts.hyst_grav", params, 200, "compiled", True, laws)
        torques[laws] = rec.trajectory().values["plant/joint_torque"]
    assert np.all(torques[False] == 0.0) and np.max(np.abs(torques[True])) > 1.0
