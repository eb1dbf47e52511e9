"""Single flexible-joint scenarios: open-loop excitation and plain PD regulation.

Shared physical parameters default to the VTS paper's numerical example (Table I,
:data:`flexbed.vts_table.TABLE_I`: J, H = Hmax, D, k, p, c), with the hysteretic law (39) whose
Coulomb term sticks through a stop element of pre-sliding stiffness ``k_stick``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from controllers import MotorPD, SineTorque
from flexbed.scenarios.base import Metrics, Scenario, Setup
from flexbed.scenarios.metrics import (
    command_limits,
    excitation_metrics,
    saturated_fraction,
    time_to_band,
)
from flexbed.sim.friction_load import FrictionLoadParams, apply_load, motor_friction_plant
from flexbed.sim.models import (
    FlexibleJointParams,
    Integrator,
    build_flexible_joint,
    flexible_joint_spec,
)
from flexbed.sim.plant import CompliantJoint, Plant
from flexbed.sim.sensing import SensingLayer, SensingParams, SensorRoles
from flexbed.sim.simulation import ClosedLoop
from flexbed.sim.timing import LoopTiming
from flexbed.traces.recording import Loop2D, Trajectory
from flexbed.vts_table import TABLE_I
from hysteresis import JointTorqueLaw, require

__all__ = [
    "JOINT_LOOPS",
    "SCENARIOS",
    "JointPlantParams",
    "joint_metrics",
    "link_target",
    "make_law",
    "make_plant",
    "open_loop_metrics",
]

Law = Literal["linear", "cubic", "hysteretic"]


@dataclass(frozen=True)
class JointPlantParams(SensingParams, FrictionLoadParams, LoopTiming):
    """One flexible joint and its torsion–torque law (see :mod:`hysteresis.joint_law`), with
    the sensing/actuation layer and the motor friction and link load (docs/sensing.md)."""

    J: float = TABLE_I.J
    H: float = TABLE_I.H_max
    B: float = TABLE_I.B
    D: float = TABLE_I.D
    law: Law = "hysteretic"
    k: float = TABLE_I.k
    p: float = TABLE_I.p
    c: float = TABLE_I.c
    k_stick: float = 1e7
    g: float = 0.0
    theta0: float = 0.0
    dt: float = 1e-4
    integrator: Integrator = "rk4"
    duration: float = 2.0
    #: An actuator file (docs/actuators.md): the plant becomes its motor → gearbox → torsion
    #: bar chain driving the link H, the command the output torque (a drive in torque mode).
    actuator: str = ""

    def __post_init__(self) -> None:
        require(
            math.isfinite(self.duration) and self.duration > 0,
            f"need duration > 0 s, got duration={self.duration}",
        )
        require(math.isfinite(self.theta0), f"need a finite theta0, got {self.theta0}")
        require(self.k > 0, f"need torsion stiffness k > 0, got k={self.k}")
        require(self.p >= 0, f"need cubic stiffness p >= 0, got p={self.p}")
        require(self.c >= 0, f"need Coulomb torque c >= 0, got c={self.c}")
        require(self.D >= 0, f"need joint damping D >= 0, got D={self.D}")
        require(self.k_stick > 0, f"need pre-sliding stiffness k_stick > 0, got {self.k_stick}")
        make_law(self)
        FlexibleJointParams(self.J, self.H, self.B, self.g, self.dt, self.integrator)
        self.validate_sensing()
        self.validate_friction_load(self.J, self.dt)
        if self.actuator:
            from flexbed.sim.actuator import load_actuator

            load_actuator(self.actuator)
            require(
                self.fc == 0.0 and self.fs == 0.0 and self.load == "constant",
                "with actuator=FILE the motor friction comes from the file and the load is "
                "constant; drop fc/fs/load",
            )


def make_law(params: JointPlantParams) -> JointTorqueLaw:
    if params.law == "linear":
        return JointTorqueLaw.linear(params.k, params.D)
    if params.law == "cubic":
        return JointTorqueLaw.cubic(params.k, params.p, params.D)
    return JointTorqueLaw.hysteretic(params.k, params.p, params.c, params.D, params.k_stick)


def make_plant(params: JointPlantParams) -> Plant:
    """Compiled plant at rest with θ = q = ``theta0`` (zero torsion, virgin memory)."""
    if params.actuator:
        from flexbed.sim.actuator import build_actuator_plant, load_actuator

        spec = load_actuator(params.actuator)
        return build_actuator_plant(
            spec, params.H, params.g, params.dt, params.integrator, params.theta0, "torque"
        )
    physical = FlexibleJointParams(
        params.J, params.H, params.B, params.g, params.dt, params.integrator
    )
    if params.load == "constant":
        model = build_flexible_joint(physical)
    else:
        spec = flexible_joint_spec(physical)
        apply_load(spec, params.load, params.g, params.H)
        model = spec.compile()
    plant = motor_friction_plant(params, model, [CompliantJoint("torsion", make_law(params))])
    plant.reset(qpos=np.array([params.theta0, 0.0]))
    return plant


#: The flexible joint's sensors as the sensing layer sees them.
JOINT_ROLES = SensorRoles(
    encoders=(("motor_angle", "motor"), ("link_angle", "link")),
    velocities=(("motor_velocity", "motor_angle"),),
    torques=("motor_torque",),
)


def joint_loop(params: JointPlantParams, plant: Plant, controller, seed: int) -> ClosedLoop:
    """The closed loop through the sensing/actuation layer of ``params``."""
    layer = SensingLayer(params, JOINT_ROLES, seed, params.plant_keys())
    return ClosedLoop(plant, controller, getattr(params, "control_every", 1), layer)


JOINT_LOOPS = (
    Loop2D("torque_torsion", ("plant/sensors", "torsion"), ("plant/joint_torque", "torsion")),
    Loop2D("torsion_phase", ("plant/sensors", "torsion"), ("plant/sensors", "torsion_velocity")),
)


def joint_metrics(
    traj: Trajectory, q_ref: float = 0.0, limits: dict[str, tuple[float, float]] | None = None
) -> Metrics:
    """Regulation of the link to ``q_ref`` [rad]: final q, θ, x [rad], peak |x| [rad] and
    |τ| [N·m], settling time into 1e-3 rad [s] (None: never), and the fraction of steps whose
    command was clamped by ``limits`` (:func:`~flexbed.scenarios.metrics.command_limits`)."""
    q = traj.channel("plant/sensors", "link_angle")
    theta = traj.channel("plant/sensors", "motor_angle")
    x = traj.channel("plant/sensors", "torsion")
    tau = traj.channel("plant/joint_torque", "torsion")
    return {
        "q_final": float(q[-1]),
        "theta_final": float(theta[-1]),
        "x_final": float(x[-1]),
        "peak_abs_x": float(np.max(np.abs(x))),
        "peak_abs_tau": float(np.max(np.abs(tau))),
        "settling_time_q": time_to_band(traj.time, q - q_ref, 1e-3),
        "saturated_fraction": saturated_fraction(traj, limits or {}),
    }


def link_target(q_ref: float):
    """The target of a regulation to the link angle ``q_ref`` [rad] (``Setup.targets``)."""

    def targets(traj: Trajectory):
        return {("plant/sensors", "link_angle"): np.full(len(traj), float(q_ref))}

    return targets


def open_loop_metrics(limits: dict[str, tuple[float, float]]):
    """The metrics of an open-loop excitation (no target to settle at): what it covered
    (:func:`~flexbed.scenarios.metrics.excitation_metrics`) and how much was clamped."""

    def metrics(traj: Trajectory) -> Metrics:
        out = excitation_metrics(traj)
        out["saturated_fraction"] = saturated_fraction(traj, limits)
        return out

    return metrics


@dataclass(frozen=True)
class SineParams(JointPlantParams):
    """Open-loop motor torque ``u = amplitude · sin(2π frequency t)``."""

    amplitude: float = 3000.0
    frequency: float = 2.0
    duration: float = 2.0


def build_sine(params: SineParams, seed: int) -> Setup:
    plant = make_plant(params)
    ctl = SineTorque((params.amplitude,), (params.frequency,))
    return Setup(
        joint_loop(params, plant, ctl, seed),
        params.duration,
        open_loop_metrics(command_limits(plant.model, params)),
        loops=JOINT_LOOPS,
    )


@dataclass(frozen=True)
class PDParams(JointPlantParams):
    """Plain PD on the motor angle from θ(0) = q(0) = theta0 to theta_ref, feed-forward u_ff."""

    theta0: float = -1.0
    kp: float = 1e4
    kd: float = 200.0
    theta_ref: float = 0.0
    u_ff: float = 0.0


def build_pd(params: PDParams, seed: int) -> Setup:
    plant = make_plant(params)
    ctl = MotorPD(params.kp, params.kd, params.theta_ref, params.u_ff)
    limits = command_limits(plant.model, params)
    return Setup(
        joint_loop(params, plant, ctl, seed),
        params.duration,
        lambda tr: joint_metrics(tr, params.theta_ref, limits),
        loops=JOINT_LOOPS,
        targets=link_target(params.theta_ref),
    )


SCENARIOS = (
    Scenario(
        "joint.sine",
        "open-loop sine torque on one flexible joint with hysteresis (torque-torsion loop)",
        SineParams(),
        build_sine,
        ("foundation", "open-loop"),
    ),
    Scenario(
        "joint.pd",
        "plain motor-side PD regulation of one flexible joint with hysteresis, from rest at -1 rad",
        PDParams(),
        build_pd,
        ("foundation",),
    ),
)
