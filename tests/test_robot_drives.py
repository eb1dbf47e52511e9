"""A robot joint driven by its actuator file's electrics (``actuator = FILE``, ``electrics``):
the drive holds the start posture exactly at the steady current τ/(N k_t), delivers no more than
the peak torque N k_t i_peak, leaves an undriven joint an ideal torque motor, runs bit for bit the
same on every backend, and ``electrics = false`` keeps the model's own torque motor."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest
from test_differential import BACKENDS, _assert_same, _trajectory

from flexbed.scenarios import get
from flexbed.scenarios.robot import RobotParams, build_robot, make_plant
from flexbed.scenarios.robot_actuators import ActuatorFileError, load_actuators
from flexbed.sim.actuator import DrivenPlant, load_actuator
from flexbed.sim.plant import Plant

DRIVEN = "[joint.shoulder]\nactuator = \"tree_orange_80\"\n"
FILE = load_actuator("tree_orange_80")
N, KT, I_PEAK = FILE.gear.ratio, FILE.motor.torque_constant, FILE.motor.peak_current


def _file(tmp_path, text: str):
    path = tmp_path / "act.toml"
    path.write_text(text)
    return str(path)


def _ctrl_holding(built, plant) -> None:
    """ctrl that holds the start posture: the holding torque g_j, in each actuator's units."""
    for j, g in zip(built.robot.joints, built.g_start, strict=True):
        aid = mujoco.mj_name2id(plant.model, mujoco.mjtObj.mjOBJ_ACTUATOR, j.actuator)
        plant.data.ctrl[aid] = g / built.ctrl_gain(j)


def test_the_drive_holds_the_start_posture_at_the_steady_current(tmp_path):
    """Open loop, ctrl = g(q_start): every coordinate stays where it started (to 1e-9 rad over
    0.5 s) and the drive's current is g/(N k_t) — a wrong gear, ctrl scale or sign moves the
    arm by far more."""
    built = build_robot(RobotParams(actuators=_file(tmp_path, DRIVEN), gravity="9.81"))
    plant = make_plant(built)
    assert isinstance(plant, DrivenPlant) and list(built.drives) == ["shoulder"]
    shoulder = next(j for j in built.robot.joints if j.name == "shoulder")
    g = dict(zip(built.names, built.g_start, strict=True))["shoulder"]
    assert abs(g) > 1.0  # the shoulder carries the arm's weight
    q0 = plant.data.qpos.copy()
    (_, _, _, slot, ratio, _, _), = plant.drive_addresses()
    assert ratio == N
    _ctrl_holding(built, plant)
    with plant.callback_installed():
        for _ in range(5000):
            plant.step()
    assert np.max(np.abs(plant.data.qpos - q0)) < 1e-9
    assert plant.data.userdata[slot] == pytest.approx(g / (N * KT), rel=1e-9)
    m = plant.model
    aid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, shoulder.actuator)
    assert m.actuator_gear[aid, 0] == 1.0 and m.actuator_gainprm[aid, 0] == 0.0
    assert m.actuator_ctrlrange[aid, 1] == pytest.approx(N * KT * I_PEAK)  # N m, the peak


def test_the_delivered_torque_settles_at_the_peak(tmp_path):
    """A command far beyond the peak torque: ctrl is clamped at ±N k_t i_peak, the current
    reference at i_peak, and the current loop holds the current there (the motor_torque sensor,
    jointactuatorfrc on θ, = N k_t i). A PI loop tracking that reference while the back EMF
    rises with the accelerating rotor overshoots it briefly: 1.4 % here, bounded at 2 %."""
    built = build_robot(RobotParams(actuators=_file(tmp_path, DRIVEN), gravity="9.81"))
    plant = make_plant(built)
    _ctrl_holding(built, plant)
    shoulder = next(j for j in built.robot.joints if j.name == "shoulder")
    aid = mujoco.mj_name2id(plant.model, mujoco.mjtObj.mjOBJ_ACTUATOR, shoulder.actuator)
    sensor = plant.model.sensor("motor_torque_shoulder").adr[0]
    plant.data.ctrl[aid] = 1e6
    peak = N * KT * I_PEAK
    torques = []
    with plant.callback_installed():
        for _ in range(300):
            plant.step()
            torques.append(plant.data.sensordata[sensor])
    torques = np.array(torques)
    assert np.max(np.abs(torques)) <= 1.02 * peak
    assert np.max(np.abs(torques)) > peak  # the transient is real (a clipped torque would not)
    assert torques[-1] == pytest.approx(peak, rel=5e-3)  # held at the peak after 30 ms


def test_electrics_false_keeps_the_models_torque_motor(tmp_path):
    text = DRIVEN + "electrics = false\n"
    built = build_robot(RobotParams(actuators=_file(tmp_path, text)))
    plant = make_plant(built)
    assert type(plant) is Plant and built.drives == {}
    rigid = built.robot.rigid
    for j in built.robot.joints:
        assert plant.model.actuator_gear[j.actuator_id, 0] == rigid.actuator_gear[j.actuator_id, 0]
        assert plant.model.actuator_gainprm[j.actuator_id, 0] != 0.0


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (DRIVEN + 'electrics = "yes"\n', "electrics = 'yes'; give true or false"),
        ("[joint.elbow]\nelectrics = true\n", "electrics = true needs an actuator file"),
    ],
)
def test_bad_electrics_keys_are_one_line(tmp_path, text, message):
    with pytest.raises(ActuatorFileError, match=message) as err:
        load_actuators(_file(tmp_path, text), ("base_yaw", "shoulder", "elbow"))
    assert "\n" not in str(err.value)


def test_a_driven_robot_is_bit_identical_on_every_backend(tmp_path):
    path = _file(tmp_path, DRIVEN + "[joint.elbow]\nactuator = \"tree_lemon_50\"\n")
    scenario = get("robot.posture")
    params = dataclasses.replace(scenario.defaults, actuators=path, duration=0.05)

    def make():
        return scenario.build(params, 0).loop

    runs = [_trajectory(make(), backend, 500) for backend in BACKENDS]
    _assert_same(runs)


def test_a_torque_limit_below_the_peak_is_the_drives_clamp(tmp_path):
    """torque_limit = 20 N m (the peak is 187 N m): the drive clamps ctrl to ctrlrange = ±20
    before its electrics, as MuJoCo clamps a torque motor, so a huge command delivers 20 N m."""
    text = DRIVEN + "torque_limit = 20\n"
    built = build_robot(RobotParams(actuators=_file(tmp_path, text), gravity="9.81"))
    plant = make_plant(built)
    _ctrl_holding(built, plant)
    shoulder = next(j for j in built.robot.joints if j.name == "shoulder")
    assert shoulder.ctrlrange == (-20.0, 20.0) and shoulder.gear == 1.0  # N m, like the model
    aid = mujoco.mj_name2id(plant.model, mujoco.mjtObj.mjOBJ_ACTUATOR, shoulder.actuator)
    sensor = plant.model.sensor("motor_torque_shoulder").adr[0]
    plant.data.ctrl[aid] = 1e6
    torques = []
    with plant.callback_installed():
        for _ in range(300):
            plant.step()
            torques.append(plant.data.sensordata[sensor])
    assert torques[-1] == pytest.approx(20.0, rel=5e-3)
    assert np.max(np.abs(torques)) <= 1.02 * 20.0


def test_a_forcerange_is_rescaled_with_the_gear(tmp_path):
    """A motor-side forcerange of ±1.5 (150 N m at the joint through gear 100) stays 150 N m
    once the drive's gear is 1: the start posture is still held open loop."""
    from mjcf import model_path

    xml = model_path("arm3", "arm3.xml").read_text().replace(
        'name="motor_shoulder" joint="shoulder" gear="100"',
        'name="motor_shoulder" joint="shoulder" gear="100" forcelimited="true" '
        'forcerange="-1.5 1.5"',
    )
    (tmp_path / "arm3.xml").write_text(xml)
    (tmp_path / "scene.xml").write_text(model_path("arm3").read_text())
    params = RobotParams(model=str(tmp_path / "scene.xml"), actuators=_file(tmp_path, DRIVEN),
                         gravity="9.81")  # fmt: skip
    built = build_robot(params)
    plant = make_plant(built)
    aid = mujoco.mj_name2id(plant.model, mujoco.mjtObj.mjOBJ_ACTUATOR, "motor_shoulder")
    assert tuple(plant.model.actuator_forcerange[aid]) == (-150.0, 150.0)
    q0 = plant.data.qpos.copy()
    _ctrl_holding(built, plant)
    with plant.callback_installed():
        for _ in range(2000):
            plant.step()
    assert np.max(np.abs(plant.data.qpos - q0)) < 1e-9


def test_the_drives_motor_keys_come_from_the_file_alone(tmp_path):
    with pytest.raises(ActuatorFileError, match=r"gear_ratio = 50\.0 differs from the actuator"):
        load_actuators(_file(tmp_path, DRIVEN + "gear_ratio = 50\n"), ("shoulder",))
    ok = load_actuators(_file(tmp_path, DRIVEN + "gear_ratio = 50\nelectrics = false\n"),
                        ("shoulder",))  # fmt: skip
    assert ok["shoulder"].gear_ratio == 50 and ok["shoulder"].drive is None


def test_holding_beyond_the_current_limit_holds_the_limit(tmp_path):
    built = build_robot(RobotParams(actuators=_file(tmp_path, DRIVEN)))
    plant = make_plant(built)
    (_, _, _, slot, _, _, _), = plant.drive_addresses()
    plant.hold([1e9])
    assert plant.data.userdata[slot] == I_PEAK
    plant.hold([-1e9])
    assert plant.data.userdata[slot] == -I_PEAK
