"""What `flexbed run` tells the user: the files, how to open the trace, why a run did not
settle, and one line (no Rerun log noise, no leftover child process) for an absent viewer."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
from helpers import run_cli_without_display

from flexbed import scenarios
from flexbed.analysis.diagnosis import not_settled
from flexbed.cli import main

PY = [sys.executable, "-m", "flexbed.cli"]


def test_run_lists_every_file_and_how_to_open_the_trace(tmp_path, capsys):
    out = tmp_path / "r"
    assert main(["run", "vts.hyst_grav", "--duration", "0.05", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    first = text.splitlines()[0]
    for name in sorted(p.name for p in out.iterdir() if p.is_file()):
        assert name in first
    assert "positions.png" in first and "trace.rrd" in first
    assert f"look at the trace: rerun {out / 'trace.rrd'}" in text


def test_a_run_that_does_not_settle_says_why(tmp_path, capsys):
    out = tmp_path / "s"
    assert main(["run", "vts.hyst_grav", "--duration", "1", "--out", str(out)]) == 0
    notes = [ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("note:")]
    assert len(notes) == 1
    assert "did not settle" in notes[0] and "sticking Coulomb term" in notes[0]
    assert "torsion_feedback=encoder" in notes[0]


def test_settled_and_open_loop_runs_say_nothing():
    assert not_settled("vts.nohyst_nograv", {}, {"settling_time_q": 0.58}, 5.0) is None
    for open_loop in ("joint.sine", "joint.excite"):
        tags = scenarios.get(open_loop).tags
        assert not_settled(open_loop, {}, {"settling_time_q": None}, 2.0, tags) is None
    assert not_settled("joint.pd", {}, {"settling_time_q": None}, 2.0) is not None
    line = not_settled("smc.fig3", {}, {"time_to_band": None, "x1_final": 0.2}, 0.5)
    assert line.startswith("link angle x1 did not settle") and "likely reason" not in line


def test_spawn_without_display_is_one_line_and_leaves_no_child(tmp_path):
    out = tmp_path / "h"
    proc = run_cli_without_display(
        "run", "joint.sine", "--duration", "0.02", "--out", str(out), "--spawn"
    )
    assert proc.returncode == 0, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "no display" in lines[0] and "headless" in lines[0]
    assert (out / "trace.rrd").stat().st_size > 0
    # in-process too: nothing was started, so there is no child to reap
    os.environ.pop("DISPLAY", None)
    os.environ.pop("WAYLAND_DISPLAY", None)
    argv = ["run", "joint.sine", "--duration", "0.02", "--out", str(out), "--spawn"]
    assert main([*argv, "--overwrite"]) == 0  # the same --out again: replaced explicitly
    try:
        assert os.waitpid(-1, os.WNOHANG) == (0, 0)
    except ChildProcessError:
        pass  # no child at all


@pytest.mark.slow  # waits out Rerun's 5 s connection timeout
def test_unreachable_viewer_prints_only_flexbeds_line(tmp_path):
    out = tmp_path / "c"
    proc = subprocess.run(
        [*PY, "run", "joint.sine", "--duration", "0.02", "--out", str(out),
         "--connect", "rerun+http://127.0.0.1:9/proxy"],
        capture_output=True, text=True, timeout=120, check=False,
        env={k: v for k, v in os.environ.items() if k != "RUST_LOG"},
    )  # fmt: skip
    assert proc.returncode == 0
    lines = proc.stderr.strip().splitlines()
    assert lines and all(ln.startswith("flexbed: warning: live viewer:") for ln in lines), lines
