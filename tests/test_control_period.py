"""The control period and the record period (flexbed.sim.timing, docs/sensing.md).

``control_period``/``record_period`` [s] become the step counts ``control_every``/
``record_every`` in one place; a period that is not a whole multiple is refused with one line;
the three backends keep the same rows bit for bit when the controller runs slower than the
physics and the trace keeps only every k-th row; the kept rows are exactly every k-th row of
the full run plus the final row; the endpoint metrics are unchanged by the decimation.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from flexbed.errors import OverrideError
from flexbed.limits import check_work
from flexbed.resolve import resolve
from flexbed.runner import build, evaluate, run_scenario
from flexbed.scenarios import names
from flexbed.sim.backends import select_loop
from flexbed.sim.timing import check_timing, steps_of
from flexbed.traces.reader import read_trace
from hysteresis import InvalidParameterError

DUR = 0.2005  # 2005 steps of 1e-4: the final step is not a multiple of the record period
CASE = "vts.hyst_nograv"
SLOW = {"control_period": "3e-4", "record_period": "1.2e-3"}  # 3 and 12 steps of dt = 1e-4


def _run(name, sets, backend, chunk=10_000, duration=DUR):
    scenario, params = resolve(name, sets, duration)
    setup = build(scenario, params, 0)
    n = check_work(setup.duration, params.dt)
    active, _ = select_loop(setup.loop, backend)
    recorder = setup.loop.new_recorder(chunk_size=chunk)
    with active.callback_installed():
        active.start()
        result = active.run(n, recorder)
    return recorder.trajectory(), result, setup.loop.loop_state()


@pytest.mark.parametrize("name", names())
def test_every_scenario_takes_both_periods_as_step_counts(name):
    _, params = resolve(name, {"dt": "1e-6", "control_period": "1e-4", "record_period": "1e-3"})
    # 1e-4 / 1e-6 is 99.99999999999999 in binary: accepted within the relative tolerance
    assert (params.control_every, params.record_every) == (100, 1000)


def test_the_defaults_are_todays_behaviour():
    assert resolve(CASE)[1].record_every == 1 and resolve(CASE)[1].control_every == 1
    assert resolve("arm.regulate")[1].control_every == 10  # the arm's own default stays
    assert resolve(CASE, {"record_period": "1e-4"})[1].record_every == 1


@pytest.mark.parametrize(
    ("sets", "words"),
    [
        ({"control_period": "1.5e-4"}, ("control_period=0.00015", "dt=0.0001", "multiple")),
        ({"control_period": "5e-5"}, ("control_period=5e-05", "dt=0.0001")),
        ({"dt": "1e-5", "record_period": "1.05e-4"}, ("record_period=0.000105", "dt=1e-05")),
        (SLOW | {"record_period": "4e-4"}, ("record_period=0.0004", "control period 0.0003")),
        ({"control_period": "2e-4", "control_every": "3"}, ("control_every=3", "only one")),
        ({"control_period": "fast"}, ("control_period", "number")),
    ],
)
def test_a_period_that_is_not_a_whole_multiple_is_refused_in_one_line(sets, words):
    with pytest.raises(OverrideError) as exc:
        resolve(CASE, sets)
    text = str(exc.value)
    assert "\n" not in text
    for word in words:
        assert word in text, text


def test_the_step_counts_are_checked_too():
    with pytest.raises(InvalidParameterError, match="whole multiple of control_every=3"):
        check_timing(3, 4)
    check_timing(3, 1)  # every step: always allowed
    with pytest.raises(InvalidParameterError, match="record_every >= 1"):
        check_timing(1, 0)
    with pytest.raises(InvalidParameterError, match="not a whole multiple of control_every"):
        evaluate(CASE, {"control_every": "3", "record_every": "4"}, duration=0.01)
    assert steps_of(3e-4, 1e-4, "control_period") == 3


def test_the_cli_refuses_a_non_multiple_with_exit_2_and_one_line(tmp_path):
    from helpers import run_cli_without_display

    proc = run_cli_without_display(
        "run", CASE, "--duration", "0.01", "--set", "control_period=1.5e-4",
        "--out", str(tmp_path / "r"),
    )  # fmt: skip
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "control_period=0.00015" in lines[0] and "dt=0.0001" in lines[0]


def test_the_controller_holds_its_command_over_the_control_period():
    traj = evaluate("joint.pd", {"control_period": "5e-4"}, duration=0.05).trajectory
    u = traj.channel("controller/command", "motor")
    steps = traj.step
    assert np.ptp(u) > 0
    for start in range(0, len(u) - 1, 5):  # constant between updates, k = 0, 5, 10, ...
        np.testing.assert_array_equal(u[start : start + 5], u[start])
    assert np.all(steps[np.flatnonzero(np.diff(u)) + 1] % 5 == 0)


@pytest.mark.parametrize("backend", ["hybrid", "compiled"])
@pytest.mark.parametrize("chunk", [7, 10_000])
def test_backends_keep_the_same_rows_bit_for_bit(backend, chunk):
    ref, ref_result, ref_state = _run(CASE, SLOW, "python")
    traj, result, state = _run(CASE, SLOW, backend, chunk)
    assert len(ref) == 169  # rows of steps 0, 12, ..., 2004 and the final 2005
    np.testing.assert_array_equal(traj.step, ref.step)
    np.testing.assert_array_equal(traj.time, ref.time)
    for group, values in ref.values.items():
        np.testing.assert_array_equal(traj.values[group], values, err_msg=group)
    assert result == ref_result and state.step == ref_state.step == 2005
    np.testing.assert_array_equal(state.controller, ref_state.controller)


@pytest.mark.parametrize("backend", ["python", "compiled"])
def test_the_kept_rows_are_every_kth_row_of_the_full_run(backend):
    full, _, _ = _run(CASE, {"control_period": "3e-4"}, backend)
    kept, _, _ = _run(CASE, SLOW, backend)
    rows = np.r_[np.arange(0, len(full), 12), len(full) - 1]
    np.testing.assert_array_equal(kept.step, full.step[rows])
    np.testing.assert_array_equal(kept.time, full.time[rows])
    for group, values in full.values.items():
        np.testing.assert_array_equal(kept.values[group], values[rows], err_msg=group)


def test_the_endpoint_metrics_are_exact_and_the_peaks_bounded_under_decimation():
    full = evaluate(CASE, {"control_period": "3e-4", "backend": "compiled"}, duration=DUR)
    kept = evaluate(CASE, {**SLOW, "backend": "compiled"}, duration=DUR)
    for key in ("q_final", "theta_final", "x_final", "x_hat_final", "r_final"):
        assert kept.metrics[key] == full.metrics[key], key  # the final row is kept
    for key in ("peak_abs_x", "peak_abs_tau"):  # on the kept rows: a lower bound
        assert 0.99 * full.metrics[key] <= kept.metrics[key] <= full.metrics[key], key


def test_run_json_and_the_trace_record_both_periods_and_step_counts(tmp_path):
    out = tmp_path / "run"
    run_scenario(CASE, {"dt": "1e-5", "control_period": "1e-4", "record_period": "1e-3"},
                 out=out, duration=0.0105)  # fmt: skip
    info = json.loads((out / "run.json").read_text())
    assert info["control_every"] == 10 and info["record_every"] == 100
    assert info["control_period"] == pytest.approx(1e-4, rel=1e-12)
    assert info["record_period"] == pytest.approx(1e-3, rel=1e-12)
    assert info["parameters"]["control_every"] == 10
    meta, groups = read_trace(out / "trace.rrd")
    assert meta["record_every"] == 100 and meta["control_period"] == info["control_period"]
    steps = groups["plant/qpos"][2]
    np.testing.assert_array_equal(steps, [*range(0, 1001, 100), 1050])  # and the final row


def test_the_delay_counts_control_periods():
    every, delay = 3, 2
    sets = {"delay": str(delay), "control_period": "3e-4", "record_period": "3e-4"}
    traj = evaluate("vts.hyst_grav", sets, duration=0.0501).trajectory  # 501 steps
    cmd = traj.channel("controller/command", "motor")
    applied = traj.channel("actuation/applied", "motor")
    assert np.all(traj.step % every == 0)  # one row per control period
    np.testing.assert_array_equal(applied[delay:], cmd[:-delay])  # d rows = d periods
    np.testing.assert_array_equal(applied[:delay], 0.0)


def test_replay_needs_every_control_update(tmp_path):
    from flexbed.traces.replay import ReplayError, replay_controller

    every_update = tmp_path / "a"
    run_scenario(CASE, {"control_period": "3e-4", "record_period": "3e-4"}, out=every_update,
                 duration=0.05)  # fmt: skip
    deviations, _ = replay_controller(every_update / "trace.rrd")
    assert deviations and all(d.ok and d.max_abs == 0.0 for d in deviations)
    sparse = tmp_path / "b"
    run_scenario(CASE, SLOW, out=sparse, duration=0.05)
    with pytest.raises(ReplayError, match="keeps one row every 12 steps"):
        replay_controller(sparse / "trace.rrd")


def test_the_trace_size_limit_counts_the_kept_rows(tmp_path):
    from flexbed.limits import TRACE_FIXED_BYTES, WorkLimitError

    limit = TRACE_FIXED_BYTES + 200_000  # far less than 1001 rows, far more than 11
    with pytest.raises(WorkLimitError, match="the trace could reach"):
        run_scenario(CASE, {}, out=tmp_path / "a", duration=0.1, max_trace_bytes=limit)
    run_scenario(CASE, {"record_period": "1e-2"}, out=tmp_path / "b", duration=0.1,
                 max_trace_bytes=limit)  # fmt: skip
    assert len(read_trace(tmp_path / "b" / "trace.rrd")[1]["plant/qpos"][2]) == 11
