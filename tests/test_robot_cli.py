"""The robot scenarios through the CLI: run, replay --check, sweep (the default model)."""

from __future__ import annotations

import json

import numpy as np

from flexbed.cli import main


def test_run_then_replay_check(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "robot.track", "--duration", "0.2", "--set", "backend=python",
                 "--out", str(out)]) == 0  # fmt: skip
    metrics = json.loads((out / "metrics.json").read_text())
    assert set(metrics) >= {"q_error_final_shoulder", "peak_abs_x_elbow", "q_error_final_max"}
    capsys.readouterr()
    assert main(["replay", str(out / "trace.rrd"), "--check"]) == 0
    assert "within tolerance" in capsys.readouterr().out
    # the robot in 3D: every moving body's pose and its geoms (arm3's capsules and cylinders)
    from rerun.chunk import RrdReader

    entities = {c.entity_path for c in RrdReader(out / "trace.rrd").stream().to_chunks()}
    bodies = {"/world/turret", "/world/upper_arm", "/world/forearm", "/world/hand"}
    assert bodies <= entities
    assert {"/world/upper_arm/upper_arm", "/world/forearm/forearm"} <= entities


def test_sweep_over_the_torsion_feedback(tmp_path, capsys):
    out = tmp_path / "sweep"
    code = main(["sweep", "robot.posture", "--grid", "torsion_feedback=none,vts",
                 "--duration", "0.5", "--workers", "1", "--metrics", "q_error_final_max",
                 "--out", str(out)])  # fmt: skip
    assert code == 0, capsys.readouterr()
    rows = [json.loads(line) for line in (out / "results.jsonl").read_text().splitlines()]
    err = {r["overrides"]["torsion_feedback"]: r["metrics"]["q_error_final_max"] for r in rows}
    assert err["vts"] < 0.2 * err["none"]  # measured 1.4e-4 against 2.0e-3 rad


def test_a_floating_base_is_refused_by_the_scenarios_in_one_line(tmp_path, capsys):
    from flexbed.studies.robot_checks import gymnasium_model

    path = gymnasium_model("humanoid.xml")
    code = main(["run", "robot.posture", "--set", f"model={path}", "--out", str(tmp_path / "r")])
    err = capsys.readouterr().err
    assert code == 2 and len(err.splitlines()) == 1 and "free or ball joints (root)" in err


def make_joint_pd(params, plant):
    """A plug-in: a plain motor PD on every joint, reading the per-joint sensors by name."""
    from controllers.base import Controller, ControlStep

    names = [s.removeprefix("torsion_") for s in plant.sensors if s.startswith("torsion_")]
    names = [n for n in names if not n.startswith("velocity_")]

    class JointPD(Controller):
        sensors = tuple(f"{s}_{n}" for n in names for s in ("motor_angle", "motor_velocity"))
        actuators = tuple(f"motor_{n}" for n in names)

        def initial_state(self, y0):
            return np.zeros(0)

        def step(self, t, y, state):
            theta, omega = y[0::2], y[1::2]
            return ControlStep(0.01 * (0.5 - theta) - 0.002 * omega, state, np.zeros(0))

    return JointPD()


def test_a_plug_in_controller_reads_the_per_joint_sensors_by_name(tmp_path):
    import flexbed

    r = flexbed.run("robot.posture", {"torsion_feedback": "none"}, controller=make_joint_pd,
                    duration=0.2, out=tmp_path / "plug")  # fmt: skip
    assert r.ok, r
    theta, omega = r["plant/sensors/motor_angle_elbow"], r["plant/sensors/motor_velocity_elbow"]
    u = r["controller/command/motor_elbow"]
    np.testing.assert_allclose(u[::10], (0.01 * (0.5 - theta) - 0.002 * omega)[::10], rtol=1e-12)
