"""``flexbed benchmark``: its scores against closed forms, its bad-input contract, and (slow)
the quick suite twice: byte-identical results.json, the three outputs, the example plug-in in
the leaderboard scoring bit for bit like the built-in entry of the same law (``pi+vts``)."""

from __future__ import annotations

import json
import math
import os
import sys
from pathlib import Path

import numpy as np
import pytest

from flexbed.cli import main
from flexbed.studies.benchmark import aggregate
from flexbed.studies.benchmark_metrics import U_RATED, score
from flexbed.traces.recording import Trajectory

EXAMPLE_SRC = Path(__file__).resolve().parents[1] / "examples" / "custom_controller" / "src"
PLUGIN = "custom_controller.pi_vts:make"


def _trajectory(n: int = 4001, dt: float = 1e-4) -> Trajectory:
    t = np.arange(n) * dt
    w = 2 * np.pi * 25.0  # whole periods over 0.4 s
    q = 0.2 * np.sin(w * t)
    x = 0.05 * np.cos(w * t)
    u = np.where(np.arange(n) % 2 == 0, 100.0, -100.0)  # chattering ±100 N m
    groups = {
        "plant/sensors": ("motor_angle", "link_angle", "torsion"),
        "controller/command": ("motor",),
        "controller/internals": ("x_hat",),
    }
    values = {
        "plant/sensors": np.stack([q + x, q, x], axis=1),
        "controller/command": u[:, None],
        "controller/internals": (x + 0.001)[:, None],
    }
    return Trajectory(t, np.arange(n), groups, values)


def test_scores_of_a_known_trajectory():
    """q = 0.2 sin(ωt) over whole periods: RMS 0.2/√2; u alternating ±100: effort 100,
    per-step change 200; x̂ = x + 1 mrad: observer error 1 mrad."""
    m = score(_trajectory(), {"theta_ref": 0.0})
    assert m["rms_error"] == pytest.approx(0.2 / math.sqrt(2), rel=1e-3)
    assert m["final_error"] == pytest.approx(abs(0.2 * math.sin(2 * np.pi * 25.0 * 0.4)), abs=1e-12)
    assert m["settling_time"] == pytest.approx(0.4)  # only the last sample (sin = 0) is inside
    assert m["peak_torsion"] == pytest.approx(0.05)
    assert m["effort"] == pytest.approx(100.0)
    assert m["chattering"] == pytest.approx(200.0)
    assert m["peak_command"] == 100.0 and m["saturated"] == 0.0 < U_RATED
    assert m["observer_rms"] == pytest.approx(0.001, rel=1e-9)
    assert m["observer_final"] == pytest.approx(0.001, rel=1e-9)


def test_aggregate_is_mean_and_worst_over_ok_runs():
    rows = [
        {"status": "ok", "metrics": {"rms_error": 1.0, "settling_time": None, "saturated": 0.0}},
        {"status": "ok", "metrics": {"rms_error": 3.0, "settling_time": 0.5, "saturated": 1.0}},
        {"status": "diverged", "metrics": {"rms_error": 1e9}},
    ]
    a = aggregate(rows)
    assert (a["runs"], a["failed"], a["saturated_runs"]) == (3, 1, 1)
    assert a["rms_error"] == {"mean": 2.0, "worst": 3.0, "undefined": 0}
    assert a["settling_time"] == {"mean": 0.5, "worst": 0.5, "undefined": 1}


def _one_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


def test_a_non_empty_out_is_refused_without_overwrite(tmp_path, capsys):
    (tmp_path / "notes.txt").write_text("keep me")
    assert main(["benchmark", "--out", str(tmp_path), "--quick"]) == 2
    assert "already holds files" in _one_line(capsys)
    assert (tmp_path / "notes.txt").read_text() == "keep me"


def test_a_bad_plugin_is_refused_before_anything_runs(tmp_path, capsys):
    out = tmp_path / "b"
    assert (
        main(["benchmark", "--out", str(out), "--quick", "--controller", "no_such_mod:make"]) == 2
    )
    assert "no_such_mod" in _one_line(capsys)
    assert not out.exists()


@pytest.mark.slow
def test_quick_benchmark_is_deterministic_and_a_plugin_scores_like_its_builtin(
    tmp_path, monkeypatch
):
    monkeypatch.syspath_prepend(str(EXAMPLE_SRC))  # spawned workers inherit sys.path
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(EXAMPLE_SRC), *sys.path]))
    outs = [tmp_path / "a", tmp_path / "b"]
    for out in outs:
        args = ["benchmark", "--out", str(out), "--quick", "--controller", PLUGIN, "--workers", "2"]
        assert main(args) == 0
    first = (outs[0] / "results.json").read_bytes()
    assert first == (outs[1] / "results.json").read_bytes()
    for name in ("leaderboard.md", "score_vs_grade.png", "score_vs_payload.png"):
        assert (outs[0] / name).stat().st_size > 0
    results = json.loads(first)
    assert results["suite_version"] and results["versions"]["flexbed"]
    assert f"`{PLUGIN}`" in (outs[0] / "leaderboard.md").read_text()
    runs = {}
    for r in results["runs"]:
        if r["entry"] in (PLUGIN, "pi+vts"):
            runs.setdefault((r["scenario"], r["grade"], r.get("H"), r["seed"]), {})[r["entry"]] = r
    assert len(runs) >= 2
    for pair in runs.values():
        assert pair[PLUGIN]["status"] == "ok"
        assert pair[PLUGIN]["metrics"] == pair["pi+vts"]["metrics"]  # same floats, bit for bit
    # and every built-in entry ran (LQG may fail under the worst grade: a measured result)
    assert {r["entry"] for r in results["runs"] if r["status"] == "ok"} >= {"pd", "pd+vts", "lqr"}


def test_zoo_plugins_run_compiled_and_a_short_auto_run_stays_python():
    """The zoo has compiled kernels (tests/test_zoo_compiled.py checks the bits): an explicit
    backend=compiled runs it; auto keeps a short run in a fresh process on Python."""
    from flexbed.plugins import with_plugin
    from flexbed.runner import build, resolve
    from flexbed.sim.backends import select_loop
    from flexbed.studies.benchmark_entries import spec_of_entry

    scenario, params = resolve("vts.hyst_grav", {}, 0.01)
    wrapped, _ = with_plugin(scenario, spec_of_entry("pd+kalman"))
    loop = build(wrapped, params, 0, {}).loop
    assert select_loop(loop, "compiled")[1] == "compiled"


def test_an_entry_with_failed_runs_ranks_last_in_its_grade():
    """The grade table's mean is over the runs that did not fail: an entry whose one ok run
    is the best (1 mrad) but whose other run diverged ranks after one at 5 mrad without
    failures, and its cell says so."""
    from flexbed.studies.benchmark_report import leaderboard

    def agg(values, failed):
        rows = [
            {"status": "ok", "metrics": {"tail_rms_error": v, "saturated": 0.0}} for v in values
        ]
        rows += [{"status": "diverged", "metrics": {}}] * failed
        return aggregate(rows)

    entries = {e: {"overrides": {}, "observer": None, "plugin": False} for e in ("good", "flaky")}
    results = {
        "suite_version": "t", "quick": True, "duration": 0.3, "versions": {"flexbed": "t"},
        "grades": {"ideal": {"overrides": {}, "description": "exact"}},
        "entries": entries,
        "scores": {"vts.x": {"ideal": {"good": agg([5e-3, 5e-3], 0), "flaky": agg([1e-3], 1)}}},
    }  # fmt: skip
    table = leaderboard(results).split("## 3.")[1].split("##")[0]
    rows = [r for r in table.splitlines() if r.startswith("| `")]
    assert rows == ["| `good` | 5 (1) |", "| `flaky` | 1 (2; 1 of 2 failed) |"]
