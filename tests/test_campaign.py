"""Monte-Carlo campaigns: determinism across workers and backends, resume, failures, bad input."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from flexbed.cli import main
from flexbed.studies.campaign import CampaignSpec, Sample, plan_samples, run_campaign, run_sample

SCENARIO = "vts.hyst_grav"
SPEC = CampaignSpec(SCENARIO, samples=5, seed=7, duration=0.2)
ARGV = ["campaign", SCENARIO, "--samples", "5", "--seed", "7", "--duration", "0.2"]


def _log(out: Path) -> list[dict]:
    return [json.loads(line) for line in (out / "results.jsonl").read_text().splitlines()]


def _strip(row: dict) -> dict:
    return {k: v for k, v in row.items() if k not in ("wall_s", "success")}


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> Path:
    """An uninterrupted one-worker run of SPEC."""
    out = tmp_path_factory.mktemp("ref")
    result = run_campaign(SPEC, out, workers=1, plots=False)
    assert result.complete and len(result.rows) == 7
    return out


def test_plan_is_corners_then_spawned_seeds():
    plan = plan_samples(SPEC)
    assert [(s.id, s.kind, s.name) for s in plan[:2]] == [
        (0, "corner", "Hmin"),
        (1, "corner", "Hmax"),
    ]
    children = np.random.SeedSequence(7).spawn(5)
    assert [s.seed for s in plan[2:]] == [int(c.generate_state(1)[0]) for c in children]
    assert plan == plan_samples(SPEC)
    assert [s.id for s in plan_samples(CampaignSpec(SCENARIO, 3, corners=False))] == [0, 1, 2]


def test_table_does_not_depend_on_the_worker_count(reference, tmp_path):
    run_campaign(SPEC, tmp_path, workers=2, plots=False)
    assert (tmp_path / "results.csv").read_text() == (reference / "results.csv").read_text()
    rows = json.loads((reference / "summary.json").read_text())
    assert rows["complete"] and rows["status_counts"] == {"ok": 7} and rows["success_rate"] == 1.0
    q = rows["metrics"]["peak_abs_x"]
    assert list(q["quantiles"]) == ["0%", "5%", "50%", "95%", "100%"]
    assert q["worst"]["rerun"].startswith(f"flexbed run {SCENARIO} --seed ")


def test_resume_after_a_partial_run_runs_only_the_missing_samples(reference, tmp_path):
    first = run_campaign(SPEC, tmp_path, workers=2, limit=3, plots=False)
    assert not first.complete and len(_log(tmp_path)) == 3
    assert not (tmp_path / "histograms.png").exists()
    done = {r["sample"] for r in _log(tmp_path)}
    second = run_campaign(SPEC, tmp_path, workers=2, plots=False)
    log = _log(tmp_path)
    assert second.complete and sorted(r["sample"] for r in log) == list(range(7))
    assert {r["sample"] for r in log[:3]} == done
    assert (tmp_path / "results.csv").read_text() == (reference / "results.csv").read_text()


def test_resume_after_kill_loses_and_repeats_nothing(reference, tmp_path):
    """SIGKILL the CLI mid-campaign (with a torn last line), restart: every row once, exact."""
    out = tmp_path / "c"
    argv = ["campaign", SCENARIO, "--samples", "12", "--seed", "7", "--duration", "0.2"]
    argv += ["--workers", "1", "--out", str(out)]
    proc = subprocess.Popen(
        [sys.executable, "-m", "flexbed.cli", *argv],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    log = out / "results.jsonl"
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and proc.poll() is None:
        if log.exists() and log.read_bytes().count(b"\n") >= 2:
            break
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    with log.open("a") as f:
        f.write('{"sample": 13, "kind": "ran')  # a row cut off by the kill
    n_before = log.read_bytes().count(b"\n")
    assert 2 <= n_before < 14
    assert main(argv) == 0
    rows = _log(out)
    assert sorted(r["sample"] for r in rows) == list(range(14))
    ref = {r["sample"]: _strip(r) for r in _log(reference)}
    got = {r["sample"]: _strip(r) for r in rows}
    assert all(got[i] == ref[i] for i in ref)  # the first 5 draws of 12 are those of 5


def test_failing_samples_are_recorded_and_the_campaign_goes_on(tmp_path, capsys):
    """dt = 0.01 s is stable for H = Hmin and diverges for larger H."""
    out = tmp_path / "c"
    assert main([*ARGV, "--set", "dt=0.01", "--workers", "2", "--out", str(out)]) == 0
    assert "success" in capsys.readouterr().out
    rows = {r["name"]: r for r in _log(out)}
    assert len(rows) == 7
    assert rows["Hmin"]["status"] == "ok" and rows["Hmax"]["status"] == "diverged"
    assert "diverged" in rows["Hmax"]["error"]
    summary = json.loads((out / "summary.json").read_text())
    failed = {f["name"]: f for f in summary["failures"]}
    assert "Hmax" in failed and failed["Hmax"]["seed"] == 7
    assert "--set dt=0.01 --set H=2.0" in failed["Hmax"]["rerun"]
    assert summary["success"] == summary["status_counts"]["ok"] < 7
    assert (out / "histograms.png").stat().st_size > 0
    csv_lines = (out / "results.csv").read_text().splitlines()
    assert len(csv_lines) == 8 and ',diverged,False,"simulation diverged' in csv_lines[2]


def dies_on_sample_3(scenario, base, sample: Sample, duration):
    """A task whose worker process dies on sample 3 (a segfault stand-in)."""
    if sample.id == 3:
        os._exit(3)
    return run_sample(scenario, base, sample, duration)


def test_a_sample_that_kills_its_worker_is_recorded_as_failed(reference, tmp_path):
    result = run_campaign(SPEC, tmp_path, workers=2, plots=False, task=dies_on_sample_3)
    rows = {r["sample"]: r for r in result.rows}
    assert result.complete and len(rows) == 7
    assert rows[3]["status"] == "failed" and "worker process died" in rows[3]["error"]
    ref = {r["sample"]: _strip(r) for r in _log(reference)}
    assert all(_strip(rows[i]) == ref[i] for i in ref if i != 3)


def test_ray_backend_gives_the_same_table(reference, tmp_path):
    pytest.importorskip("ray", reason="ray is not installed (pip install 'flexbed[ray]')")
    run_campaign(SPEC, tmp_path, backend="ray", workers=2, plots=False)
    assert (tmp_path / "results.csv").read_text() == (reference / "results.csv").read_text()


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["campaign", "nope", "--samples", "3"], "unknown scenario 'nope'"),
        (["campaign", "joint.pd", "--samples", "3"], "scenario 'joint.pd' has no uncertainty set"),
        (["campaign", SCENARIO, "--samples", "0"], "need --samples >= 1, got 0"),
        (["campaign", SCENARIO, "--samples", "3", "--workers", "0"], "need --workers >= 1"),
        (["campaign", SCENARIO, "--samples", "3", "--set", "Hx=1"], "unknown parameter 'Hx'"),
        (["campaign", SCENARIO, "--samples", "3", "--address", "x:1"], "--address needs"),
        (["campaign", SCENARIO, "--samples", "4", "--seed", "7"], "holds a different campaign"),
    ],
)
def test_bad_input_exits_2_with_one_line(args, needle, reference, capsys):
    out = ["--out", str(reference)]  # the last case meets the reference campaign's directory
    assert main([*args, *out]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0], err
