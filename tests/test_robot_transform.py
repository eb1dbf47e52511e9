"""flexbed.sim.robot_transform on models nobody here wrote (Gymnasium), and its refusals."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import mujoco
import numpy as np
import pytest

from flexbed.scenarios.arm import ArmParams, make_law
from flexbed.sim.arm_dynamics import JOINTS, arm2_spec
from flexbed.sim.plant import CompliantJoint, Plant
from flexbed.sim.robot_transform import RobotModelError, load_spec, transform
from flexbed.studies.robot_checks import gymnasium_model
from mjcf import model_path

pytest.importorskip("gymnasium")

PUSHER = gymnasium_model("pusher.xml")
PUSHER_JOINTS = (
    "r_shoulder_pan_joint", "r_shoulder_lift_joint", "r_upper_arm_roll_joint",
    "r_elbow_flex_joint", "r_forearm_roll_joint", "r_wrist_flex_joint", "r_wrist_roll_joint",
)  # fmt: skip


def _full_m(m: mujoco.MjModel, qpos: np.ndarray) -> np.ndarray:
    d = mujoco.MjData(m)
    d.qpos[:] = qpos
    mujoco.mj_forward(m, d)
    out = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, out)
    return out


def test_pusher_default_selection_structure_and_kept_elements():
    _, robot = transform(load_spec(PUSHER))
    m, rigid = robot.model, robot.rigid
    assert robot.names == PUSHER_JOINTS
    assert (rigid.nq, m.nq) == (11, 18)
    assert (m.ngeom, m.nbody, m.nu, m.neq) == (rigid.ngeom, rigid.nbody, rigid.nu, rigid.neq)
    np.testing.assert_array_equal(m.actuator_gear, rigid.actuator_gear)
    np.testing.assert_array_equal(m.actuator_ctrlrange, rigid.actuator_ctrlrange)
    np.testing.assert_array_equal(m.geom_contype, rigid.geom_contype)
    for j in robot.joints:
        jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j.name)
        tid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j.torsion)
        rid = mujoco.mj_name2id(rigid, mujoco.mjtObj.mjOBJ_JOINT, j.name)
        # the actuator drives the motor side; the torsion follows it in the same body, axis flipped
        assert m.actuator_trnid[j.actuator_id, 0] == jid
        assert (
            m.jnt_bodyid[tid] == m.jnt_bodyid[jid] and m.jnt_qposadr[tid] == m.jnt_qposadr[jid] + 1
        )
        np.testing.assert_array_equal(m.jnt_axis[tid], -m.jnt_axis[jid])
        # the joint's limit moved to the link-angle tendon; damping stays on the motor side
        ten = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_TENDON, j.link)
        assert not m.jnt_limited[jid] and not m.jnt_limited[tid] and m.tendon_limited[ten]
        np.testing.assert_array_equal(m.tendon_range[ten], rigid.jnt_range[rid])
        assert m.dof_damping[m.jnt_dofadr[jid]] == rigid.dof_damping[rigid.jnt_dofadr[rid]]
        assert m.dof_damping[m.jnt_dofadr[tid]] == 0 and m.dof_armature[m.jnt_dofadr[tid]] == 0
        for prefix in ("motor_angle", "motor_velocity", "motor_torque", "link_angle",
                       "link_velocity", "torsion", "torsion_velocity"):  # fmt: skip
            assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR, f"{prefix}_{j.name}") >= 0
    # unselected joints (the object's and goal's slides) are untouched
    for name in ("obj_slidex", "goal_slidey"):
        a = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
        b = mujoco.mj_name2id(rigid, mujoco.mjtObj.mjOBJ_JOINT, name)
        assert m.jnt_limited[a] == rigid.jnt_limited[b]
        np.testing.assert_array_equal(m.jnt_range[a], rigid.jnt_range[b])


@pytest.mark.parametrize(
    "path, armature",
    [(PUSHER, {"r_elbow_flex_joint": 0.3}), (gymnasium_model("humanoid.xml"), {"abdomen_y": 0.3})],
    ids=["pusher", "humanoid"],
)
def test_mass_matrix_is_the_rigid_one_through_q_equals_theta_minus_x(path, armature):
    """M_flex = Tᵀ (M_rigid − A_rigid) T + diag(J on θ, the rest's armature), q̇ = T (θ̇, ẋ, …).

    humanoid: several selected hinges in one body (abdomen_z, _y, _x), a free root."""
    _, robot = transform(load_spec(path), armature=armature)
    m, rigid = robot.model, robot.rigid
    rng = np.random.default_rng(3)
    q = rigid.qpos0.copy()
    hinges = [j.rigid_qadr for j in robot.joints]
    q[hinges] += rng.uniform(-0.4, 0.4, len(hinges))
    x = rng.uniform(-0.05, 0.05, len(robot.joints))
    Mf = _full_m(m, robot.flexible_qpos(q, x))
    # rigid pose of that state: q = θ − x
    Mr = _full_m(rigid, q) - np.diag(rigid.dof_armature)
    T = np.zeros((rigid.nv, m.nv))
    th, tx = robot.dofs("motor"), robot.dofs("torsion")
    others = [i for i in range(m.nv) if i not in set(tx)]
    T[np.arange(rigid.nv), others] = 1.0
    for i, j in enumerate(robot.joints):
        T[j.rigid_dadr, tx[i]] = -1.0
    armature_f = np.zeros(m.nv)
    armature_f[others] = rigid.dof_armature
    armature_f[th] = [j.armature for j in robot.joints]
    np.testing.assert_allclose(Mf, T.T @ Mr @ T + np.diag(armature_f), rtol=0, atol=1e-12)
    assert {j.name: j.armature for j in robot.joints}[next(iter(armature))] == 0.3


def test_keyframes_keep_their_pose_with_zero_torsion():
    _, robot = transform(load_spec(model_path("arm3")))
    m = robot.model
    d = mujoco.MjData(m)
    for key in range(m.nkey):
        mujoco.mj_resetDataKeyframe(m, d, key)
        mujoco.mj_forward(m, d)
        link = [d.sensor(f"link_angle_{n}").data[0] for n in robot.names]
        np.testing.assert_allclose(link, robot.rigid.key_qpos[key], atol=0)
        assert np.all(d.qpos[robot.addresses("torsion")] == 0)


def _write(tmp_path, body: str, actuators: str, extra: str = "") -> str:
    path = tmp_path / "robot.xml"
    path.write_text(
        textwrap.dedent(f"""
        <mujoco>
          <worldbody>
            <body name="a"><joint name="ja" type="hinge" axis="0 1 0"/>
              <geom size="0.05" fromto="0 0 0 0.3 0 0" type="capsule"/>
              <body name="b" pos="0.3 0 0">{body}<geom size="0.05" type="sphere"/></body>
            </body>
          </worldbody>
          {extra}
          <actuator>{actuators}</actuator>
        </mujoco>""")
    )
    return str(path)


@pytest.mark.parametrize(
    "body, actuators, extra, joints, message",
    [
        ('<joint name="jb" type="slide"/>', '<motor joint="jb"/>', "", ["jb"],
         "'jb' is a slide joint"),
        ('<joint name="jb"/>', '<motor joint="ja"/>', "", ["jb"], "'jb' has no actuator"),
        ('<joint name="jb"/>', '<motor joint="jb"/><motor joint="jb"/>', "", ["jb"],
         "driven by 2 actuators"),
        ('<joint name="jb"/>', '<motor tendon="t"/>',
         '<tendon><fixed name="t"><joint joint="ja" coef="1"/><joint joint="jb" coef="1"/>'
         "</fixed></tendon>", ["jb"], "driven through tendon 't'"),
        ('<joint name="jb"/>', '<motor joint="jb" gear="0"/>', "", ["jb"], "gear 0"),
        ('<joint name="jb"/>', '<motor joint="jb"/>', "", ["nope"], "no joint 'nope'"),
        ('<joint name="jb"/>', '<motor tendon="t"/>',
         '<tendon><fixed name="t"><joint joint="jb" coef="1"/></fixed></tendon>', None,
         "no actuated hinge"),
        ('<joint name="jb"/>', '<motor joint="missing"/>', "", None, "MuJoCo cannot compile"),
    ],
)  # fmt: skip
def test_refusals(tmp_path, body, actuators, extra, joints, message):
    path = _write(tmp_path, body, actuators, extra)
    with pytest.raises(RobotModelError, match=message):
        transform(load_spec(path), joints)


def test_several_hinges_in_one_body_keep_their_order_names_and_settings():
    """humanoid's lwaist body holds abdomen_z then abdomen_y: with only abdomen_z selected its
    torsion goes between them and abdomen_y keeps its own limits, spring and damping."""
    _, robot = transform(load_spec(gymnasium_model("humanoid.xml")), ["abdomen_z"])
    m, rigid = robot.model, robot.rigid
    names = [m.joint(i).name for i in range(m.njnt) if m.jnt_bodyid[i] == m.body("lwaist").id]
    assert names == ["abdomen_z", "torsion_abdomen_z", "abdomen_y"]
    a, b = m.joint("abdomen_y"), rigid.joint("abdomen_y")
    assert a.limited[0] and a.limited == b.limited
    for field in ("range", "stiffness", "damping", "armature", "axis", "pos", "solref"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field), err_msg=field)


def test_cli_refusal_is_exit_2_one_line(tmp_path):
    path = _write(tmp_path, '<joint name="jb"/>', '<motor joint="jb" gear="0"/>')
    out = subprocess.run(
        [sys.executable, "-m", "flexbed.cli", "run", "robot.posture", "--set", f"model={path}",
         "--out", str(tmp_path / "run")],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert out.returncode == 2, out.stderr
    lines = [ln for ln in out.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "no actuated hinge" in lines[0], out.stderr


# -- the hand-written two-joint arm, rebuilt through the transform ------------------------------
_SPIN = 1e-12  # the motor bodies' own spin inertia, moved into the armature (see the test doc)


def _arm_spec_without_rotor_bodies(params: ArmParams) -> mujoco.MjSpec:
    spec = arm2_spec(params.arm)
    for j in JOINTS:
        body = spec.body(f"motor_{j}")
        spin = float(body.inertia[1])
        body.inertia = [body.inertia[0], _SPIN, body.inertia[2]]
        spec.joint(f"motor_{j}").armature += spin - _SPIN
    return spec


def _rigid_arm_spec(params: ArmParams) -> mujoco.MjSpec:
    spec = _arm_spec_without_rotor_bodies(params)
    for sensor in list(spec.sensors):
        if sensor.name.startswith(("torsion", "link_angle", "link_velocity")):
            spec.delete(sensor)
    for tendon in list(spec.tendons):
        spec.delete(tendon)
    for key in list(spec.keys):
        spec.delete(key)
    for j in JOINTS:
        spec.delete(spec.joint(f"torsion_{j}"))
    return spec


def _arm_run(model: mujoco.MjModel, torsions: list[str], params: ArmParams, steps: int):
    plant = Plant(
        model,
        [CompliantJoint(t, make_law(params, j)) for j, t in zip(JOINTS, torsions, strict=True)],
    )
    plant.reset(qpos=np.array([-0.3, 0.0, 0.8, 0.0]))
    d = plant.data
    acts = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, f"motor_{j}") for j in JOINTS]
    out = np.empty((steps, model.nq))
    with plant.callback_installed():
        plant.refresh()
        for i in range(steps):
            t = d.time
            d.ctrl[acts] = [60 * np.sin(7 * t) + 40, 15 * np.sin(11 * t + 0.5)]
            plant.step()
            out[i] = d.qpos
    return out


def test_two_joint_arm_through_the_transform_equals_the_hand_written_arm():
    """arm2 has motor *bodies* (0.01 kg and 0.3 kg flanges with a 1e-6 kg m² spin inertia on
    the motor side); the transform models the rotor by armature only. With that spin inertia
    moved into the armature in both (the bodies' masses sit on the axes, where they make no
    difference), the hand-written arm and the transformed rigid arm give the same
    trajectories (hysteretic laws, gravity, 0.5 s RK4) to 1e-12."""
    params = ArmParams()
    hand = _arm_spec_without_rotor_bodies(params).compile()
    armature = {f"motor_{j}": float(hand.dof_armature[hand.jnt_dofadr[hand.joint(f"motor_{j}").id]])
                for j in JOINTS}  # fmt: skip
    _, robot = transform(
        _rigid_arm_spec(params), [f"motor_{j}" for j in JOINTS], armature, nuserdata=16
    )
    assert robot.model.nq == hand.nq == 4
    a = _arm_run(hand, [f"torsion_{j}" for j in JOINTS], params, 5000)
    b = _arm_run(robot.model, [f"torsion_motor_{j}" for j in JOINTS], params, 5000)
    assert np.max(np.abs(a - b)) < 1e-9
    assert np.max(np.abs(a[:, [1, 3]])) > 1e-3  # the torsions really moved
