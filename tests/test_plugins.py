"""Controller plug-ins (``--controller PKG.MODULE:FACTORY``): run, replay, campaign, bench and
every bad plug-in's one-line exit 2. The plug-ins live in tests/plugin_controllers.py."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from flexbed.cli import main
from flexbed.traces.trace import read_trace

HERE = Path(__file__).resolve().parent
PD = "plugin_controllers:pd"
SHORT = ["--duration", "0.05"]


def _run(tmp_path, *extra, name="joint.pd", out="run"):
    return main(["run", name, *SHORT, "--out", str(tmp_path / out), *extra])


def test_plugin_run_equals_builtin_controller_and_records_its_origin(tmp_path):
    """The plug-in re-implements MotorPD: same trace bit for bit, and run.json/trace say which
    code ran (import path, file and its SHA-256)."""
    assert _run(tmp_path, "--controller", PD, out="plug") == 0
    assert _run(tmp_path, out="builtin") == 0
    plug = json.loads((tmp_path / "plug/metrics.json").read_text())
    assert plug == json.loads((tmp_path / "builtin/metrics.json").read_text())
    meta, a = read_trace(tmp_path / "plug/trace.rrd")
    _, b = read_trace(tmp_path / "builtin/trace.rrd")
    np.testing.assert_array_equal(a["plant/sensors"][3], b["plant/sensors"][3])
    np.testing.assert_array_equal(a["controller/command"][3], b["controller/command"][3])
    run = json.loads((tmp_path / "plug/run.json").read_text())
    import hashlib

    expect = hashlib.sha256((HERE / "plugin_controllers.py").read_bytes()).hexdigest()
    for rec in (run["controller_plugin"], meta["controller_plugin"]):
        assert rec["spec"] == PD and rec["sha256"] == expect
    assert run["controller"] == "RatePD"
    assert "controller_plugin" not in run["parameters"]


def test_plugin_trace_replays_and_resimulates_with_check(tmp_path, capsys):
    """soft_pd halves the gains: replay and --resimulate pass only with the plug-in rebuilt."""
    soft = "plugin_controllers:soft_pd"
    assert _run(tmp_path, "--controller", soft, "--set", "kp=5000") == 0
    trace = str(tmp_path / "run/trace.rrd")
    assert main(["replay", trace, "--check"]) == 0
    assert main(["replay", trace, "--check", "--resimulate", "--out", str(tmp_path / "re")]) == 0
    assert json.loads((tmp_path / "re/run.json").read_text())["controller_plugin"]["spec"] == soft
    assert main(["replay", trace, "--check", "--set", "kp=6000"]) == 1


def test_replay_notes_a_changed_plugin(tmp_path, capsys):
    assert _run(tmp_path, "--controller", PD) == 0
    run = tmp_path / "run"
    meta_text = (run / "run.json").read_text()
    assert "sha256" in meta_text
    from flexbed.plugins import change_note

    meta = json.loads(meta_text)
    assert change_note(meta) is None
    meta["controller_plugin"]["sha256"] = "0" * 64
    assert "changed since the recording" in change_note(meta)


def test_builtin_type_from_a_plugin_runs_compiled_and_a_python_one_is_refused(tmp_path, capsys):
    assert _run(tmp_path, "--controller", "plugin_controllers:builtin_pd", "--set",
                "backend=compiled", out="c") == 0  # fmt: skip
    assert _run(tmp_path, "--controller", PD, out="p") == 0
    a = json.loads((tmp_path / "c/metrics.json").read_text())
    b = json.loads((tmp_path / "p/metrics.json").read_text())
    assert a.keys() == b.keys()
    for k in a:
        assert a[k] == b[k] if b[k] is None else a[k] == pytest.approx(b[k], rel=1e-9, abs=1e-12)
    capsys.readouterr()
    assert _run(tmp_path, "--controller", PD, "--set", "backend=compiled", out="x") == 2
    assert "no kernel for controller RatePD" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


BAD = [
    ("nosuchmodule_xyz:make", "cannot import module 'nosuchmodule_xyz'"),
    ("plugin_controllers", "write PKG.MODULE:FACTORY"),
    ("plugin_controllers:missing", "has no attribute 'missing'"),
    ("plugin_controllers:NOT_A_FACTORY", "not a factory"),
    ("plugin_controllers:raises", "the factory raised RuntimeError: gain schedule missing"),
    ("plugin_controllers:wrong_type", "returned a str, not a controllers.Controller"),
    ("plugin_controllers:undeclared_sensor", "reads sensor 'link_acceleration'"),
    ("plugin_controllers:undeclared_actuator", "writes actuator 'elbow'"),
    ("plugin_controllers:wrong_shape", "the command has shape (2,), expected (1,)"),
    ("plugin_controllers:nan_command", "the command is not finite"),
    ("plugin_controllers:step_raises", "the controller raised ZeroDivisionError"),
    ("plugin_controllers:wrong_internals", "the internals have shape (3,), expected (1,)"),
]


@pytest.mark.parametrize(("spec", "needle"), BAD, ids=[b[0].split(":")[-1] for b in BAD])
def test_bad_plugins_exit_2_with_one_line_and_no_files(spec, needle, tmp_path, capsys):
    assert _run(tmp_path, "--controller", spec) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0], err
    assert not (tmp_path / "run").exists()


def test_bad_plugin_exits_2_in_a_real_process(tmp_path):
    env = {**os.environ, "PYTHONPATH": str(HERE)}
    proc = subprocess.run(
        [sys.executable, "-m", "flexbed.cli", "run", "joint.pd", "--controller",
         "plugin_controllers:wrong_shape", "--out", str(tmp_path / "r")],
        capture_output=True, text=True, env=env, check=False,
    )  # fmt: skip
    assert proc.returncode == 2
    assert len(proc.stderr.strip().splitlines()) == 1 and "shape (2,)" in proc.stderr


def test_campaign_with_a_plugin_runs_it_in_workers_and_refuses_a_bad_one(tmp_path, capsys):
    out = tmp_path / "mc"
    argv = ["campaign", "vts.hyst_grav", "--samples", "2", "--workers", "1", "--no-corners",
            "--duration", "0.02", "--out", str(out)]  # fmt: skip
    assert main([*argv, "--controller", PD]) == 0
    rows = [json.loads(x) for x in (out / "results.jsonl").read_text().splitlines()]
    assert [r["status"] for r in rows] == ["ok", "ok"]
    # the plug-in has no x_hat/r: scored on the VTS scenario's metrics, null where it lacks inputs
    assert "q_final" in rows[0]["metrics"] and rows[0]["metrics"]["x_hat_final"] is None
    meta = json.loads((out / "campaign.json").read_text())
    assert meta["spec"]["overrides"]["controller_plugin"] == PD
    assert meta["controller_plugin"]["sha256"]
    assert main([*argv, "--controller", PD]) == 0  # resume: same code, nothing to add
    meta["controller_plugin"]["sha256"] = "0" * 64  # as if the plug-in's file had changed
    (out / "campaign.json").write_text(json.dumps(meta))
    capsys.readouterr()
    assert main([*argv, "--controller", PD]) == 2
    assert "changed since" in capsys.readouterr().err
    capsys.readouterr()
    bad = [*argv[:-1], str(tmp_path / "bad"), "--controller", "plugin_controllers:raises"]
    assert main(bad) == 2
    assert "factory raised" in capsys.readouterr().err


def test_bench_runs_a_plugin(tmp_path, capsys):
    out = tmp_path / "bench"
    assert main(["bench", "joint.pd", "--steps", "200", "--out", str(out), "--controller", PD]) == 0
    result = json.loads((out / "bench.json").read_text())["results"][0]
    assert result["scenario"] == "joint.pd" and result["compiled_us"] is None  # RatePD: Python
    from flexbed import scenarios

    assert scenarios.get("joint.pd").build is not None
    assert main(["bench", "--steps", "10", "--out", str(out), "--controller", PD]) == 2


def test_the_command_finds_a_plugin_module_in_the_working_directory(tmp_path):
    """The console script does not put the working directory on sys.path; the plug-in
    loader looks there after sys.path."""
    script = Path(sys.executable).parent / "flexbed"
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    proc = subprocess.run(
        [str(script), "run", "joint.pd", "--duration", "0.01", "--controller", PD,
         "--out", str(tmp_path / "r")],
        capture_output=True, text=True, env=env, cwd=HERE, check=False,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert json.loads((tmp_path / "r/run.json").read_text())["controller_plugin"]["spec"] == PD
