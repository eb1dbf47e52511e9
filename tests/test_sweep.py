"""``flexbed sweep``: the grid × seeds on the campaign machinery, equal to separate runs."""

from __future__ import annotations

import csv
import json

import pytest

from flexbed.cli import main
from flexbed.errors import OverrideError
from flexbed.runner import run_scenario
from flexbed.studies.campaign import CampaignError
from flexbed.studies.sweep import SweepSpec, parse_grid, run_sweep

BASE = ["--set", "torque_noise=2", "--set", "counts_motor=65536", "--duration", "0.1"]


def test_a_2x2_sweep_equals_four_separate_runs(tmp_path, capsys):
    out = tmp_path / "sweep"
    args = ["sweep", "vts.hyst_grav", "--grid", "L=10,30", "--grid", "delay=0,1", *BASE]
    assert main([*args, "--workers", "2", "--out", str(out)]) == 0
    assert "4 runs (4 points x 1 seeds): 4 ok" in capsys.readouterr().out
    rows = [json.loads(line) for line in (out / "results.jsonl").read_text().splitlines()]
    assert sorted(r["name"] for r in rows) == [
        "L=10,delay=0,seed=0", "L=10,delay=1,seed=0", "L=30,delay=0,seed=0",
        "L=30,delay=1,seed=0",
    ]  # fmt: skip
    for row in rows:
        sets = {"torque_noise": "2", "counts_motor": "65536", **row["overrides"]}
        single = run_scenario("vts.hyst_grav", sets, seed=0, out=tmp_path / row["name"],
                              duration=0.1)  # fmt: skip
        assert row["metrics"] == single.metrics  # bit for bit: the same run
    with (out / "results.csv").open() as f:
        csv_rows = list(csv.DictReader(f))
    assert [t["set.L"] for t in csv_rows] == ["10", "10", "30", "30"]
    assert {"sweep_L.png", "sweep_delay.png", "summary.json"} <= {p.name for p in out.iterdir()}
    table = (out / "sweep_table.md").read_text().splitlines()
    assert len(table) == 2 + 4 and table[2].startswith("| 10 | 0 | 1/1 |")
    first = next(r for r in rows if r["overrides"] == {"L": "10", "delay": "0"})
    assert f"{first['metrics']['q_final']:.4g}" in table[2]
    # resume: the same command runs nothing new and keeps the rows
    before = (out / "results.jsonl").read_text()
    assert main([*args, "--workers", "1", "--out", str(out)]) == 0
    assert (out / "results.jsonl").read_text() == before
    # another grid in the same directory is refused
    with pytest.raises(CampaignError, match="different campaign"):
        run_sweep(SweepSpec.of("vts.hyst_grav", parse_grid(["L=10"])), out)


def test_seeds_give_one_run_per_seed_with_different_noise(tmp_path):
    spec = SweepSpec.of("vts.hyst_grav", parse_grid(["L=30"]), seeds=2, seed=5,
                        overrides={"torque_noise": "20"}, duration=0.1)  # fmt: skip
    result = run_sweep(spec, tmp_path / "s", workers=1, metrics=["r_final"])
    assert [r["seed"] for r in result.rows] == [5, 6]
    assert result.rows[0]["metrics"]["r_final"] != result.rows[1]["metrics"]["r_final"]
    assert (tmp_path / "s" / "sweep_L.png").is_file()


@pytest.mark.parametrize(
    ("grid", "message"),
    [(["L"], "malformed"), (["L=1,"], "malformed"), (["L=1", "L=2"], "twice"),
     (["L=3,3"], "repeats"), ([], "at least one")],
)  # fmt: skip
def test_bad_grids_are_refused(grid, message):
    with pytest.raises(CampaignError, match=message):
        parse_grid(grid)


def test_bad_grid_values_fail_before_any_run(tmp_path):
    spec = SweepSpec.of("vts.hyst_grav", parse_grid(["L=10,abc"]))
    with pytest.raises(OverrideError, match="L"):
        run_sweep(spec, tmp_path / "bad")
    assert not (tmp_path / "bad").exists()
    with pytest.raises(CampaignError, match="both --set and --grid"):
        SweepSpec.of("vts.hyst_grav", parse_grid(["L=1"]), overrides={"L": "2"})
    assert main(["sweep", "vts.hyst_grav", "--grid", "nope=1", "--out", str(tmp_path / "x")]) == 2
