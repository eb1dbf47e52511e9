"""The robot scenarios through the CLI: run, replay --check, sweep (the default model)."""

from __future__ import annotations

import json

import numpy as np
import pytest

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


TWO_LINKS = """<mujoco>
  <worldbody>
    <body pos="0 0 1"><joint name="j1" axis="0 1 0" armature="0.05"/>
      <geom type="capsule" size="0.05" fromto="0 0 0 0.5 0 0" mass="1"/>
      <body pos="0.5 0 0"><joint name="j2" axis="0 1 0" armature="0.05"/>
        <geom type="capsule" size="0.05" fromto="0 0 0 0.5 0 0" mass="1"/></body></body>
  </worldbody>
  <actuator>{}</actuator>
</mujoco>"""


def _two_links(tmp_path, name, actuators):
    path = tmp_path / f"{name}.xml"
    path.write_text(TWO_LINKS.format(actuators))
    return path


def test_an_actuator_gain_counts_as_gear_and_a_servo_is_refused(tmp_path, capsys):
    import flexbed

    # gear 10 × gain 5 is the same torque per ctrl as gear 50 × gain 1: the same run
    motor = _two_links(
        tmp_path, "motor", '<motor joint="j1" gear="50"/><motor joint="j2" gear="50"/>'
    )
    general = _two_links(tmp_path, "general", '<general joint="j1" gear="10" gainprm="5"/>'
                         '<general joint="j2" gear="10" gainprm="5"/>')  # fmt: skip
    set_ = {"posture": "0.3,0.2", "law": "linear", "gravity": "9.81"}
    runs = [
        flexbed.run("robot.posture", {**set_, "model": str(p)}, duration=0.5, out=tmp_path / p.stem)
        for p in (motor, general)
    ]
    assert all(r.ok for r in runs)
    for s in ("sensors/link_angle_j1", "sensors/link_angle_j2", "sensors/motor_torque_j2"):
        a, b = (r[f"plant/{s}"] for r in runs)
        np.testing.assert_allclose(b, a, rtol=1e-9, atol=1e-12)
    assert runs[0].metrics["q_error_final_max"] < 1e-3  # measured 4.2e-4 rad at 0.5 s
    # a torque limit is a torque too: ctrlrange = ±limit / (gear · gain) = ±0.4 for 20 N m
    from flexbed.sim.robot_transform import load_spec, transform

    _, robot = transform(load_spec(general), None, torque_limit={"j1": 20.0, "j2": 0.0})
    np.testing.assert_allclose(robot.model.actuator_ctrlrange[0], [-0.4, 0.4], rtol=1e-15)
    assert robot.model.actuator_ctrllimited[0] and not robot.model.actuator_ctrllimited[1]
    # a position servo would read the torque command as a target angle: refused
    servo = _two_links(tmp_path, "servo", '<position joint="j1" kp="100"/><motor joint="j2"/>')
    capsys.readouterr()
    code = main(["run", "robot.posture", "--set", f"model={servo}", "--out", str(tmp_path / "s")])
    err = capsys.readouterr().err
    assert code == 2 and len(err.splitlines()) == 1, err
    assert "'motor_j1' of joint 'j1' is not a torque motor" in err


@pytest.mark.parametrize(
    "actuators, joints, message",
    [
        ('<motor joint="j1"/><motor joint="j2"/>', "j1,nope", "no joint 'nope'"),
        ('<motor joint="j1"/>', "j1,j2", "'j2' has no actuator"),
        ('<motor joint="j2"/><motor joint="j2"/>', "j2", "driven by 2 actuators"),
        ('<motor joint="j2" gear="0"/>', "j2", "gear 0"),
        ('<motor tendon="t"/>', "j2", "driven through tendon 't'"),
        ('<motor tendon="t"/>', "", "no actuated hinge"),
        ('<motor joint="missing"/>', "", "MuJoCo cannot compile"),
        ('<motor joint="j2" gear="1"/>', "j2", "'j2' is a slide joint"),
        ('<motor joint="j2" gear="-10"/>', "j2", "has gear × gain = -10; the robot"),
    ],
)
def test_every_refusal_is_exit_2_and_one_line(tmp_path, capsys, actuators, joints, message):
    tendon = '<tendon><fixed name="t"><joint joint="j1" coef="1"/><joint joint="j2" coef="1"/>'
    xml = TWO_LINKS.format(actuators).replace(
        "</worldbody>", f"</worldbody>{tendon}</fixed></tendon>"
    )
    if "slide" in message:
        xml = xml.replace('<joint name="j2"', '<joint name="j2" type="slide"')
    path = tmp_path / "robot.xml"
    path.write_text(xml)
    args = ["run", "robot.posture", "--set", f"model={path}", "--out", str(tmp_path / "r")]
    code = main(args + (["--set", f"joints={joints}"] if joints else []))
    err = capsys.readouterr().err
    assert code == 2 and len(err.splitlines()) == 1 and message in err, err
