"""The command line and the run directory, through the real entry point and real files."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from flexbed import scenarios
from flexbed.cli import main
from flexbed.traces.trace import read_trace

PY = [sys.executable, "-m", "flexbed.cli"]


def test_list_prints_every_scenario(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert [line.split()[0] for line in out] == scenarios.names()
    assert all(len(line.split(None, 1)) == 2 for line in out)


def test_run_writes_metrics_run_json_and_a_readable_trace(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "joint.pd", "--duration", "0.2", "--set", "H=0.5", "--out", str(out)]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    info = json.loads((out / "run.json").read_text())
    assert info["status"] == "ok" and info["parameters"]["H"] == 0.5 and info["seed"] == 0
    assert {"flexbed", "mujoco", "rerun-sdk", "python"} <= set(info["versions"])
    assert all(v is None or isinstance(v, (int, float)) for v in metrics.values())
    meta, groups = read_trace(out / "trace.rrd")
    assert meta["scenario"] == "joint.pd"
    names, _t_ns, step, values = groups["plant/sensors"]
    assert len(step) == info["steps"] + 1 and np.all(np.diff(step) == 1)
    q = values[:, names.index("link_angle")]
    assert q[-1] == pytest.approx(metrics["q_final"], abs=0.0)


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["run", "nope"], "unknown scenario 'nope'"),
        (["run", "joint.pd", "--set", "Hx=1"], "unknown parameter 'Hx'; valid keys:"),
        (["run", "joint.pd", "--set", "H"], "malformed override 'H'"),
        (["run", "joint.pd", "--set", "H=abc"], "bad value H='abc'; expected a number"),
        (["run", "joint.pd", "--set", "H=-1"], "need link inertia H > 0, got H=-1.0"),
        (["run", "joint.pd", "--set", "law=quartic"], "choose one of linear, cubic, hysteretic"),
        (["run", "joint.pd", "--set", "integrator=leapfrog"], "choose one of euler"),
        (["run", "joint.pd", "--out", "/proc/forbidden"], "cannot write to output directory"),
    ],
)
def test_user_errors_exit_2_with_one_line(argv, needle, tmp_path):
    proc = subprocess.run(PY + argv, capture_output=True, text=True, cwd=tmp_path, check=False)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], proc.stderr
    assert "Traceback" not in proc.stderr


def test_divergence_exits_1_and_leaves_a_closed_trace(tmp_path):
    out = tmp_path / "div"
    proc = subprocess.run(
        [
            *PY,
            "run",
            "joint.pd",
            "--set",
            "dt=0.01",
            "--set",
            "integrator=euler",
            "--set",
            "law=cubic",
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 1
    assert proc.stderr.count("\n") == 1 and "diverged" in proc.stderr
    info = json.loads((out / "run.json").read_text())
    assert (
        info["status"] == "diverged"
        and 0 < info["stopped_at_time"] < info["parameters"]["duration"]
    )
    _, groups = read_trace(out / "trace.rrd")
    _, _, step, values = groups["plant/qpos"]
    assert step[-1] == info["stopped_at_step"]
    assert np.all(np.isfinite(values[:-1]))
    assert not (out / "metrics.json").exists()


def test_progress_is_quiet_off_a_terminal(tmp_path):
    proc = subprocess.run(
        [*PY, "run", "joint.sine", "--duration", "0.05", "--out", str(tmp_path / "s")],
        capture_output=True,
        text=True,
        check=False,
        env={**os.environ},
    )
    assert proc.returncode == 0 and proc.stderr == ""


def test_stability_command_writes_its_report(tmp_path):
    out = tmp_path / "stab"
    proc = subprocess.run(
        [*PY, "stability", "--set", "n_sweep=5", "--out", str(out)],
        capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    report = json.loads((out / "stability.json").read_text())
    assert report["result"]["hurwitz"] is True
    assert "Hurwitz=True" in proc.stdout and (out / "popov_sG.png").is_file()


def test_bench_and_stability_reject_bad_output_and_steps(tmp_path):
    for argv, needle in (
        (["bench", "--steps", "0", "--out", str(tmp_path / "b")], "need --steps >= 1"),
        (["stability", "--out", "/proc/forbidden"], "cannot write to output directory"),
        (["bench", "nope", "--out", str(tmp_path / "b")], "unknown scenario 'nope'"),
    ):
        proc = subprocess.run([*PY, *argv], capture_output=True, text=True, check=False)
        assert proc.returncode == 2 and needle in proc.stderr, proc.stderr
        assert len(proc.stderr.strip().splitlines()) == 1


@pytest.mark.slow
def test_arm_stability_command(tmp_path):
    proc = subprocess.run(
        [*PY, "stability", "--arm", "--out", str(tmp_path / "arm")],
        capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    doc = json.loads((tmp_path / "arm" / "arm_stability.json").read_text())
    assert {"inertia_bounds", "coupled_linear"} <= set(doc)
    assert (tmp_path / "arm" / "joint_1" / "stability.json").is_file()
