"""The robot family's limits, saturation and notes, in consistent units.

A robot's controller writes ``ctrl`` = torque / (gear · gain) (mjcf/arm3: the motor torque
before a gear of 100), the sensing layer's ``u_max`` is a torque at the gear output. The
limits flexbed reports and draws are in ``ctrl`` units; they are checked here against
MuJoCo's own clamp, seen through the ``jointactuatorfrc`` sensor (``motor_torque_<joint>``,
gear × actuator force, N·m at the gear output). Real runs of 0.4 s (the default design
saturates in its first 0.3 s).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from flexbed.cli import main
from flexbed.runner import run_scenario

JOINTS = ("base_yaw", "shoulder", "elbow")
GEAR = 100.0  # mjcf/arm3: gear="100", <motor> gain 1
CTRLRANGE = {"base_yaw": 1.5, "shoulder": 1.5, "elbow": 0.8}  # mjcf/arm3 ctrlrange


def _at_limit(traj, limit: dict[str, float]) -> np.ndarray:
    """Rows where some joint's delivered torque sits at ± its limit [N·m at the output]."""
    hit = np.zeros(len(traj), dtype=bool)
    for j in JOINTS:
        tau = traj.channel("plant/sensors", f"motor_torque_{j}")
        hit |= np.abs(tau) >= limit[j] * (1 - 1e-12)
    return hit


def _verdict(out) -> str:
    from rerun.chunk import RrdReader

    for chunk in RrdReader(out / "trace.rrd").stream().to_chunks():
        if chunk.entity_path == "/run/verdict":
            text = chunk.to_record_batch().column("TextDocument:text")[0].as_py()
            return text[0] if isinstance(text, list) else text
    raise AssertionError("no verdict in the trace")


def test_saturated_fraction_is_what_mujoco_clamps_and_the_note_is_stored_once(tmp_path, capsys):
    out = tmp_path / "r"
    assert main(["run", "robot.posture", "--duration", "0.4", "--out", str(out)]) == 0
    printed = [ln[len("note: ") :] for ln in capsys.readouterr().out.splitlines()
               if ln.startswith("note: ")]  # fmt: skip
    info = json.loads((out / "run.json").read_text())
    metrics = json.loads((out / "metrics.json").read_text())
    frac = metrics["saturated_fraction"]
    # the command row k is applied over step k: MuJoCo's clamp shows in the sensor of row k+1
    r = run_scenario("robot.posture", {}, out=tmp_path / "again", duration=0.4)
    delivered = _at_limit(r.trajectory, {j: GEAR * CTRLRANGE[j] for j in JOINTS})[1:]
    assert 0.05 < frac == pytest.approx(float(np.mean(delivered)), abs=1e-12)
    assert r.metrics["saturated_fraction"] == frac
    # one list of notes: run.json, the console and the verdict panel say the same
    assert info["notes"] == printed and len(printed) == 1
    assert "clamped at the actuator's limit" in printed[0]
    verdict = _verdict(out)
    assert f"**note**: {printed[0]}" in verdict and verdict.startswith("# ⚠ robot.posture: ok")


def test_u_max_is_a_torque_at_the_gear_output_in_the_limits_too(tmp_path):
    """u_max = 50 N·m: the layer clamps ctrl at 50 / 100 = 0.5, MuJoCo delivers at most 50 N·m,
    and the reported limits are that (not the ctrlrange ±1.5 = 150 N·m)."""
    r = run_scenario("robot.posture", {"u_max": "50"}, out=tmp_path / "u", duration=0.4)
    peak = {j: float(np.max(np.abs(r.trajectory.channel("plant/sensors", f"motor_torque_{j}"))))
            for j in JOINTS}  # fmt: skip
    assert all(p == pytest.approx(50.0, rel=1e-12) for p in peak.values()), peak
    delivered = _at_limit(r.trajectory, dict.fromkeys(JOINTS, 50.0))[1:]
    assert r.metrics["saturated_fraction"] == pytest.approx(float(np.mean(delivered)), abs=1e-12)
    verdict = _verdict(r.out)
    for j in JOINTS:
        assert f"motor_{j}: ctrl ∈ [-0.5, 0.5] = [-50, 50] N·m at the gear output" in verdict


def test_settled_line_and_the_motor_pd_reason():
    from flexbed.analysis.diagnosis import not_settled, settled_line

    metrics = {"settling_time_max": 0.0, "q_error_final_max": 1e-5}
    assert "stayed in its band from the start" in settled_line(metrics, [])
    assert "settled at t = 0.39 s" in settled_line({"settling_time_max": 0.39}, [])
    line = not_settled("robot.track", {"settle_band": 0.002}, {"settling_time_max": None,
                       "q_error_final_max": 0.01}, 3.0)  # fmt: skip
    assert line.startswith("every joint's link angle did not settle within settle_band = 0.002")
    # joint.pd is a motor PD without torsion feedback: the sticking joint's torsion stays
    pd = not_settled("joint.pd", {"law": "hysteretic"}, {"settling_time_q": None}, 2.0)
    assert "without torsion feedback the motor PD leaves the link" in pd


def test_a_robot_that_stalls_names_the_joints_and_the_stall_bound(tmp_path):
    """coulomb_torsion = 5e-3: every joint's stall bound c/k (5e-3 rad) exceeds the settle band
    (1e-3 rad). The note names the joints that did not settle (not "every joint"), where they
    ended and why: each stopped within its bound, which the VTS estimate cannot see; the advice
    it gives, torsion feedback from the encoder, settles every joint (checked here too)."""
    from flexbed.analysis.diagnosis import unsettled_joints

    sets = {"coulomb_torsion": "5e-3"}
    r = run_scenario("robot.posture", sets, out=tmp_path / "vts")
    m = r.metrics
    stuck = unsettled_joints(m)
    assert stuck and set(stuck) < set(JOINTS)  # some joints settle, some do not
    (line,) = [n for n in json.loads((tmp_path / "vts" / "run.json").read_text())["notes"]
               if "did not settle" in n]  # fmt: skip
    assert line.startswith("the link angle of " + ", ".join(stuck) + " did not settle")
    for j in stuck:
        assert abs(m[f"q_error_final_{j}"]) <= m[f"stall_bound_{j}"]
        assert f"{j} {abs(m[f'q_error_final_{j}']):.3g} ≤ {m[f'stall_bound_{j}']:.3g}" in line
    assert "VTS estimate cannot see" in line and "torsion_feedback=encoder" in line
    fixed = run_scenario("robot.posture", {**sets, "torsion_feedback": "encoder"},
                         out=tmp_path / "enc")  # fmt: skip
    assert fixed.metrics["settling_time_max"] is not None


def test_a_robot_reason_needs_a_stall_it_can_explain():
    """No stall bound covers the error and nothing saturated: no reason is made up."""
    from flexbed.analysis.diagnosis import not_settled

    m = {"settling_time_max": None, "q_error_final_max": 0.02, "settling_time_a": None,
         "q_error_final_a": 0.02, "stall_bound_a": 2e-4, "settling_time_b": 0.3,
         "q_error_final_b": 1e-5, "stall_bound_b": 2e-4, "saturated_fraction": 0.0}  # fmt: skip
    line = not_settled("robot.posture", {"torsion_feedback": "vts", "settle_band": 1e-3}, m, 3.0)
    assert line == (
        "the link angle of a did not settle within settle_band = 0.001 rad of its reference "
        "in 3 s (ends 0.02 rad from it)"
    )
    m["saturated_fraction"] = 0.2
    line = not_settled("robot.posture", {"torsion_feedback": "vts", "settle_band": 1e-3}, m, 3.0)
    assert line.endswith("likely reason: the command was clamped for 20 % of the run (below)")
    # inside its stall bound but still moving (0.5 rad/s): not a stall
    m |= {"q_error_final_a": 1e-4, "q_velocity_final_a": 0.5, "saturated_fraction": 0.0}
    line = not_settled("robot.posture", {"torsion_feedback": "vts", "settle_band": 1e-3}, m, 3.0)
    assert "likely reason" not in line
    m["q_velocity_final_a"] = 1e-6  # at rest: now it is
    line = not_settled("robot.posture", {"torsion_feedback": "vts", "settle_band": 1e-3}, m, 3.0)
    assert "a stopped at rest within the stall bound c/k (a 0.0001 ≤ 0.0002 rad)" in line
    encoder = {"torsion_feedback": "encoder", "settle_band": 1e-3}
    assert "likely reason" not in not_settled("robot.posture", encoder, m, 3.0)
