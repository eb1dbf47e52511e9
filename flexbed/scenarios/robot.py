"""Any MJCF robot with flexible, hysteretic joints: ``robot.posture`` and ``robot.track``.

The model (``model=PATH.xml``, default ``mjcf/arm3``) is made compliant by
:mod:`flexbed.sim.robot_transform` on the selected joints (``joints=a,b,…``, default every
hinge driven by exactly one actuator). Each joint gets a torsion law, a motor inertia and a
motor friction from ``actuators=FILE.toml`` (:mod:`flexbed.scenarios.robot_actuators`) or from the
**default rule**, scaled to the robot from its own mass matrix at the start posture:

* link inertia ``H_j = M_jj(q_start) − armature_j`` (every other joint held);
* motor side ``J_j = max(armature_j, H_j / 2)`` (the model's reflected rotor inertia, at least
  the VTS paper's ratio J/H = 1/2); motor friction ``B_j`` = the joint's damping;
* stiffness from a locked-rotor natural frequency ``f_lr`` (``locked_rotor_hz``, assumed 20 Hz,
  typical of harmonic-drive arms): ``k_j = H_j (2π f_lr)²``; cubic term ``p = 0``; Coulomb limit
  ``c_j = k_j · coulomb_torsion`` (the stuck torsion it can hide, 2e-4 rad); ``k_stick = 1000 k``;
  transmission damping ``D_j = 2 ζ_t √(k_j H_j)``, ζ_t = ``joint_damping_ratio``;
* PD on the motor side, stiffness a fraction of the joint's (with torsion feedback the loop
  acts on the link through the spring, so Kp must stay below k): ``Kp_j = kp_ratio · k_j``,
  damped for the inertia ``J_j + H_j``: ``Kd_j = 2 ζ √(Kp_j (J_j + H_j))``; observer gain
  ``L_j = observer_ratio · ω_c,j`` with ``ω_c,j = √(Kp_j / (J_j + H_j))``.

Controller: :func:`controllers.robot.robot_controller` (PD + torsion feedback ``none | vts |
encoder`` per joint) with the link-side feed-forward from the rigid model: the holding torque
(gravity, MuJoCo's bias forces) at the target for ``robot.posture``, the rigid inverse dynamics
along the reference for ``robot.track``.

Start: at rest at ``start`` (default the model's ``qpos0``) in the static equilibrium of the
elastic parts, x_j = h_j⁻¹(g_j(q_start)), virgin memory; observers converged (r_j(0) = g_j).
Targets: ``robot.posture`` regulates to ``posture`` (default the model's first keyframe, else
the middle of each joint's range, 0 if unlimited); ``robot.track`` follows the C⁴ 9th-order blend
from the start to that posture in ``move_time``, then holds.

Metrics per joint: ``q_error_final_<joint>`` (link angle − reference at the end),
``peak_abs_x_<joint>``, ``x_final_<joint>``, ``settling_time_<joint>`` (``settle_band``), and
``stall_bound_<joint>`` = c_j / k_j (the torsion a stuck Coulomb element can hide from the
memoryless VTS inverse: the predicted stall), ``q_velocity_final_<joint>`` (link velocity at
the end); ``q_error_final_max`` and ``settling_time_max``
(None if a joint did not settle) over the joints; ``saturated_fraction``.

Units of the limits: the controller writes ``ctrl = τ_m / (gear · gain)`` (for mjcf/arm3 the
motor torque before the gear), so a command is clamped in ``ctrl`` units: the actuator's
``ctrlrange`` narrowed by the sensing layer's ``u_max`` [N m at the gear output] divided by
gear · gain (:func:`robot_limits`; the layer itself acts the same way, :func:`robot_sensing`).
The trace shows the commands in ``ctrl`` units with those limits, the delivered torque
``motor_torque_<joint>`` [N m] with the same limits times gear · gain, and the verdict gives
both. A joint whose actuator file drives it with its electrics (``electrics``, the default
with ``actuator = FILE``: :mod:`flexbed.scenarios.robot_actuators`) has its actuator turned
into an :class:`~flexbed.sim.actuator.ElectricDrive` in torque mode: gear 1, ``ctrl`` = the
output torque wanted [N m] (gear · gain counts as 1 for it), its ``ctrlrange`` the same torques
as before; the electrics start in the steady state that holds g_j(q_start). Targets in the
trace: every joint's link reference and the reference of each ``framepos`` sensor (the end
effector), from the rigid model's kinematics.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from functools import cached_property
from pathlib import Path
from typing import Literal

import mujoco
import numpy as np

from controllers.robot import RobotJointGains, robot_controller
from controllers.vts import TorsionInverse
from flexbed.scenarios.arm import Feedback, Law, blend9
from flexbed.scenarios.base import Metrics, Scenario, Setup, Uncertainty
from flexbed.scenarios.metrics import command_limits, saturated_fraction, time_to_band
from flexbed.scenarios.robot_actuators import (
    LAWS,
    JointActuator,
    load_actuators,
    make_law,
    sensing_of,
)
from flexbed.sim.actuator import ActuatorSpec, DrivenPlant, ElectricDrive, load_actuator
from flexbed.sim.drive_kernels import ELECTRIC_SLOTS
from flexbed.sim.models import INTEGRATORS, Integrator, require_time_step
from flexbed.sim.plant import CompliantJoint, Plant
from flexbed.sim.robot_dynamics import holding_torque, inverse_dynamics, link_inertia
from flexbed.sim.robot_sensing import PerJointSensing, joint_seed
from flexbed.sim.robot_transform import (
    FlexibleJoint,
    RobotModel,
    RobotModelError,
    compile_spec,
    load_spec,
    select_joints,
    transform,
)
from flexbed.sim.sensing import SensingLayer, SensingParams, SensorRoles
from flexbed.sim.simulation import ClosedLoop
from flexbed.sim.timing import LoopTiming
from flexbed.traces.recording import Loop2D, Trajectory
from hysteresis import Polynomial, require
from mjcf import model_path

__all__ = ["SCENARIOS", "RobotParams", "build_robot", "design", "robot_roles"]

assert Law.__args__ == LAWS  # type: ignore[attr-defined]

#: The model the scenarios use without ``model=``.
DEFAULT_MODEL = model_path("arm3")


def _floats(name: str, text: str) -> tuple[float, ...]:
    if not text.strip():
        return ()
    try:
        values = tuple(float(v) for v in text.replace(";", ",").split(","))
    except ValueError:
        raise RobotModelError(f"{name}={text!r}: write numbers separated by commas") from None
    require(all(math.isfinite(v) for v in values), f"{name}: need finite numbers")
    return values


@dataclass(frozen=True)
class RobotParams(SensingParams, LoopTiming):
    """Scenario parameters (see the module doc for the default rule).

    model: MJCF path ('' = mjcf/arm3); joints: comma-separated joint names ('' = every hinge
    with one actuator); actuators: TOML file ('' = the default rule); posture, start:
    comma-separated link angles per selected joint [rad], in the order of ``joints`` if given,
    else in model order ('' = first keyframe / qpos0).
    law: default law; stiffness_scale: the plant's k and p relative to the controller's model
    (campaigns draw it); locked_rotor_hz f_lr [Hz]; coulomb_torsion c/k [rad];
    joint_damping_ratio ζ_t; kp_ratio Kp/k; damping_ratio ζ; observer_ratio L/ω_c;
    torsion_feedback none|vts|encoder; inverse memoryless|hysteretic; gravity 'model' or g [m/s²]
    along −z; feedforward on/off; dt [s], integrator, control_every (the control period is
    control_every·dt); duration, move_time [s]; settle_band [rad].
    """

    model: str = ""
    joints: str = ""
    actuators: str = ""
    posture: str = ""
    start: str = ""
    law: Law = "hysteretic"
    locked_rotor_hz: float = 20.0
    coulomb_torsion: float = 2e-4
    joint_damping_ratio: float = 0.02
    kp_ratio: float = 0.5
    damping_ratio: float = 0.7
    observer_ratio: float = 0.5
    stiffness_scale: float = 1.0
    torsion_feedback: Feedback = "vts"
    inverse: Literal["memoryless", "hysteretic"] = "memoryless"
    gravity: str = "model"
    feedforward: bool = True
    dt: float = 1e-4
    integrator: Integrator = "rk4"
    control_every: int = 10
    duration: float = 3.0
    move_time: float = 2.0
    settle_band: float = 1e-3

    def __post_init__(self) -> None:
        self.validate_sensing()
        for name in (
            "locked_rotor_hz", "kp_ratio", "stiffness_scale", "damping_ratio",
            "observer_ratio", "duration", "move_time", "settle_band",
        ):  # fmt: skip
            v = getattr(self, name)
            require(math.isfinite(v) and v > 0, f"need {name} > 0, got {name}={v}")
        for name in ("coulomb_torsion", "joint_damping_ratio"):
            v = getattr(self, name)
            require(math.isfinite(v) and v >= 0, f"need {name} >= 0, got {name}={v}")
        require_time_step(self.dt)
        require(self.control_every >= 1, f"need control_every >= 1, got {self.control_every}")
        require(self.integrator in INTEGRATORS, f"unknown integrator {self.integrator!r}")
        if self.gravity != "model":
            require(
                len(_floats("gravity", self.gravity)) == 1,
                f"gravity={self.gravity!r}: give 'model' or one number g [m/s²] (along −z)",
            )
        _floats("posture", self.posture)
        _floats("start", self.start)

    @property
    def model_file(self) -> Path:
        return Path(self.model) if self.model else DEFAULT_MODEL

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(n.strip() for n in self.joints.split(",") if n.strip())

    @property
    def sensing_params(self) -> SensingParams:
        return SensingParams(**{f.name: getattr(self, f.name) for f in fields(SensingParams)})


@dataclass(frozen=True, eq=False)
class JointDesign:
    """One joint's plant and controller parameters after the file and the default rule."""

    name: str
    H: float
    J: float
    B: float
    law: str
    k: float
    p: float
    c: float
    k_stick: float
    D: float
    kp: float
    kd: float
    L: float

    @cached_property
    def torque_law(self):
        return make_law(self.law, self.k, self.p, self.c, self.k_stick, self.D)

    @property
    def elastic(self) -> Polynomial:
        return Polynomial(self.k, self.p)

    @property
    def hysteretic(self) -> bool:
        return self.law in ("hysteretic", "dahl")


def design(
    params: RobotParams, name: str, H: float, armature: float, damping: float, act: JointActuator
) -> JointDesign:
    """The default rule (module doc), key by key overridden by the actuators file."""
    require(H > 0, f"joint '{name}': the link inertia it moves is {H:.3g} kg m², need > 0")
    require(
        act.torque_limit is None or act.torque_limit >= 0,
        f"joint '{name}': need torque_limit >= 0 (0 = unlimited), got {act.torque_limit}",
    )
    J = act.reflected_inertia
    J = max(armature, H / 2) if J is None else J
    require(J > 0, f"joint '{name}': need a motor inertia > 0 (rotor_inertia, gear_ratio)")
    w_lr = 2 * math.pi * params.locked_rotor_hz
    k = act.k if act.k is not None else H * w_lr**2
    require(k > 0, f"joint '{name}': need k > 0, got {k}")
    p = act.p if act.p is not None else 0.0
    c = act.c if act.c is not None else k * params.coulomb_torsion
    k_stick = act.k_stick if act.k_stick is not None else 1000.0 * k
    D = act.D if act.D is not None else 2 * params.joint_damping_ratio * math.sqrt(k * H)
    B = act.motor_friction if act.motor_friction is not None else damping
    kp = params.kp_ratio * k
    wc = math.sqrt(kp / (J + H))
    kd = 2 * params.damping_ratio * (J + H) * wc
    return JointDesign(
        name, H, J, B, act.law or params.law, k, p, c, k_stick, D, kp, kd,
        params.observer_ratio * wc,
    )  # fmt: skip


def robot_roles(names: tuple[str, ...]) -> SensorRoles:
    """Every joint's sensors as the sensing layer sees them."""
    return SensorRoles(
        encoders=tuple(
            pair
            for n in names
            for pair in ((f"motor_angle_{n}", "motor"), (f"link_angle_{n}", "link"))
        ),
        velocities=tuple((f"motor_velocity_{n}", f"motor_angle_{n}") for n in names),
        torques=tuple(f"motor_torque_{n}" for n in names),
    )


@dataclass(frozen=True, eq=False)
class BuiltRobot:
    """The flexible robot, its designs, start and target (link angles of the selected joints)."""

    robot: RobotModel
    designs: tuple[JointDesign, ...]
    qpos0: np.ndarray  # a full rigid qpos at the start (other joints at the model's qpos0)
    q_start: np.ndarray
    q_target: np.ndarray
    g_start: np.ndarray
    sensing: dict  # per joint name: the actuators file's sensing keys
    #: per joint name whose motor its actuator file's electrics drive: that file
    drives: dict[str, ActuatorSpec] = field(default_factory=dict)

    @property
    def names(self) -> tuple[str, ...]:
        return self.robot.names

    def ctrl_gain(self, joint: FlexibleJoint) -> float:
        """The torque on θ per unit ``ctrl`` of ``joint``'s actuator: gear · gain
        (:func:`torque_per_ctrl`), 1 for an electric drive (its ``ctrl`` is the torque)."""
        return 1.0 if joint.name in self.drives else torque_per_ctrl(self.robot.rigid, joint)


def _per_joint(params: RobotParams, key: str, names: tuple[str, ...]) -> tuple[float, ...]:
    """``posture=`` / ``start=`` in model order: the values follow the order of ``joints=``
    when it is given (the selection itself is in model order)."""
    values = _floats(key, getattr(params, key))
    given = params.joint_names
    if not values or not given:
        return values
    if len(set(given)) != len(given):
        raise RobotModelError(f"joints={params.joints!r} names a joint twice")
    if len(values) != len(given):
        raise RobotModelError(
            f"{key} has {len(values)} values for the {len(given)} joints of joints= "
            f"({', '.join(given)})"
        )
    by_name = dict(zip(given, values, strict=True))
    return tuple(by_name[n] for n in names)


def _target(params: RobotParams, rigid: mujoco.MjModel, sel, names) -> np.ndarray:
    given = _per_joint(params, "posture", names)
    qadr = [int(rigid.jnt_qposadr[j]) for j, _ in sel]
    if given:
        if len(given) != len(sel):
            raise RobotModelError(
                f"posture has {len(given)} values for {len(sel)} joints ("
                + ", ".join(mujoco.mj_id2name(rigid, mujoco.mjtObj.mjOBJ_JOINT, j) for j, _ in sel)
                + ")"
            )
        return np.array(given)
    if rigid.nkey:
        return rigid.key_qpos[0][qadr].copy()
    return np.array([rigid.jnt_range[j].mean() if rigid.jnt_limited[j] else 0.0 for j, _ in sel])


def torque_per_ctrl(rigid: mujoco.MjModel, joint: FlexibleJoint) -> float:
    """``gear × gain``: the torque on θ per unit ``ctrl`` of the joint's actuator.

    The controller writes torques (``ctrl = τ_m / (gear · gain)``), so the actuator must be a
    torque motor: no activation dynamics, a fixed gain, no bias. A position or velocity servo
    (``<position>``, ``<velocity>``, a ``<general>`` with a bias) is refused in one line.
    """
    a = joint.actuator_id
    if (
        int(rigid.actuator_dyntype[a]) != int(mujoco.mjtDyn.mjDYN_NONE)
        or int(rigid.actuator_gaintype[a]) != int(mujoco.mjtGain.mjGAIN_FIXED)
        or int(rigid.actuator_biastype[a]) != int(mujoco.mjtBias.mjBIAS_NONE)
    ):
        raise RobotModelError(
            f"actuator '{joint.actuator}' of joint '{joint.name}' is not a torque motor (it has "
            "activation dynamics, a non-fixed gain or a bias, e.g. a position servo); the robot "
            "scenarios' controller writes torques: give the joint a <motor> actuator"
        )
    G = float(rigid.actuator_gear[a, 0]) * float(rigid.actuator_gainprm[a, 0])
    if not G > 0:
        raise RobotModelError(
            f"actuator '{joint.actuator}' of joint '{joint.name}' has gear × gain = {G:g}; the "
            "robot scenarios' controller needs it > 0 (flip the signs of gear and of the joint's "
            "axis together)"
        )
    return G


def build_robot(params: RobotParams) -> BuiltRobot:
    """Load, select, design and transform (the compiles happen here, before any callback)."""
    path = params.model_file
    spec = load_spec(path)
    spec.option.timestep = params.dt
    spec.option.integrator = INTEGRATORS[params.integrator]
    if params.gravity != "model":
        (g,) = _floats("gravity", params.gravity)
        spec.option.gravity = [0.0, 0.0, -g]
    rigid = compile_spec(spec, f"model={path}")
    if rigid.nq != rigid.njnt or rigid.nv != rigid.njnt:
        free = [
            rigid.joint(i).name or f"#{i}"
            for i in range(rigid.njnt)
            if int(rigid.jnt_type[i])
            in (int(mujoco.mjtJoint.mjJNT_FREE), int(mujoco.mjtJoint.mjJNT_BALL))
        ]
        raise RobotModelError(
            f"model={path} has free or ball joints ({', '.join(free)}); the closed loop records "
            "one coordinate per joint, so the robot scenarios take hinge and slide joints only "
            "(flexbed.sim.robot_transform.transform itself handles the model)"
        )
    sel = select_joints(rigid, params.joint_names)
    names = tuple(mujoco.mj_id2name(rigid, mujoco.mjtObj.mjOBJ_JOINT, j) for j, _ in sel)
    qadr = np.array([rigid.jnt_qposadr[j] for j, _ in sel])
    dofs = np.array([rigid.jnt_dofadr[j] for j, _ in sel])
    start = _per_joint(params, "start", names)
    if start and len(start) != len(sel):
        raise RobotModelError(f"start has {len(start)} values for {len(sel)} joints")
    qpos0 = rigid.qpos0.copy()
    if start:
        qpos0[qadr] = start
    acts = (
        load_actuators(params.actuators, names)
        if params.actuators
        else {n: JointActuator() for n in names}
    )
    H = link_inertia(rigid, qpos0, dofs)
    designs = tuple(
        design(params, n, float(H[i]), float(rigid.dof_armature[dofs[i]]),
               float(rigid.dof_damping[dofs[i]]), acts[n])
        for i, n in enumerate(names)
    )  # fmt: skip
    drives = {n: load_actuator(acts[n].drive) for n in names if acts[n].drive}
    memory = sum(d.torque_law.state_size for d in designs) + ELECTRIC_SLOTS * len(drives)
    spec, robot = transform(
        spec, names, {d.name: d.J for d in designs}, {d.name: d.B for d in designs},
        {n: a.torque_limit for n, a in acts.items() if a.torque_limit is not None}, memory,
        what=f"model={path}",
    )  # fmt: skip
    for j in robot.joints:
        torque_per_ctrl(rigid, j)
    if drives:
        robot = _driven(spec, robot, set(drives), f"model={path}")
    g_start = holding_torque(rigid, qpos0, dofs)
    return BuiltRobot(
        robot, designs, qpos0, qpos0[qadr].copy(), _target(params, rigid, sel, names),
        g_start, sensing_of(acts), drives,
    )  # fmt: skip


def _driven(spec: mujoco.MjSpec, robot: RobotModel, driven: set[str], what: str) -> RobotModel:
    """``robot`` with the actuators of the ``driven`` joints made electric drives (torque
    mode): gainprm 0, bias user (the drive's torque), gear 1, and the same torques on θ as
    before in N m: ``ctrlrange`` × gear · gain, ``forcerange`` (the actuator force before the
    gear) × gear; the joints' records say so too."""
    joints = []
    for j in robot.joints:
        if j.name not in driven:
            joints.append(j)
            continue
        G = torque_per_ctrl(robot.rigid, j)
        act = spec.actuator(j.actuator)
        gear = float(act.gear[0])
        act.gainprm[0] = 0.0
        act.biastype = mujoco.mjtBias.mjBIAS_USER
        act.gear = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        act.ctrlrange = [G * float(v) for v in act.ctrlrange]
        act.forcerange = sorted(gear * float(v) for v in act.forcerange)
        ctrlrange = None if j.ctrlrange is None else (G * j.ctrlrange[0], G * j.ctrlrange[1])
        joints.append(replace(j, gear=1.0, ctrlrange=ctrlrange))
    model = compile_spec(spec, f"{what} (electric drives)")
    return replace(robot, model=model, joints=tuple(joints))


def make_plant(built: BuiltRobot, stiffness_scale: float = 1.0) -> Plant:
    """The plant at rest at the start posture in the elastic equilibrium x = h⁻¹(g); its k and
    p are the design's times ``stiffness_scale``."""
    plant_designs = [
        replace(d, k=d.k * stiffness_scale, p=d.p * stiffness_scale) for d in built.designs
    ]
    x0 = np.array(
        [float(d.elastic.inverse(g)) for d, g in zip(plant_designs, built.g_start, strict=True)]
    )
    joints = [CompliantJoint(f"torsion_{d.name}", d.torque_law) for d in plant_designs]
    qpos = built.robot.flexible_qpos(built.qpos0, x0)
    if not built.drives:
        plant = Plant(built.robot.model, joints)
        plant.reset(qpos=qpos)
        return plant
    driven = [(j, g) for j, g in zip(built.robot.joints, built.g_start, strict=True)
              if j.name in built.drives]  # fmt: skip
    plant = DrivenPlant(
        built.robot.model, joints,
        [ElectricDrive(j.actuator, built.drives[j.name]) for j, _ in driven],
    )  # fmt: skip
    plant.reset(qpos=qpos)
    plant.hold([g for _, g in driven])
    return plant


def reference(
    built: BuiltRobot, params: RobotParams, t: np.ndarray, kind: str
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Link reference ``q_r, q̇_r, q̈_r`` at times ``t`` (shape ``(n, N)``)."""
    n, N = len(t), len(built.names)
    if kind == "posture":
        return np.tile(built.q_target, (n, 1)), np.zeros((n, N)), np.zeros((n, N))
    T = params.move_time
    s, ds, dds = blend9(np.asarray(t) / T)
    dq = built.q_target - built.q_start
    return (
        built.q_start + s[:, None] * dq,
        ds[:, None] * dq / T,
        dds[:, None] * dq / T**2,
    )


def make_controller(built: BuiltRobot, params: RobotParams, kind: str):
    T = params.dt * params.control_every
    rigid = built.robot.rigid
    qadr = np.array([j.rigid_qadr for j in built.robot.joints])
    dofs = np.array([j.rigid_dadr for j in built.robot.joints])
    if kind == "posture":
        t = np.zeros(1)
    else:
        t = np.arange(math.ceil(min(params.move_time, params.duration) / T) + 2) * T
    q, qd, qdd = reference(built, params, t, kind)
    J = np.array([d.J for d in built.designs])
    B = np.array([d.B for d in built.designs])
    u_ff = inverse_dynamics(rigid, built.qpos0, qadr, dofs, q, qd, qdd, J, B)
    if not params.feedforward:
        u_ff = np.zeros_like(u_ff)
    gains = []
    for d, j, g0 in zip(built.designs, built.robot.joints, built.g_start.tolist(), strict=True):
        inverse = TorsionInverse(
            d.k, d.p, d.c if d.hysteretic else 0.0, d.k_stick,
            params.inverse if d.hysteretic else "memoryless",
        )  # fmt: skip
        G = built.ctrl_gain(j)
        gains.append(
            RobotJointGains(d.kp, d.kd, d.L, d.J, d.B, G, inverse, params.torsion_feedback, g0)
        )
    return robot_controller(
        built.names, [j.actuator for j in built.robot.joints], gains, T, u_ff, q, qd
    )


def robot_metrics(
    traj: Trajectory,
    built: BuiltRobot,
    params: RobotParams,
    kind: str,
    limits: dict[str, tuple[float, float]] | None = None,
) -> Metrics:
    t = traj.time
    q_ref, _, _ = reference(built, params, t, kind)
    out: Metrics = {}
    finals, settled = [], []
    for i, d in enumerate(built.designs):
        q = traj.channel("plant/sensors", f"link_angle_{d.name}")
        x = traj.channel("plant/sensors", f"torsion_{d.name}")
        err = q - q_ref[:, i]
        out[f"q_error_final_{d.name}"] = float(err[-1])
        out[f"peak_abs_x_{d.name}"] = float(np.max(np.abs(x)))
        out[f"x_final_{d.name}"] = float(x[-1])
        out[f"settling_time_{d.name}"] = time_to_band(t, err, params.settle_band)
        out[f"stall_bound_{d.name}"] = d.c / d.k if d.hysteretic else 0.0
        v = traj.channel("plant/sensors", f"link_velocity_{d.name}")
        out[f"q_velocity_final_{d.name}"] = float(v[-1])
        finals.append(abs(float(err[-1])))
        settled.append(out[f"settling_time_{d.name}"])
    out["q_error_final_max"] = max(finals)
    out["settling_time_max"] = None if None in settled else max(settled)  # type: ignore[type-var]
    out["saturated_fraction"] = saturated_fraction(traj, limits or {})
    return out


def robot_targets(
    traj: Trajectory, built: BuiltRobot, params: RobotParams, kind: str
) -> dict[tuple[str, str], np.ndarray]:
    """What the recorded channels should follow (``Setup.targets``): each link angle its
    reference q_r,j(t) [rad], each component of a ``framepos`` sensor (the end effector) its
    position [m] on the rigid model at the reference (the other joints at the start)."""
    q_ref, _, _ = reference(built, params, traj.time, kind)
    out = {("plant/sensors", f"link_angle_{n}"): q_ref[:, i] for i, n in enumerate(built.names)}
    rigid = built.robot.rigid
    frames = [
        i for i in range(rigid.nsensor)
        if int(rigid.sensor_type[i]) == int(mujoco.mjtSensor.mjSENS_FRAMEPOS)
        and mujoco.mj_id2name(rigid, mujoco.mjtObj.mjOBJ_SENSOR, i)
    ]  # fmt: skip
    if not frames:
        return out
    qadr = np.array([j.rigid_qadr for j in built.robot.joints])
    rows, inverse = np.unique(q_ref, axis=0, return_inverse=True)  # a posture: one row
    d = mujoco.MjData(rigid)
    pos = np.empty((len(rows), len(frames), 3))
    for k, row in enumerate(rows):
        d.qpos[:] = built.qpos0
        d.qpos[qadr] = row
        mujoco.mj_fwdPosition(rigid, d)
        mujoco.mj_sensorPos(rigid, d)
        for f, i in enumerate(frames):
            adr = int(rigid.sensor_adr[i])
            pos[k, f] = d.sensordata[adr : adr + 3]
    pos = pos[np.ravel(inverse)]
    for f, i in enumerate(frames):
        name = mujoco.mj_id2name(rigid, mujoco.mjtObj.mjOBJ_SENSOR, i)
        for c in range(3):
            out[("plant/sensors", f"{name}[{c}]")] = pos[:, f, c]
    return out


def _loops(names: tuple[str, ...]) -> tuple[Loop2D, ...]:
    return tuple(
        Loop2D(f"torque_torsion_{n}", ("plant/sensors", f"torsion_{n}"),
               ("plant/joint_torque", f"torsion_{n}"))
        for n in names
    )  # fmt: skip


def joint_sensing(params: RobotParams, built: BuiltRobot) -> tuple[SensingParams, ...]:
    """Each joint's sensing parameters (the scenario's, then the actuators file's) as the layer
    applies them to ``ctrl``: ``u_max`` [N m] and ``u_rate`` [N m/s], torques at the gear
    output as everywhere, divided by the joint's gear · gain."""
    out = []
    for name, joint in zip(built.names, built.robot.joints, strict=True):
        p = replace(params.sensing_params, **built.sensing.get(name, {}))
        p.validate_sensing()
        G = abs(built.ctrl_gain(joint))
        out.append(replace(p, u_max=p.u_max / G, u_rate=p.u_rate / G))
    return tuple(out)


def robot_limits(
    params: RobotParams, built: BuiltRobot
) -> tuple[dict[str, tuple[float, float]], dict[str, float]]:
    """``(limits, torque_per_ctrl)``: where each actuator's ``ctrl`` is clamped (its
    ``ctrlrange`` narrowed by the joint's ``u_max`` / (gear · gain), :func:`joint_sensing`) and
    the torque at the gear output per unit ``ctrl`` (gear · gain)."""
    acts = [j.actuator for j in built.robot.joints]
    caps = {a: p.u_max for a, p in zip(acts, joint_sensing(params, built), strict=True)}
    per_ctrl = {j.actuator: abs(built.ctrl_gain(j)) for j in built.robot.joints}
    return command_limits(built.robot.model, None, caps), per_ctrl


def robot_sensing(params: RobotParams, built: BuiltRobot, seed: int):
    """One layer for the robot when every joint's sensing is the same, else one per joint
    (:mod:`flexbed.sim.robot_sensing`); the scenario's sensing parameters, then the file's.

    ``u_max`` [N m] and ``u_rate`` [N m/s] are torques at the gear output, as everywhere; the
    layer acts on ``ctrl`` = torque / (gear · gain), so they are divided by that per joint
    (:func:`joint_sensing`).
    """
    per_joint = joint_sensing(params, built)
    if all(p == per_joint[0] for p in per_joint):
        return SensingLayer(per_joint[0], robot_roles(built.names), seed)
    return PerJointSensing(
        tuple(
            SensingLayer(p, robot_roles((n,)), joint_seed(seed, j))
            for j, (n, p) in enumerate(zip(built.names, per_joint, strict=True))
        ),
        tuple(
            tuple(
                f"{s}_{n}" for s in ("motor_angle", "motor_velocity", "motor_torque", "link_angle")
            )
            for n in built.names
        ),
        tuple(j.actuator for j in built.robot.joints),
    )


def build_setup(params: RobotParams, seed: int, kind: str) -> Setup:
    built = build_robot(params)
    plant = make_plant(built, params.stiffness_scale)
    ctl = make_controller(built, params, kind)
    layer = robot_sensing(params, built, seed)
    limits, per_ctrl = robot_limits(params, built)
    return Setup(
        ClosedLoop(plant, ctl, params.control_every, layer),
        params.duration,
        lambda tr: robot_metrics(tr, built, params, kind, limits),
        loops=_loops(built.names),
        targets=lambda tr: robot_targets(tr, built, params, kind),
        limits=limits,
        torque_per_command=per_ctrl,
        delivered_torque={
            j.actuator: ("plant/sensors", f"motor_torque_{j.name}") for j in built.robot.joints
        },
    )


def _sample_stiffness(seed: int) -> dict[str, str]:
    """Every joint's stiffness scaled by one factor uniform in STIFFNESS_RANGE."""
    return {"stiffness_scale": repr(float(np.random.default_rng(seed).uniform(*STIFFNESS_RANGE)))}


#: The plant's joint stiffness relative to the controller's model (campaign set, assumed).
STIFFNESS_RANGE = (0.7, 1.3)
STIFFNESS_UNCERTAINTY = Uncertainty(
    _sample_stiffness,
    {
        "soft": {"stiffness_scale": repr(STIFFNESS_RANGE[0])},
        "stiff": {"stiffness_scale": repr(STIFFNESS_RANGE[1])},
    },
    f"joint stiffness k, p scaled by one factor uniform in [{STIFFNESS_RANGE[0]}, "
    f"{STIFFNESS_RANGE[1]}]; the controller keeps the nominal joint model",
)

_DESCRIPTION = (
    "{what} on any MJCF robot (model=PATH.xml, default mjcf/arm3) whose actuated hinges are made "
    "compliant (joints=, actuators=FILE.toml); PD + torsion feedback (none|vts|encoder) per "
    "joint with gravity/inverse-dynamics feed-forward from the robot's own model"
)

SCENARIOS = (
    Scenario(
        "robot.posture",
        _DESCRIPTION.format(what="Regulation to a posture (first keyframe or posture=)"),
        RobotParams(),
        lambda p, seed: build_setup(p, seed, "posture"),
        ("robot", "vts"),
        STIFFNESS_UNCERTAINTY,
    ),
    Scenario(
        "robot.track",
        _DESCRIPTION.format(what="C⁴ joint-space move to a posture, then hold"),
        RobotParams(),
        lambda p, seed: build_setup(p, seed, "track"),
        ("robot", "vts"),
        STIFFNESS_UNCERTAINTY,
    ),
)
