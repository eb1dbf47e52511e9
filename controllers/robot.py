"""PD + torsion feedback on every compliant joint of a robot, with a link-side feed-forward.

This is the decentralised law of :mod:`controllers.arm` (one :class:`~controllers.arm.JointServo`
per joint: PD on the motor angle, torsion feedback ``none | vts | encoder``, VTS observer of
:mod:`controllers.vts`), wired to a robot's own joint and actuator names and to its actuators'
gears. Per joint j with gear G_j the motor torque (at the gear output, on θ_j) is

    τ_m,j = u_ff,j + Kp_j (θ_r,j − θ_j + s_j x̂_j) + Kd_j (θ̇_r,j − θ̇_j),   ctrl_j = τ_m,j / G_j

(G_j: the actuator's gear × its fixed gain; the law is linear in Kp, Kd and u_ff, so the
division is applied to them). The observer reads the delivered torque on θ_j (sensor
``motor_torque_<joint>``), in torque units. ``u_ff`` is the gravity torque at the target
(regulation) or the rigid inverse dynamics along the reference (tracking); it is computed by
the caller from the robot's model and handed in as numbers (nothing here imports MuJoCo).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from hysteresis import require

from .arm import ArmController, JointServo, ReferenceTable
from .vts import TorsionInverse, TorsionSource, VTSObserver

__all__ = ["RobotJointGains", "robot_controller"]


@dataclass(frozen=True)
class RobotJointGains:
    """One joint's design: PD gains [N m/rad, N m s/rad] at the gear output, observer gain L
    [rad/s], motor inertia J and viscous friction B on θ, ``gear`` the torque on θ per unit
    ctrl (the actuator's gear × its fixed gain), the torsion inverse and the feedback source,
    and the observer's initial torque r0 [N m]."""

    kp: float
    kd: float
    L: float
    J: float
    B: float
    gear: float
    inverse: TorsionInverse
    source: TorsionSource = "vts"
    r0: float = 0.0

    def __post_init__(self) -> None:
        require(
            np.isfinite(self.gear) and self.gear > 0,
            f"the robot controller needs a positive actuator gear, got {self.gear}",
        )


def robot_controller(
    names: Sequence[str],
    actuators: Sequence[str],
    gains: Sequence[RobotJointGains],
    period: float,
    u_ff: np.ndarray,
    q_ref: np.ndarray,
    q_dot_ref: np.ndarray,
) -> ArmController:
    """The controller for joints ``names`` writing ``actuators``; the reference rows (shape
    ``(n, N)``, one per control period, in torque units for ``u_ff``) hold past the end."""
    require(
        len(names) == len(actuators) == len(gains),
        f"need one actuator and one gain set per joint ({len(names)} joints)",
    )
    G = np.array([g.gear for g in gains])
    servos = tuple(
        JointServo(
            kp=g.kp / g.gear,
            kd=g.kd / g.gear,
            observer=VTSObserver(g.J, g.L, period, g.B),
            inverse=g.inverse,
            source=g.source,
            r0=g.r0,
        )
        for g in gains
    )
    u = np.atleast_2d(np.asarray(u_ff, float)) / G
    q = np.atleast_2d(np.asarray(q_ref, float))
    qd = np.atleast_2d(np.asarray(q_dot_ref, float))
    table = ReferenceTable(period, u, q, qd, np.zeros_like(q))
    return ArmController(servos, table, tuple(names), tuple(actuators))
