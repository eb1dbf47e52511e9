"""docs/errors.md clauses 4 and 5 on the real console script: signals at any moment, and two
processes on one output directory."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from flexbed.cli import main
from flexbed.traces.trace import read_trace

FLEXBED = Path(sys.executable).with_name("flexbed")
LONG_RUN = ["run", "vts.hyst_grav", "--duration", "60"]

pytestmark = pytest.mark.skipif(not FLEXBED.exists(), reason="console script not installed")


def _start(argv: list[str]) -> tuple[subprocess.Popen, float]:
    t0 = time.monotonic()
    proc = subprocess.Popen(
        [str(FLEXBED), *argv], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    return proc, t0


def _handlers_installed(pid: int) -> bool:
    """True once the process catches SIGTERM (Python alone catches only SIGINT)."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False
    caught = int(next(ln for ln in status.splitlines() if ln.startswith("SigCgt:")).split()[1], 16)
    return bool(caught >> (signal.SIGTERM - 1) & 1)


def _signal_at(proc: subprocess.Popen, t0: float, delay: float, sig: int) -> None:
    """Send ``sig`` ``delay`` s after start, or once the handlers are in if that is later (a
    signal while the interpreter itself starts cannot be handled; see docs/errors.md)."""
    deadline = t0 + 10.0
    while not _handlers_installed(proc.pid) and time.monotonic() < deadline:
        time.sleep(0.002)
    time.sleep(max(0.0, t0 + delay - time.monotonic()))
    proc.send_signal(sig)


def _wait_for(path: Path, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while not path.exists():
        assert time.monotonic() < deadline, f"{path} never appeared"
        time.sleep(0.02)


def _wait_for_steps(trace: Path, timeout: float = 60.0) -> None:
    """Wait until the run has written its first chunk of steps (the trace file grows)."""
    _wait_for(trace, timeout)
    start, deadline = trace.stat().st_size, time.monotonic() + timeout
    while trace.stat().st_size <= start:
        assert time.monotonic() < deadline, "the run never wrote a chunk of steps"
        time.sleep(0.02)


def _one_line(stderr: str) -> str:
    lines = stderr.strip().splitlines()
    assert len(lines) == 1, stderr
    return lines[0]


EARLY = [
    (sig, delay)
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
    for delay in (0.05, 0.3)
]


@pytest.mark.parametrize(("sig", "delay"), EARLY, ids=lambda v: str(v))
def test_signal_during_start_up_says_nothing_was_written(sig, delay, tmp_path):
    out = tmp_path / "r"
    proc, t0 = _start([*LONG_RUN, "--out", str(out)])
    _signal_at(proc, t0, delay, sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + sig, err
    line = _one_line(err)
    assert f"interrupted by {signal.Signals(sig).name}" in line
    assert "nothing was written yet" in line
    assert not out.exists()


MID = [
    pytest.param(signal.SIGINT, id="SIGINT"),
    pytest.param(signal.SIGTERM, id="SIGTERM"),
    pytest.param(signal.SIGHUP, id="SIGHUP", marks=pytest.mark.slow),
]


@pytest.mark.parametrize("sig", MID)
def test_signal_mid_run_closes_the_trace_and_records_the_step(sig, tmp_path):
    out = tmp_path / "r"
    proc, _ = _start([*LONG_RUN, "--out", str(out)])
    _wait_for_steps(out / "trace.rrd")
    time.sleep(0.3)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + sig, err
    line = _one_line(err)
    info = json.loads((out / "run.json").read_text())
    assert info["status"] == "interrupted"
    assert info["error"] == f"interrupted by {signal.Signals(sig).name}"
    step = info["stopped_at_step"]
    assert 0 < step < info["steps"] and info["steps_done"] == step
    assert f"stopped at step {step}," in line and "trace.rrd and run.json" in line
    assert not (out / "metrics.json").exists()
    _, groups = read_trace(out / "trace.rrd")  # closed and readable
    _, _, steps, values = groups["plant/qpos"]
    np.testing.assert_array_equal(steps, np.arange(step + 1))
    assert np.all(np.isfinite(values))


def test_second_run_on_the_same_out_is_refused(tmp_path, capsys):
    out = tmp_path / "r"
    proc, _ = _start([*LONG_RUN, "--out", str(out)])
    try:
        _wait_for(out / "trace.rrd")
        assert main(["run", "joint.pd", "--duration", "0.01", "--out", str(out),
                     "--overwrite"]) == 2  # fmt: skip
        line = _one_line(capsys.readouterr().err)
        assert "is in use by another flexbed process" in line
    finally:
        proc.send_signal(signal.SIGTERM)
        proc.communicate(timeout=60)
    assert proc.returncode == 143
    assert json.loads((out / "run.json").read_text())["scenario"] == "vts.hyst_grav"


def test_second_campaign_on_the_same_out_is_refused(tmp_path, capsys):
    out = tmp_path / "c"
    argv = ["campaign", "vts.hyst_grav", "--samples", "4", "--workers", "1", "--no-corners",
            "--duration", "3", "--out", str(out)]  # fmt: skip
    proc, _ = _start(argv)
    try:
        _wait_for(out / "campaign.json")
        assert main(argv) == 2
        line = _one_line(capsys.readouterr().err)
        assert "is in use by another flexbed process" in line
    finally:
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=120)
    assert proc.returncode == 143, err
    line = _one_line(err)
    assert "interrupted by SIGTERM" in line and "rerun the same command to resume" in line
    rows = [json.loads(x) for x in (out / "results.jsonl").read_text().splitlines() if x]
    assert len({r["sample"] for r in rows}) == len(rows)  # no sample ran twice
