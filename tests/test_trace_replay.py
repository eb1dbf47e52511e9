"""Rerun traces as the record of a run: round trip, replay, resimulation, diff, bad files."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from flexbed.runner import run_scenario
from flexbed.traces.trace import TraceWriter, read_trace

PY = [sys.executable, "-m", "flexbed.cli"]


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    out = tmp_path_factory.mktemp("rec") / "run"
    result = run_scenario("vts.hyst_grav", {}, out=out, duration=0.5, chunk_size=1500)
    return out / "trace.rrd", result


def _cli(*argv, cwd=None):
    return subprocess.run([*PY, *argv], capture_output=True, text=True, check=False, cwd=cwd)


def test_every_float_channel_round_trips_exactly(recorded):
    path, result = recorded
    meta, groups = read_trace(path)
    traj = result.trajectory
    assert meta["parameters"]["law"] == "hysteretic"
    for group, names in traj.groups.items():
        if group == "plant/body_pose":
            continue  # drawn as float32 transforms; derived from plant/qpos
        rec_names, _, steps, values = groups[group]
        assert rec_names == names
        np.testing.assert_array_equal(steps, traj.step)
        np.testing.assert_array_equal(values, traj.values[group])  # bit-exact float64
    np.testing.assert_array_equal(groups["plant/time"][3][:, 0], traj.time)
    t_ns = groups["plant/sensors"][1]
    np.testing.assert_array_equal(t_ns, np.round(traj.time * 1e9).astype(np.int64))


def test_replay_check_passes_then_fails_for_a_changed_gain(recorded):
    path, _ = recorded
    ok = _cli("replay", str(path), "--check")
    assert ok.returncode == 0, ok.stdout + ok.stderr
    assert "within tolerance" in ok.stdout
    bad = _cli("replay", str(path), "--check", "--set", "kp=10010")
    assert bad.returncode == 1
    assert "controller/command/motor" in bad.stdout and "NO" in bad.stdout
    # Without --check the report is printed but the exit status stays 0.
    assert _cli("replay", str(path), "--set", "kp=10010").returncode == 0


def test_resimulate_reproduces_the_recorded_trajectory(recorded, tmp_path):
    path, _ = recorded
    proc = _cli("replay", str(path), "--resimulate", "--check", "--out", str(tmp_path / "re"))
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "plant/sensors/link_angle" in proc.stdout


def test_diff_of_two_recordings(recorded, tmp_path):
    path, _ = recorded
    other = tmp_path / "h"
    run_scenario("vts.hyst_grav", {"H": "1.5"}, out=other, duration=0.5)
    same = _cli("diff", str(path), str(path), "--check")
    assert same.returncode == 0 and "within tolerance" in same.stdout
    differ = _cli("diff", str(path), str(other / "trace.rrd"), "--check")
    assert differ.returncode == 1 and "plant/sensors/link_angle" in differ.stdout


def test_bad_trace_files_exit_2_with_one_line(recorded, tmp_path):
    path, _ = recorded
    truncated = tmp_path / "cut.rrd"
    truncated.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    junk = tmp_path / "junk.rrd"
    junk.write_text("not a recording")
    foreign = tmp_path / "foreign.rrd"
    writer = TraceWriter(foreign, {"plant/sensors": ("a",)}, {"scenario": "other.scenario"})
    writer.close()
    cases = {
        truncated: "truncated or not a Rerun recording",
        junk: "truncated or not a Rerun recording",
        tmp_path / "missing.rrd": "no such trace file",
        foreign: "scenario 'other.scenario'",
    }
    for file, needle in cases.items():
        proc = _cli("replay", str(file))
        assert proc.returncode == 2, (file, proc.stderr)
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 1 and needle in lines[0], proc.stderr


def test_an_interrupted_run_leaves_a_valid_closed_trace(tmp_path):
    out = tmp_path / "ctrl-c"

    def interrupt(t, total):
        if t >= 0.2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_scenario("vts.hyst_grav", {}, out=out, progress=interrupt, chunk_size=700)
    info = json.loads((out / "run.json").read_text())
    assert info["status"] == "interrupted"
    _, groups = read_trace(out / "trace.rrd")
    steps = groups["plant/sensors"][2]
    assert steps[-1] == info["stopped_at_step"] and np.all(np.diff(steps) == 1)
    assert 0.19 < info["stopped_at_time"] < 0.3


def test_trace_has_3d_bodies_loops_and_blueprint(recorded):
    from rerun.chunk import RrdReader

    path, _ = recorded
    reader = RrdReader(path)
    entities = {c.entity_path for c in reader.stream().to_chunks()}
    assert {"/world/motor", "/world/link", "/world/link/link_rod"} <= entities
    assert {"/loops/torque_torsion", "/loops/torsion_phase"} <= entities
    assert {"/figures/positions", "/figures/observer"} <= entities
    assert len(reader.blueprints()) >= 1


def test_run_with_connect_to_nothing_still_writes_the_trace(tmp_path):
    out = tmp_path / "c"
    proc = subprocess.run(
        [
            *PY,
            "run",
            "joint.sine",
            "--duration",
            "0.05",
            "--out",
            str(out),
            "--connect",
            "rerun+http://127.0.0.1:9/proxy",
        ],
        capture_output=True,
        text=True,
        check=False,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    assert "flexbed: warning: live viewer:" in proc.stderr
    read_trace(out / "trace.rrd")
    assert "viewer_error" in json.loads((out / "run.json").read_text())


def test_a_long_run_spills_its_record_to_mapped_files_with_the_same_result(tmp_path):
    """Forcing the bounded-memory path (spill_bytes=0) changes nothing but where rows live."""
    in_memory = run_scenario("vts.hyst_grav", {}, out=tmp_path / "a", duration=0.3)
    spilled = run_scenario(
        "vts.hyst_grav", {}, out=tmp_path / "b", duration=0.3, spill_bytes=0, chunk_size=500
    )
    assert isinstance(spilled.trajectory.values["plant/sensors"], np.memmap)
    assert spilled.metrics == in_memory.metrics
    for g in in_memory.trajectory.groups:
        np.testing.assert_array_equal(spilled.trajectory.values[g], in_memory.trajectory.values[g])
    assert not (tmp_path / "b" / ".trajectory").exists()


def test_diff_check_fails_for_a_shortened_recording(recorded, tmp_path):
    path, _ = recorded
    short = tmp_path / "short"
    run_scenario("vts.hyst_grav", {}, out=short, duration=0.2)
    for a, b in ((path, short / "trace.rrd"), (short / "trace.rrd", path)):
        proc = _cli("diff", str(a), str(b), "--check")
        assert proc.returncode == 1 and "different steps" in proc.stdout


def test_recorder_does_not_duplicate_rows_when_the_sink_fails():
    from flexbed.traces.recording import Recorder

    calls = []

    def sink(chunk):
        calls.append(chunk.step.copy())
        if len(calls) == 1:
            raise KeyboardInterrupt

    rec = Recorder({"g": ("a",)}, chunk_size=4, sink=sink)
    with pytest.raises(KeyboardInterrupt):
        for k in range(4):
            rec.buffer("g")[rec.row()] = [float(k)]
            rec.commit_row(k * 0.1, k)
    rec.flush()
    traj = rec.trajectory()
    np.testing.assert_array_equal(traj.step, [0, 1, 2, 3])
    assert len(calls) == 1
