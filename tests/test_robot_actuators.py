"""The per-joint actuators file, the default rule and the n-joint controller's gear scaling."""

from __future__ import annotations

import json

import mujoco
import numpy as np
import pytest

from controllers.arm import ArmController, JointServo, ReferenceTable
from controllers.robot import RobotJointGains, robot_controller
from controllers.vts import TorsionInverse, VTSObserver
from flexbed.analysis.identify.laws import LAWS
from flexbed.analysis.identify.report import FORMAT
from flexbed.scenarios.robot import RobotParams, build_robot, build_setup, robot_roles
from flexbed.scenarios.robot_actuators import ActuatorFileError, load_actuators
from flexbed.sim.robot_dynamics import link_inertia
from flexbed.sim.robot_sensing import PerJointSensing
from flexbed.sim.sensing import SensingLayer
from flexbed.sim.simulation import ClosedLoop
from hysteresis import InvalidParameterError

JOINTS = ("base_yaw", "shoulder", "elbow")


def _identified(tmp_path, values):
    doc = {"format": FORMAT, "law": "hysteretic",
           "scenario": {"kind": "", "overrides": LAWS["hysteretic"].scenario(values)}}  # fmt: skip
    path = tmp_path / "identified.json"
    path.write_text(json.dumps(doc))
    return path


def test_file_defaults_joint_tables_and_identified_law(tmp_path):
    _identified(tmp_path, {"k": 3.0e4, "p": 1e6, "c": 4.0, "D": 3.0, "k_stick": 2e7})
    path = tmp_path / "act.toml"
    path.write_text(
        '[default]\nlaw = "linear"\nk = 1.5e4\nrotor_inertia = 4e-5\ngear_ratio = 100\n'
        "[default.sensing]\ncounts_motor = 4096\n"
        '[joint.elbow]\nidentified = "identified.json"\nmotor_friction = 0.3\n'
        "torque_limit = 60\n"
    )
    acts = load_actuators(path, JOINTS)
    assert acts["shoulder"].law == "linear" and acts["shoulder"].k == 1.5e4
    assert acts["shoulder"].reflected_inertia == pytest.approx(0.4)
    assert acts["elbow"].law == "hysteretic" and acts["elbow"].k == 3.0e4  # the file's own wins
    assert acts["elbow"].c == 4.0 and acts["elbow"].k_stick == 2e7
    assert acts["elbow"].sensing == {"counts_motor": 4096}
    built = build_robot(RobotParams(actuators=str(path)))
    m = built.robot.model
    elbow = {d.name: d for d in built.designs}["elbow"]
    assert (elbow.law, elbow.k, elbow.p, elbow.c, elbow.D, elbow.B) == (
        "hysteretic",
        3.0e4,
        1e6,
        4.0,
        3.0,
        0.3,
    )
    jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, "elbow")
    assert m.dof_armature[m.jnt_dofadr[jid]] == pytest.approx(0.4)
    assert m.dof_damping[m.jnt_dofadr[jid]] == 0.3
    aid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, "motor_elbow")
    np.testing.assert_allclose(m.actuator_ctrlrange[aid], [-0.6, 0.6])  # 60 N m / gear 100
    setup = build_setup(RobotParams(actuators=str(path)), 0, "posture")
    assert setup.loop.sensing.params.counts_motor == 4096


@pytest.mark.parametrize(
    "text, message",
    [
        ("[default]\nstiffness = 3\n", "unknown key 'stiffness'"),
        ('[default]\nlaw = "elastic"\n', "law = 'elastic'"),
        ('[default]\nk = "big"\n', "is not a finite number"),
        ("[joint.wrist]\nk = 1\n", r"\[joint.wrist\] is not a selected joint"),
        ("[motors]\n", "unknown table"),
        ("[default\n", "not TOML"),
        ('[default]\nidentified = "nope.json"\n', "is not an identified.json"),
        ("[default.sensing]\ncounts = 3\n", "unknown key 'counts'"),
        # J = N² J_m: one of the two alone would silently fall back to the rule
        ("[default]\nrotor_inertia = 5e-5\n", r"\[joint.base_yaw\]: rotor_inertia without gear"),
        ("[joint.elbow]\ngear_ratio = 100\n", r"\[joint.elbow\]: gear_ratio without rotor"),
        ("[default]\nrotor_inertia = 0\ngear_ratio = 100\n", "need rotor_inertia > 0"),
    ],
)
def test_bad_files_are_refused_in_one_line(tmp_path, text, message):
    path = tmp_path / "act.toml"
    path.write_text(text)
    with pytest.raises(ActuatorFileError, match=message):
        load_actuators(path, JOINTS)


def test_default_rule_from_the_models_own_mass_matrix():
    built = build_robot(RobotParams())
    rigid = built.robot.rigid
    dofs = np.array([j.rigid_dadr for j in built.robot.joints])
    H = link_inertia(rigid, rigid.qpos0, dofs)
    w = 2 * np.pi * 20.0
    for d, h, arm in zip(built.designs, H, rigid.dof_armature[dofs], strict=True):
        assert d.H == h and d.J == max(arm, h / 2)
        assert d.k == pytest.approx(h * w**2) and d.c == pytest.approx(d.k * 2e-4)
        assert d.kp == pytest.approx(0.5 * d.k)
        assert d.kd == pytest.approx(2 * 0.7 * np.sqrt(d.kp * (d.J + d.H)))
    # the start is the elastic equilibrium of the holding torque: the loop starts at rest
    np.testing.assert_allclose(built.g_start[1:], [17.51085, 3.77685], rtol=1e-5)


def test_robot_controller_is_the_arm_servo_divided_by_the_gear():
    inv = TorsionInverse(2e4)
    gains = [RobotJointGains(5e3, 90.0, 20.0, 0.5, 0.1, g, inv, "vts", 3.0) for g in (1.0, 50.0)]
    ctl = robot_controller(("a", "b"), ("ma", "mb"), gains, 1e-3, [[12.0, 12.0]],
                           [[0.3, 0.3]], [[0.0, 0.0]])  # fmt: skip
    assert ctl.sensors[:3] == ("motor_angle_a", "motor_velocity_a", "motor_torque_a")
    assert ctl.actuators == ("ma", "mb")
    servo = JointServo(5e3, 90.0, VTSObserver(0.5, 20.0, 1e-3, 0.1), inv, "vts", 3.0)
    ref = ArmController((servo, servo), ReferenceTable.constant(1e-3, [12.0, 12.0], [0.3, 0.3]))
    y = np.array([0.1, 0.4, 7.0, 0.1, 0.4, 7.0])
    s0 = ref.initial_state(y)
    u_ref = ref.step(0.0, y, s0).u
    u = ctl.step(0.0, y, ctl.initial_state(y)).u
    np.testing.assert_allclose(u * [1.0, 50.0], u_ref, rtol=1e-14)
    assert u_ref[0] != 0


def _traj(loop, steps):
    rec = loop.new_recorder()
    with loop.callback_installed():
        loop.start()
        loop.run(steps, rec)
    return rec.trajectory()


def test_per_joint_layers_compose_the_existing_layer(tmp_path):
    """The same settings on every joint, as one layer per joint, give the single layer's run."""
    params = RobotParams(counts_motor=4096, delay=1, u_lag=2e-3, duration=0.1)
    single = build_setup(params, 0, "track")
    assert isinstance(single.loop.sensing, SensingLayer)
    built = build_robot(params)
    per = PerJointSensing(
        tuple(SensingLayer(single.loop.sensing.params, robot_roles((n,)), 0) for n in built.names),
        tuple(
            tuple(f"{s}_{n}" for s in ("motor_angle", "motor_velocity", "motor_torque"))
            for n in built.names
        ),
        tuple(j.actuator for j in built.robot.joints),
    )
    fresh = build_setup(params, 0, "track").loop
    loop = ClosedLoop(fresh.plant, fresh.controller, fresh.control_every, per)
    a, b = _traj(single.loop, 800), _traj(loop, 800)
    for group in a.groups:
        np.testing.assert_array_equal(a.values[group], b.values[group], err_msg=group)


def test_sensing_per_joint_from_the_file(tmp_path):
    path = tmp_path / "act.toml"
    path.write_text("[joint.elbow.sensing]\ndelay = 2\ncounts_motor = 1024\n")
    setup = build_setup(RobotParams(actuators=str(path), duration=0.05), 0, "track")
    assert isinstance(setup.loop.sensing, PerJointSensing)
    traj = _traj(setup.loop, 500)
    cmd = traj.values["controller/command"]
    applied = traj.values["actuation/applied"]
    names = traj.groups["controller/command"]
    e, s = names.index("motor_elbow"), names.index("motor_shoulder")
    np.testing.assert_array_equal(applied[:, s], cmd[:, s])  # ideal joint: applied = command
    every = setup.loop.control_every  # elbow: the command of two control periods earlier
    np.testing.assert_array_equal(applied[2 * every + 1 : 400, e], cmd[1 : 400 - 2 * every, e])
    meas = traj.values["controller/measured"]
    true = traj.values["plant/sensors"]
    mcol = traj.groups["controller/measured"].index("motor_angle_elbow")
    tcol = traj.groups["plant/sensors"].index("motor_angle_elbow")
    quantum = 2 * np.pi / 1024
    k = np.arange(0, 500, every)
    np.testing.assert_allclose(meas[k, mcol], quantum * np.round(true[k, tcol] / quantum))
    mcol = traj.groups["controller/measured"].index("motor_angle_shoulder")
    tcol = traj.groups["plant/sensors"].index("motor_angle_shoulder")
    np.testing.assert_array_equal(meas[k, mcol], true[k, tcol])


@pytest.mark.parametrize("gravity", ["", "1,2,3", "9.81;0"])
def test_gravity_is_the_models_or_one_number(gravity):
    # '1,2,3' used to run with g = 1 m/s² and '' with 9.81, without a word
    with pytest.raises(InvalidParameterError, match="give 'model' or one number"):
        RobotParams(gravity=gravity)
    assert RobotParams(gravity="3.7").gravity == "3.7"


def test_u_max_is_a_torque_at_the_gear_output():
    # arm3's gears are 100: the layer clips ctrl at u_max / 100, so the delivered torque
    # (MuJoCo's jointactuatorfrc on θ) stays within u_max and reaches it while the arm moves
    import flexbed

    r = flexbed.run("robot.posture", {"u_max": "20"}, duration=0.3)
    assert r.ok
    peaks = [np.abs(r[f"plant/sensors/motor_torque_{n}"]).max() for n in JOINTS]
    assert max(peaks) == pytest.approx(20.0, rel=1e-12)  # was 150 N m (ctrlrange × gear)


def test_an_identified_law_that_is_not_a_joint_law_is_refused(tmp_path):
    # an SMC-paper law (backlash) identified by flexbed identify: its overrides name no joint
    # law, and used to leave the joint on the default rule without a word
    values = {"slope": 2.0, "c_r": 0.1, "c_l": -0.1}
    doc = {"format": FORMAT, "law": "backlash",
           "scenario": {"kind": "", "overrides": LAWS["backlash"].scenario(values)}}  # fmt: skip
    (tmp_path / "identified.json").write_text(json.dumps(doc))
    path = tmp_path / "act.toml"
    path.write_text('[joint.elbow]\nidentified = "identified.json"\n')
    with pytest.raises(ActuatorFileError, match=r"holds a 'backlash' law .*, not a joint torsion"):
        load_actuators(path, JOINTS)


def test_posture_and_start_follow_the_order_of_joints():
    # the selection is in model order (shoulder before elbow); posture= and start= are read in
    # the order the user wrote joints=, not silently in model order
    built = build_robot(RobotParams(joints="elbow,shoulder", posture="-1.0,0.5", start="0.1,0.2"))
    assert built.names == ("shoulder", "elbow")
    np.testing.assert_array_equal(built.q_target, [0.5, -1.0])
    np.testing.assert_array_equal(built.q_start, [0.2, 0.1])
    with pytest.raises(ValueError, match="names a joint twice"):
        build_robot(RobotParams(joints="elbow,elbow", posture="1,2"))


def test_link_inertia_and_holding_torque_from_first_principles():
    """Independent of mj_fullM / mj_inverse: for a serial chain with every other joint held,
    H_j = Σ_b∈subtree(j) (aᵀ I_b a + m_b |a × (c_b − p_j)|²) and the holding torque is
    g_j = −a · Σ_b (c_b − p_j) × m_b g (world frame, axis a through the anchor p_j)."""
    built = build_robot(RobotParams())
    m = built.robot.rigid
    d = mujoco.MjData(m)
    d.qpos[:] = built.qpos0
    mujoco.mj_forward(m, d)
    dofs = np.array([j.rigid_dadr for j in built.robot.joints])
    H, g = [], []
    for j in built.robot.joints:
        jid = m.joint(j.name).id
        a, p = d.xaxis[jid], d.xanchor[jid]
        root = m.jnt_bodyid[jid]
        subtree = [b for b in range(m.nbody) if _descends(m, b, root)]
        h = t = 0.0
        for b in subtree:
            R = d.ximat[b].reshape(3, 3)
            I_world = R @ np.diag(m.body_inertia[b]) @ R.T
            r = d.xipos[b] - p
            h += a @ I_world @ a + m.body_mass[b] * np.dot(np.cross(a, r), np.cross(a, r))
            t += -a @ np.cross(r, m.body_mass[b] * m.opt.gravity)
        H.append(h)
        g.append(t)
    np.testing.assert_allclose(link_inertia(m, built.qpos0, dofs), H, rtol=1e-12)
    np.testing.assert_allclose(built.g_start, g, rtol=1e-12, atol=1e-12)
    assert abs(g[1]) > 1.0  # the stretched arm's shoulder carries gravity


def _descends(m, b: int, root: int) -> bool:
    while b > 0:
        if b == root:
            return True
        b = m.body_parentid[b]
    return False


def test_a_joint_can_name_an_actuator_file(tmp_path):
    """``actuator = FILE`` gives the joint the file's mechanics, recomputed here from the TOML
    text: J = N² J_m, B = N² b_m, torque limit N k_t i_peak, gearbox and bar in series
    k = k_g k_b/(k_g + k_b); a key of the same table overrides the file's."""
    import tomllib

    from actuators import actuator_path

    raw = tomllib.loads(actuator_path("tree_orange_80").read_text(encoding="utf-8"))
    m, g, bar = raw["motor"], raw["gear"], raw["torsion_bar"]
    N = g["ratio"]
    path = tmp_path / "act.toml"
    path.write_text(
        '[joint.shoulder]\nactuator = "tree_orange_80"\n'
        '[joint.elbow]\nactuator = "tree_orange_80"\nk = 1.0e4\n'
    )
    acts = load_actuators(path, JOINTS)
    sh = acts["shoulder"]
    assert sh.law == "linear"
    kg, kb = g["stiffness"], bar["stiffness"]
    assert sh.k == pytest.approx(kg * kb / (kg + kb))
    assert sh.reflected_inertia == pytest.approx(N**2 * m["inertia"], rel=1e-12)
    assert sh.motor_friction == pytest.approx(N**2 * m["viscous"], rel=1e-12)
    assert sh.torque_limit == pytest.approx(N * m["torque_constant"] * m["peak_current"])
    assert acts["elbow"].k == 1.0e4 and acts["elbow"].gear_ratio == N
    assert acts["base_yaw"].k is None  # the rule
    built = build_robot(RobotParams(actuators=str(path)))
    mj = built.robot.model
    design = {d.name: d for d in built.designs}["shoulder"]
    assert (design.J, design.B, design.k) == (sh.reflected_inertia, sh.motor_friction, sh.k)
    jid = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_JOINT, "shoulder")
    assert mj.dof_armature[mj.jnt_dofadr[jid]] == pytest.approx(N**2 * m["inertia"])


@pytest.mark.parametrize(
    "text, message",
    [
        ('[joint.elbow]\nactuator = "no_such_drive"\n', "no actuator file 'no_such_drive'"),
        ("[joint.elbow]\nactuator = 3\n", "is not a file name"),
    ],
)
def test_bad_actuator_file_in_a_joint_is_one_line(tmp_path, text, message):
    path = tmp_path / "act.toml"
    path.write_text(text)
    with pytest.raises(ActuatorFileError, match=message) as err:
        load_actuators(path, JOINTS)
    assert "\n" not in str(err.value)
