"""docs/errors.md, round 2: a full disk (an injected ``OSError`` ENOSPC) at every write, signals
after the run directory is complete, commands that leave no empty directory, and campaign
workers that stop with their campaign (a signal, ``kill -9``)."""

from __future__ import annotations

import contextlib
import errno
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from flexbed import signals
from flexbed.cli import main
from flexbed.errors import report
from flexbed.signals import Interrupted
from flexbed.traces import rundir
from flexbed.traces.replay import read_trace

RUN = ["run", "joint.pd", "--duration", "0.01"]
TESTS = Path(__file__).resolve().parent
ROOT = TESTS.parent


def _full_disk(monkeypatch, name: str, times: int = 1_000_000) -> list[str]:
    """Make :func:`flexbed.traces.rundir.write_atomic` fail with ENOSPC for ``name`` (the
    first ``times`` attempts); returns the paths it refused."""
    real = rundir.write_atomic
    refused: list[str] = []

    def write(path: Path, data: bytes) -> None:
        if Path(path).name == name and len(refused) < times:
            refused.append(str(path))
            raise OSError(errno.ENOSPC, "No space left on device", str(path))
        real(path, data)

    import flexbed.runner

    monkeypatch.setattr(rundir, "write_atomic", write)
    monkeypatch.setattr(flexbed.runner, "write_atomic", write)
    return refused


def _one_line(capsys) -> str:
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith("flexbed: "), err
    return err[0]


def test_full_disk_at_metrics_json_leaves_a_run_json_saying_so(tmp_path, monkeypatch, capsys):
    refused = _full_disk(monkeypatch, "metrics.json")
    out = tmp_path / "r"
    assert main([*RUN, "--out", str(out)]) == 1
    line = _one_line(capsys)
    assert refused and f"cannot write {out / 'metrics.json'}: No space left on device" in line
    info = json.loads((out / "run.json").read_text())
    assert info["status"] == "failed" and "metrics.json" in info["error"]
    assert not (out / "metrics.json").exists() and "metrics.json" not in info["files"]
    assert not list(out.glob(".*.tmp"))  # no temporary file left behind
    meta, groups = read_trace(out / "trace.rrd")  # the trace is closed and readable
    assert meta["scenario"] == "joint.pd" and groups


def test_full_disk_at_run_json_falls_back_to_a_short_run_json(tmp_path, monkeypatch, capsys):
    _full_disk(monkeypatch, "run.json", times=1)
    out = tmp_path / "r"
    assert main([*RUN, "--out", str(out)]) == 1
    line = _one_line(capsys)
    assert f"cannot write {out / 'run.json'}" in line and "is incomplete" in line
    info = json.loads((out / "run.json").read_text())
    assert info["status"] == "failed" and "run.json: No space left" in info["error"]
    assert not (out / "metrics.json").exists()


def test_disk_full_for_good_leaves_no_partial_file_and_says_where(tmp_path, monkeypatch, capsys):
    _full_disk(monkeypatch, "run.json")
    out = tmp_path / "r"
    assert main([*RUN, "--out", str(out)]) == 1
    assert f"cannot write {out / 'run.json'}" in _one_line(capsys)
    assert not (out / "run.json").exists() and not (out / "metrics.json").exists()
    assert not list(out.glob(".*.tmp"))


def test_trace_writer_failing_on_close_is_recorded_in_run_json(tmp_path, monkeypatch, capsys):
    from flexbed.traces.trace import TraceWriter

    real = TraceWriter.close

    def close(self) -> None:
        real(self)
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(TraceWriter, "close", close)
    out = tmp_path / "r"
    assert main([*RUN, "--out", str(out)]) == 1
    line = _one_line(capsys)
    assert "closing" in line and "trace.rrd failed" in line
    info = json.loads((out / "run.json").read_text())
    assert info["status"] == "failed" and "No space left" in info["error"]
    assert not (out / "metrics.json").exists()


def test_atomic_write_never_leaves_a_partial_file(tmp_path, monkeypatch):
    path = tmp_path / "x.json"
    rundir.write_json_atomic(path, {"a": 1})

    def no_replace(src, dst):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(rundir.os, "replace", no_replace)
    with pytest.raises(OSError) as info:
        rundir.write_json_atomic(path, {"a": 2})
    assert info.value.filename == str(path)
    assert json.loads(path.read_text()) == {"a": 1} and not list(tmp_path.glob(".*.tmp"))


def test_campaign_on_a_full_disk_says_its_rows_are_kept(tmp_path, monkeypatch, capsys):
    from flexbed.studies import campaign

    real = os.fsync
    calls = []

    def fsync(fd: int) -> None:
        calls.append(fd)
        if len(calls) == 2:  # the second row of the resume log
            raise OSError(errno.ENOSPC, "No space left on device")
        real(fd)

    monkeypatch.setattr(campaign.os, "fsync", fsync)
    out = tmp_path / "c"
    argv = ["campaign", "vts.hyst_grav", "--samples", "2", "--workers", "1", "--duration",
            "0.01", "--out", str(out)]  # fmt: skip
    assert main(argv) == 2
    line = _one_line(capsys)
    assert f"cannot write {out / 'results.jsonl'}" in line
    assert "samples finished before are kept there" in line and "resume" in line
    rows = (out / "results.jsonl").read_text().splitlines()
    assert len(rows) == 1 and json.loads(rows[0])["status"] == "ok"  # no torn line


# ----------------------------------------------------------------------------- signals
def test_a_signal_after_the_run_completed_does_not_say_nothing_was_written(tmp_path):
    from flexbed.runner import run_scenario

    with signals.handling():
        run_scenario("joint.pd", duration=0.01, out=tmp_path / "r")
        code, line = report(Interrupted(signal.SIGTERM))
    assert code == 143
    assert "nothing was written" not in line and "holds it complete (run.json ok)" in line


def test_cli_signal_while_printing_a_finished_run(tmp_path, monkeypatch, capsys):
    def interrupted(*args) -> None:
        raise Interrupted(signal.SIGTERM)

    monkeypatch.setattr("flexbed.cli._print_settling", interrupted)
    assert main([*RUN, "--out", str(tmp_path / "r")]) == 143
    line = _one_line(capsys)
    assert "interrupted by SIGTERM" in line and "run had finished" in line
    assert json.loads((tmp_path / "r" / "run.json").read_text())["status"] == "ok"


def test_bench_and_stability_interrupted_leave_no_empty_directory(tmp_path, monkeypatch, capsys):
    def interrupted(*args, **kwargs):
        raise Interrupted(signal.SIGTERM)

    monkeypatch.setattr("flexbed.studies.bench.run_bench", interrupted)
    assert main(["bench", "joint.pd", "--out", str(tmp_path / "b")]) == 143
    assert "nothing was written yet" in _one_line(capsys)
    assert not (tmp_path / "b").exists()
    monkeypatch.setattr("flexbed.analysis.stability.write_stability", interrupted)
    argv = ["stability", "--set", "points_per_decade=50", "--set", "n_sweep=3"]
    assert main([*argv, "--out", str(tmp_path / "s")]) == 143
    assert "nothing was written yet" in _one_line(capsys)
    assert not (tmp_path / "s").exists()


def test_bench_check_exits_1_when_a_target_is_missed(tmp_path, monkeypatch, capsys):
    from flexbed.studies import bench

    def fake(out_dir, names, steps, campaign, fresh):  # the report a slow backend gives
        r = {"scenario": "joint.pd", "integrator": "rk4", "bare_us": 1.0,
             "bare_clock_off_us": 1.0, "split_us": dict.fromkeys(
                 ("physics", "callback", "controller", "logging", "rerun_file"), 0.0)}
        for key, ratio in (("python", 20.0), ("hybrid", 5.0), ("compiled", 1.0)):
            r |= {f"{key}_us": ratio, f"{key}_ratio": ratio, f"{key}_ratio_clock_off": ratio}
        (out_dir / "bench.json").write_text("{}")
        return {"results": [r]}  # fmt: skip

    monkeypatch.setattr(bench, "run_bench", fake)
    assert main(["bench", "joint.pd", "--out", str(tmp_path / "b")]) == 0
    capsys.readouterr()
    assert main(["bench", "joint.pd", "--check", "--out", str(tmp_path / "b")]) == 1
    err = capsys.readouterr().err.strip()
    assert err == (
        "flexbed: error: bench --check: 1 target(s) not met: hybrid on joint.pd ×5.00 > 3.00"
    )


# ----------------------------------------------------------------------------- campaign workers
def _descendants(pid: int) -> set[int]:
    out: set[int] = set()
    todo = [pid]
    while todo:
        p = todo.pop()
        kids: list[str] = []
        for task in Path(f"/proc/{p}/task").glob("*"):  # children of every thread
            try:
                kids += (task / "children").read_text().split()
            except OSError:
                continue
        for k in map(int, kids):
            out.add(k)
            todo.append(k)
    return out


def _running_in(directory: Path) -> set[int]:
    """The live processes whose working directory is ``directory`` (a campaign started there
    and every process it spawned, whichever thread spawned it and whoever its parent is now)."""
    out = set()
    for proc in Path("/proc").glob("[0-9]*"):
        try:
            if Path(os.readlink(proc / "cwd")) == directory and _alive(int(proc.name)):
                out.add(int(proc.name))
        except OSError:
            continue
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def _blocking_campaign(tmp_path: Path) -> tuple[subprocess.Popen, set[int]]:
    """A campaign whose plug-in blocks (sleeps an hour) in its first sample; returns the
    process and its workers once a worker has been running for a while."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), str(TESTS)])}
    proc = subprocess.Popen(
        [sys.executable, "-m", "flexbed.entry", "campaign", "vts.hyst_grav", "--samples", "1",
         "--no-corners", "--workers", "1", "--duration", "0.01", "--controller",
         "plugin_faults:blocks", "--out", str(tmp_path / "c")],
        env=env, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    deadline = time.monotonic() + 120
    workers: set[int] = set()
    while time.monotonic() < deadline and proc.poll() is None:
        workers = _descendants(proc.pid)
        if workers and (tmp_path / "c" / "campaign.json").exists():
            break
        time.sleep(0.2)
    assert workers, proc.communicate(timeout=10)
    time.sleep(8.0)  # the worker imports flexbed and enters the blocking sample
    workers = _running_in(tmp_path) - {proc.pid}
    spawned = [p for p in workers if "spawn_main" in Path(f"/proc/{p}/cmdline").read_text()]
    assert spawned, "no worker process"
    return proc, workers


def _kill_all_in(directory: Path) -> list[int]:
    left = sorted(_running_in(directory))
    for p in left:  # never leave a test's processes running
        with contextlib.suppress(OSError):
            os.kill(p, signal.SIGKILL)
    return left


def _gone_within(directory: Path, seconds: float) -> bool:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline and _running_in(directory):
        time.sleep(0.1)
    return not _running_in(directory)


@pytest.mark.slow
def test_a_campaign_with_a_blocking_plugin_stops_within_seconds_of_sigterm(tmp_path):
    proc, _ = _blocking_campaign(tmp_path)
    try:
        t0 = time.monotonic()
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=30)  # not communicate(): a surviving worker holds the pipes open
        assert time.monotonic() - t0 < 20, "the campaign waited for its blocked worker"
        assert proc.returncode == 143
        assert _gone_within(tmp_path, 5), "workers outlived the stopped campaign"
        err = proc.stderr.read()
        assert "interrupted by SIGTERM" in err and "rerun the same command to resume" in err
    finally:
        _kill_all_in(tmp_path)


@pytest.mark.slow
def test_campaign_workers_exit_after_kill_9_of_the_campaign(tmp_path):
    proc, _ = _blocking_campaign(tmp_path)
    try:
        proc.kill()
        proc.wait(timeout=10)
        assert _gone_within(tmp_path, 10), "campaign workers outlived their campaign"
    finally:
        _kill_all_in(tmp_path)


def test_a_failing_verdict_panel_still_closes_the_trace(tmp_path, monkeypatch, capsys):
    """The verdict is written before the trace is closed: if it fails, the run is failed, says
    so, has no metrics, and the trace still gets its footer (a closed, readable file)."""
    import flexbed.analysis.diagnosis
    from flexbed.traces.replay import FOOTER_MAGIC

    def broken(*args, **kwargs):
        raise ValueError("no verdict")

    monkeypatch.setattr(flexbed.analysis.diagnosis, "run_outcome", broken)
    out = tmp_path / "r"
    assert main([*RUN, "--out", str(out)]) == 1
    assert "no verdict" in _one_line(capsys)
    info = json.loads((out / "run.json").read_text())
    assert info["status"] == "failed" and "verdict panel" in info["error"]
    assert info["trace_error"] == info["error"]
    assert not (out / "metrics.json").exists()
    assert FOOTER_MAGIC in (out / "trace.rrd").read_bytes()[-64:]
    meta, groups = read_trace(out / "trace.rrd")
    assert meta["scenario"] == "joint.pd" and groups


def test_a_late_failure_drawing_the_loops_is_recorded(tmp_path, monkeypatch, capsys):
    """The physics ran, then drawing the loops fails: exit 1, run.json failed with the step
    reached, no metrics.json, the trace closed and readable."""
    import flexbed.traces.writer
    from flexbed.traces.replay import FOOTER_MAGIC

    def broken(*args, **kwargs):
        raise OverflowError("int too large to convert to float")

    monkeypatch.setattr(flexbed.traces.writer, "log_loops", broken)
    out = tmp_path / "r"
    assert main([*RUN, "--out", str(out)]) == 1
    line = _one_line(capsys)
    assert "drawing the loops into trace.rrd failed" in line
    assert "trace.rrd and run.json (failed) saved" in line
    info = json.loads((out / "run.json").read_text())
    assert info["status"] == "failed" and info["stopped_at_step"] == 100
    assert not (out / "metrics.json").exists()
    assert FOOTER_MAGIC in (out / "trace.rrd").read_bytes()[-64:]
