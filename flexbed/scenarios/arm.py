"""Two-joint flexible arm (``mjcf/arm2``): regulation against gravity and a C⁴ point-to-point move.

Plant: :func:`flexbed.sim.arm_dynamics.build_arm2` with one :class:`CompliantJoint` per joint, each
with its own torsion–torque law ``τ_j = h_j[x_j] + D_j ẋ_j`` (``law_j``). Controller:
:class:`controllers.arm.ArmController` (decentralised PD + torsion feedback per joint), with the
feed-forward table from the rigid copy's inverse dynamics for the payload the controller
*assumes* (``payload_model``), while the plant carries ``payload_mass``.

Start: at rest in the static equilibrium of ``q_start`` (x_j = h_j⁻¹(g_j(q_start)), virgin
memory there; the observer has converged, r_j(0) = g_j(q_start)). Reference:

* ``arm.regulate`` – a step to ``q_target`` at t = 0, u_ff = g(q_target);
* ``arm.p2p`` – ``q_r(t) = q_start + (q_target − q_start) s(t / move_time)`` with the 9th-order
  blend ``s(τ) = 126τ⁵ − 420τ⁶ + 540τ⁷ − 315τ⁸ + 70τ⁹`` (derivatives 1–4 vanish at both ends:
  C⁴), u_ff = rigid inverse dynamics along q_r.

Metrics: per joint ``q_final_error_j``, ``peak_abs_x_j``, ``settling_time_j`` (|q_j − q_r,j|
stays below ``settle_band`` rad), and the end-effector position error ‖p(t) − p_r(t)‖ of the
``end_effector`` framepos sensor against the forward kinematics of the reference
(``ee_error_final``, ``ee_error_max`` over the run for p2p / over the last ``hold_window`` s for
regulation, ``ee_error_rms``), plus the arm's inertia bounds ``H_min_j``, ``H_max_j`` over the
workspace and the campaign payload range.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Literal

import numpy as np

from controllers.arm import ArmController, JointServo, ReferenceTable
from controllers.vts import TorsionInverse, VTSObserver
from flexbed.scenarios.base import Metrics, Scenario, Setup, Uncertainty
from flexbed.scenarios.metrics import command_limits, saturated_fraction, time_to_band
from flexbed.scenarios.robot_actuators import make_law as joint_law
from flexbed.sim.arm_dynamics import (
    JOINTS,
    Arm2Params,
    build_arm2,
    build_rigid_arm2,
    end_effector_positions,
    feedforward_table,
    gravity_torque,
    inertia_bounds,
    motor_inertias,
)
from flexbed.sim.plant import CompliantJoint, Plant
from flexbed.sim.simulation import ClosedLoop
from flexbed.sim.timing import LoopTiming
from flexbed.traces.recording import Loop2D, Trajectory
from hysteresis import JointTorqueLaw, Polynomial, require

__all__ = [
    "PAYLOAD_RANGE",
    "SCENARIOS",
    "ArmParams",
    "blend9",
    "build_arm_setup",
    "make_arm_plant",
]

Law = Literal["linear", "cubic", "hysteretic", "dahl"]
Feedback = Literal["none", "vts", "encoder"]
JointFeedback = Literal["inherit", "none", "vts", "encoder"]

#: Payload masses the arm is specified for [kg] (campaign uncertainty set, inertia bounds).
PAYLOAD_RANGE = (0.0, 2.0)


def blend9(tau: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``s, ṡ, s̈`` (per unit τ) of the C⁴ 9th-order blend on τ ∈ [0, 1], clamped outside."""
    t = np.clip(tau, 0.0, 1.0)
    s = t**5 * (126 - 420 * t + 540 * t**2 - 315 * t**3 + 70 * t**4)
    ds = 630 * t**4 * (1 - t) ** 4
    dds = 2520 * t**3 * (1 - t) ** 3 * (1 - 2 * t)
    return s, ds, dds


@dataclass(frozen=True)
class ArmParams(Arm2Params, LoopTiming):
    """Scenario parameters (physical ones inherited from :class:`Arm2Params`).

    Per joint j: law_j (linear|cubic|hysteretic|dahl), k_j, p_j (h = k x + p x³), c_j (Coulomb
    limit of the stop / Dahl element), k_stick_j (its pre-sliding stiffness), D_j; kp_j, kd_j,
    L_j (observer gain); torsion_feedback_j overrides torsion_feedback for that joint.
    payload_model: payload the controller's feed-forward assumes. deflection_ff: motor
    reference θ_r = q_r + h⁻¹(τ_ff) (else θ_r = q_r). feedforward: rigid-model u_ff on/off.
    inverse: x̃ = h⁻¹(r) ignoring (memoryless) or tracking (hysteretic) the Coulomb term.
    q*_start, q*_target [rad]; move_time [s] (p2p); settle_band [rad]; hold_window [s].
    """

    law_1: Law = "hysteretic"
    law_2: Law = "hysteretic"
    k_1: float = 1e4
    k_2: float = 5e3
    p_1: float = 1e7
    p_2: float = 5e6
    c_1: float = 5.0
    c_2: float = 2.0
    k_stick_1: float = 1e7
    k_stick_2: float = 5e6
    D_1: float = 5.0
    D_2: float = 2.0
    kp_1: float = 1e4
    kd_1: float = 200.0
    kp_2: float = 4e3
    kd_2: float = 80.0
    L_1: float = 10.0
    L_2: float = 10.0
    torsion_feedback: Feedback = "vts"
    torsion_feedback_1: JointFeedback = "inherit"
    torsion_feedback_2: JointFeedback = "inherit"
    inverse: Literal["memoryless", "hysteretic"] = "memoryless"
    payload_model: float = 1.0
    deflection_ff: bool = False
    feedforward: bool = True
    control_every: int = 10
    #: Actuator files per joint (docs/actuators.md; "" = the arm's own motor and joint law).
    actuator_1: str = ""
    actuator_2: str = ""
    q1_start: float = -0.3
    q2_start: float = 0.8
    q1_target: float = 0.2
    q2_target: float = 0.3
    move_time: float = 1.5
    duration: float = 3.0
    settle_band: float = 1e-3
    hold_window: float = 1.0

    def __post_init__(self) -> None:
        super().__post_init__()
        for j in JOINTS:
            make_law(self, j)  # validates k, p, c, k_stick, D
            for name in ("kp", "kd", "L"):
                v = getattr(self, f"{name}_{j}")
                require(math.isfinite(v) and v >= 0, f"need {name}_{j} >= 0, got {v}")
            require(getattr(self, f"L_{j}") > 0, f"need L_{j} > 0")
        require(self.control_every >= 1, f"need control_every >= 1, got {self.control_every}")
        require(
            math.isfinite(self.payload_model) and self.payload_model >= 0,
            f"need payload_model >= 0, got {self.payload_model}",
        )
        for name in ("duration", "move_time", "settle_band", "hold_window"):
            v = getattr(self, name)
            require(math.isfinite(v) and v > 0, f"need {name} > 0, got {name}={v}")
        for name in ("q1_start", "q2_start", "q1_target", "q2_target"):
            require(math.isfinite(getattr(self, name)), f"need a finite {name}")
        if self.actuator_1 or self.actuator_2:
            actuator_values(self)  # the files exist, parse and fit the arm's joint laws

    @property
    def arm(self) -> Arm2Params:
        return Arm2Params(**{f.name: getattr(self, f.name) for f in fields(Arm2Params)})

    def elastic(self, j: int) -> Polynomial:
        """Joint j's elastic part h_j(x) = k_j x + p_j x³ (p_j = 0 for a linear law): the
        static torsion–torque map that equilibria, inverses and linearisations use."""
        p = 0.0 if getattr(self, f"law_{j}") == "linear" else getattr(self, f"p_{j}")
        return Polynomial(getattr(self, f"k_{j}"), p)

    def source(self, j: int) -> Feedback:
        own = getattr(self, f"torsion_feedback_{j}")
        return self.torsion_feedback if own == "inherit" else own

    @property
    def q_start(self) -> np.ndarray:
        return np.array([self.q1_start, self.q2_start])

    @property
    def q_target(self) -> np.ndarray:
        return np.array([self.q1_target, self.q2_target])


def make_law(params: ArmParams, j: int) -> JointTorqueLaw:
    """Joint j's law: k x + p x³ (+ stop or Dahl element of limit c) + D ẋ
    (:func:`flexbed.scenarios.robot_actuators.make_law`, the one definition)."""
    k, p, c = (getattr(params, f"{n}_{j}") for n in ("k", "p", "c"))
    ks, D, law = (getattr(params, f"{n}_{j}") for n in ("k_stick", "D", "law"))
    return joint_law(law, k, p, c, ks, D)


def make_arm_plant(params: ArmParams) -> tuple[Plant, np.ndarray]:
    """Plant at rest in the static equilibrium of ``q_start``; returns it and g(q_start)."""
    arm = params.arm
    rigid = build_rigid_arm2(arm)  # compiled before any callback is installed
    g0 = gravity_torque(rigid, params.q_start)
    x0 = np.array([float(params.elastic(j).inverse(g0[j - 1])) for j in JOINTS])
    plant = Plant(
        build_arm2(arm),
        [CompliantJoint(f"torsion_{j}", make_law(params, j)) for j in JOINTS],
    )
    q0 = params.q_start
    plant.reset(qpos=np.array([q0[0] + x0[0], x0[0], q0[1] + x0[1], x0[1]]))
    return plant, g0


def reference(
    params: ArmParams, t: np.ndarray, kind: str
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Link reference ``q_r, q̇_r, q̈_r`` at times ``t`` (shape ``(n, 2)`` each)."""
    q0, q1 = params.q_start, params.q_target
    n = len(t)
    if kind == "regulate":
        return np.tile(q1, (n, 1)), np.zeros((n, 2)), np.zeros((n, 2))
    s, ds, dds = blend9(np.asarray(t) / params.move_time)
    dq = q1 - q0
    T = params.move_time
    return (
        q0 + s[:, None] * dq,
        ds[:, None] * dq / T,
        dds[:, None] * dq / T**2,
    )


def make_table(params: ArmParams, kind: str) -> ReferenceTable:
    """Feed-forward on the control grid from the rigid copy with the *model* payload."""
    T = params.dt * params.control_every
    n = 1 if kind == "regulate" else math.ceil(params.duration / T) + 1
    t = np.arange(n) * T
    q, qd, qdd = reference(params, t, kind)
    rigid = build_rigid_arm2(replace(params.arm, payload_mass=params.payload_model))
    ff = feedforward_table(rigid, t, q, qd, qdd)
    u = ff.u if params.feedforward else np.zeros_like(ff.u)
    x_ff = np.zeros_like(q)
    xd_ff = np.zeros_like(q)
    if params.deflection_ff and params.feedforward:
        for j in JOINTS:
            h = params.elastic(j)
            x_ff[:, j - 1] = h.inverse(ff.tau[:, j - 1])
            if n > 1:
                slope = h.k + 3 * h.p * x_ff[:, j - 1] ** 2  # dh/dx at x_ff
                xd_ff[:, j - 1] = np.gradient(ff.tau[:, j - 1], T) / slope
    return ReferenceTable(T, u, q + x_ff, qd + xd_ff, x_ff)


def make_controller(params: ArmParams, kind: str, g0: np.ndarray) -> ArmController:
    T = params.dt * params.control_every
    J = motor_inertias(build_rigid_arm2(params.arm))
    servos = []
    for j in JOINTS:
        hyst = getattr(params, f"law_{j}") in ("hysteretic", "dahl")
        el = params.elastic(j)
        inverse = TorsionInverse(
            el.k,
            el.p,
            getattr(params, f"c_{j}") if hyst else 0.0,
            getattr(params, f"k_stick_{j}"),
            params.inverse if hyst else "memoryless",
        )
        servos.append(
            JointServo(
                kp=getattr(params, f"kp_{j}"),
                kd=getattr(params, f"kd_{j}"),
                observer=VTSObserver(
                    float(J[j - 1]), getattr(params, f"L_{j}"), T, getattr(params, f"B_{j}")
                ),
                inverse=inverse,
                source=params.source(j),
                r0=float(g0[j - 1]),
            )
        )
    return ArmController(tuple(servos), make_table(params, kind))


def _signals(traj: Trajectory) -> dict[str, np.ndarray]:
    s = "plant/sensors"
    out = {"t": traj.time}
    for j in JOINTS:
        out[f"q_{j}"] = traj.channel(s, f"link_angle_{j}")
        out[f"theta_{j}"] = traj.channel(s, f"motor_angle_{j}")
        out[f"x_{j}"] = traj.channel(s, f"torsion_{j}")
    out["ee"] = np.column_stack([traj.channel(s, f"end_effector[{i}]") for i in range(3)])
    return out


def arm_metrics(
    traj: Trajectory,
    params: ArmParams,
    kind: str,
    bounds: dict[str, float],
    limits: dict[str, tuple[float, float]] | None = None,
) -> Metrics:
    sig = _signals(traj)
    t = sig["t"]
    q_ref, _, _ = reference(params, t, kind)
    rigid = build_rigid_arm2(params.arm)
    ee_ref = end_effector_positions(rigid, q_ref)
    ee_err = np.linalg.norm(sig["ee"] - ee_ref, axis=1)
    out: Metrics = {}
    for j in JOINTS:
        err = sig[f"q_{j}"] - q_ref[:, j - 1]
        out[f"q_final_error_{j}"] = float(err[-1])
        out[f"peak_abs_x_{j}"] = float(np.max(np.abs(sig[f"x_{j}"])))
        out[f"x_final_{j}"] = float(sig[f"x_{j}"][-1])
        out[f"settling_time_{j}"] = time_to_band(t, err, params.settle_band)
    out["ee_error_final"] = float(ee_err[-1])
    if kind == "regulate":
        window = t >= t[-1] - params.hold_window
    else:
        window = np.ones_like(t, dtype=bool)
    out["ee_error_max"] = float(ee_err[window].max())
    out["ee_error_rms"] = float(np.sqrt(np.mean(ee_err[window] ** 2)))
    out["ee_settling_time"] = time_to_band(t, ee_err, 1e-3)
    out["saturated_fraction"] = saturated_fraction(traj, limits or {})
    out.update(bounds)
    return out


def arm_targets(traj: Trajectory, params: ArmParams, kind: str):
    """The link references q_r,j(t) [rad] and the end effector's p_r(t) [m] (``Setup.targets``)."""
    q_ref, _, _ = reference(params, traj.time, kind)
    ee_ref = end_effector_positions(build_rigid_arm2(params.arm), q_ref)
    out = {("plant/sensors", f"link_angle_{j}"): q_ref[:, j - 1] for j in JOINTS}
    out.update({("plant/sensors", f"end_effector[{i}]"): ee_ref[:, i] for i in range(3)})
    return out


def arm_figures(traj: Trajectory, out_dir: Path, params: ArmParams, kind: str) -> list[Path]:
    """Joint angles against the reference, torsions, end-effector path and error."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sig = _signals(traj)
    t = sig["t"]
    q_ref, _, _ = reference(params, t, kind)
    ee_ref = end_effector_positions(build_rigid_arm2(params.arm), q_ref)
    ee_err = np.linalg.norm(sig["ee"] - ee_ref, axis=1)
    paths = []

    fig, axes = plt.subplots(2, 1, figsize=(6.5, 5), dpi=100, sharex=True)
    for j, ax in zip(JOINTS, axes, strict=True):
        ax.plot(t, q_ref[:, j - 1], "k--", lw=1, label=f"q_r{j}")
        ax.plot(t, sig[f"q_{j}"], lw=1, label=f"link q{j}")
        ax.plot(t, sig[f"theta_{j}"], lw=1, alpha=0.7, label=f"motor θ{j}")
        ax.set_ylabel("angle [rad]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    axes[-1].set_xlabel("t [s]")
    fig.tight_layout()
    paths.append(out_dir / "joint_angles.png")
    fig.savefig(paths[-1])
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(6.5, 3.2), dpi=100)
    for j in JOINTS:
        ax.plot(t, sig[f"x_{j}"] * 1e3, lw=1, label=f"torsion x{j}")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("x [mrad]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    paths.append(out_dir / "torsions.png")
    fig.savefig(paths[-1])
    plt.close(fig)

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.6), dpi=100)
    a1.plot(ee_ref[:, 0], ee_ref[:, 2], "k--", lw=1, label="reference")
    a1.plot(sig["ee"][:, 0], sig["ee"][:, 2], lw=1, label="end effector")
    a1.set_xlabel("x [m]")
    a1.set_ylabel("z [m]")
    a1.set_aspect("equal", adjustable="datalim")
    a1.grid(alpha=0.3)
    a1.legend(fontsize=8)
    a2.semilogy(t, np.maximum(ee_err, 1e-9) * 1e3, lw=1)
    a2.set_xlabel("t [s]")
    a2.set_ylabel("‖p − p_r‖ [mm]")
    a2.grid(alpha=0.3, which="both")
    fig.tight_layout()
    paths.append(out_dir / "end_effector.png")
    fig.savefig(paths[-1])
    plt.close(fig)
    return paths


ARM_LOOPS = (
    Loop2D("torque_torsion_1", ("plant/sensors", "torsion_1"), ("plant/joint_torque", "torsion_1")),
    Loop2D("torque_torsion_2", ("plant/sensors", "torsion_2"), ("plant/joint_torque", "torsion_2")),
    Loop2D(
        "end_effector_path",
        ("plant/sensors", "end_effector[0]"),
        ("plant/sensors", "end_effector[2]"),
    ),
)


def _bounds_metrics(params: ArmParams) -> dict[str, float]:
    """H_min_j / H_max_j over the workspace for the payload range that contains the payload."""
    lo, hi = min(PAYLOAD_RANGE[0], params.payload_mass), max(PAYLOAD_RANGE[1], params.payload_mass)
    b = inertia_bounds(params.arm, (lo, hi), n_grid=24)
    out = {}
    for j in JOINTS:
        out[f"H_min_{j}"] = b.H_min[j - 1]
        out[f"H_max_{j}"] = b.H_max[j - 1]
    return out


def with_actuators(params: ArmParams) -> ArmParams:
    """``params`` with each joint's ``actuator_j`` file written into the arm's own parameters:
    rotor inertia, gear ratio, reflected viscous friction, the output torque limit (the peak
    torque) and the joint law (gearbox and torsion bar lumped, :func:`lumped_law`)."""
    return replace(params, **actuator_values(params))


def actuator_values(params: ArmParams) -> dict[str, float | str]:
    """The arm parameters that the ``actuator_j`` files set (see :func:`with_actuators`)."""
    from flexbed.sim.actuator import load_actuator, lumped_law

    out = {}
    for j in JOINTS:
        name = getattr(params, f"actuator_{j}")
        if not name:
            continue
        spec = load_actuator(name)
        law = lumped_law(spec)
        hm = law.torsion_map
        parts = hm.parts if hasattr(hm, "parts") else (hm,)
        poly = parts[0]
        require(
            isinstance(poly, Polynomial) and len(parts) <= 2,
            f"actuator_{j}: the arm takes linear, cubic or hysteretic gearbox laws",
        )
        out |= {f"rotor_inertia_{j}": spec.motor.inertia, f"gear_ratio_{j}": spec.gear.ratio,
                f"B_{j}": spec.reflected_friction().B, f"k_{j}": poly.k, f"p_{j}": poly.p,
                f"D_{j}": law.damping}  # fmt: skip
        out[f"law_{j}"] = "linear" if len(parts) == 1 and poly.p == 0 else "cubic"
        if len(parts) == 2:
            out |= {f"law_{j}": "hysteretic", f"c_{j}": parts[1].limit,
                    f"k_stick_{j}": parts[1].stiffness}  # fmt: skip
        if spec.peak_torque > 0:
            out[f"u_max_{j}"] = spec.peak_torque
    return out


def make_driven_arm_plant(params: ArmParams):
    """:func:`make_arm_plant` with the motors of the joints that name an actuator file driven
    by its electrics (torque mode), the electrics in the steady state that holds g(q_start)."""
    import mujoco

    from flexbed.sim.actuator import DrivenPlant, ElectricDrive, load_actuator
    from flexbed.sim.arm_dynamics import arm2_spec

    base, g0 = make_arm_plant(params)
    spec = arm2_spec(params.arm)
    drives, held = [], []
    for j in JOINTS:
        name = getattr(params, f"actuator_{j}")
        if name:
            act = spec.actuator(f"motor_{j}")
            act.gainprm[0] = 0.0
            act.biastype = mujoco.mjtBias.mjBIAS_USER
            drives.append(ElectricDrive(f"motor_{j}", load_actuator(name)))
            held.append(g0[j - 1])
    spec.nuserdata = max(spec.nuserdata, base.memory_size + 2 * len(drives))
    plant = DrivenPlant(spec.compile(), base.joints, drives)
    plant.reset(qpos=base.data.qpos.copy())
    plant.hold(held)
    return plant, g0


def build_arm_setup(params: ArmParams, kind: str) -> Setup:
    if params.actuator_1 or params.actuator_2:
        params = with_actuators(params)
        plant, g0 = make_driven_arm_plant(params)
    else:
        plant, g0 = make_arm_plant(params)
    ctl = make_controller(params, kind, g0)
    bounds = _bounds_metrics(params)
    limits = command_limits(plant.model, params)
    return Setup(
        ClosedLoop(plant, ctl, params.control_every),
        params.duration,
        lambda tr: arm_metrics(tr, params, kind, bounds, limits),
        lambda tr, out: arm_figures(tr, out, params, kind),
        loops=ARM_LOOPS,
        targets=lambda tr: arm_targets(tr, params, kind),
    )


def _sample_payload(seed: int) -> dict[str, str]:
    """Payload mass uniform in PAYLOAD_RANGE (the controller keeps assuming payload_model)."""
    return {"payload_mass": repr(float(np.random.default_rng(seed).uniform(*PAYLOAD_RANGE)))}


PAYLOAD_UNCERTAINTY = Uncertainty(
    _sample_payload,
    {
        "empty": {"payload_mass": repr(PAYLOAD_RANGE[0])},
        "max": {"payload_mass": repr(PAYLOAD_RANGE[1])},
    },
    f"payload mass uniform in [{PAYLOAD_RANGE[0]}, {PAYLOAD_RANGE[1]}] kg; the controller's "
    "feed-forward keeps assuming payload_model = 1 kg",
)


_REGULATE = ArmParams()
_P2P = ArmParams(q1_start=-1.2, q2_start=1.4, q1_target=0.4, q2_target=0.3, duration=3.0)

SCENARIOS = (
    Scenario(
        "arm.regulate",
        "2-joint flexible arm: step to a pose against gravity; PD + torsion feedback "
        "(none|vts|encoder) per joint, gravity feed-forward from the rigid copy",
        _REGULATE,
        lambda p, seed: build_arm_setup(p, "regulate"),
        ("arm", "vts"),
        PAYLOAD_UNCERTAINTY,
    ),
    Scenario(
        "arm.p2p",
        "2-joint flexible arm: C⁴ 9th-order point-to-point move; PD + torsion feedback "
        "(none|vts|encoder) per joint, rigid inverse-dynamics feed-forward",
        _P2P,
        lambda p, seed: build_arm_setup(p, "p2p"),
        ("arm", "vts"),
        PAYLOAD_UNCERTAINTY,
    ),
)
