"""Plain PD regulation of the motor angle with a constant feed-forward.

``u = u_ff + Kp (θ_r − θ) − Kd θ̇`` (VTS paper eq. 4 with ė = −θ̇ for a constant reference).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hysteresis import require
from hysteresis.layout import pack

from . import kernels as K
from .base import Controller, ControlStep

__all__ = ["MotorPD"]

_EMPTY = np.zeros(0)


@dataclass(frozen=True)
class MotorPD(Controller):
    """PD on the motor angle; reads ``motor_angle``, ``motor_velocity``; writes ``motor``."""

    kp: float
    kd: float
    theta_ref: float = 0.0
    u_ff: float = 0.0

    sensors = ("motor_angle", "motor_velocity")
    actuators = ("motor",)
    internal_names = ("e",)

    def __post_init__(self) -> None:
        for name in ("kp", "kd", "theta_ref", "u_ff"):
            require(math.isfinite(getattr(self, name)), f"MotorPD: {name} must be finite")
        require(
            self.kp >= 0 and self.kd >= 0, f"MotorPD: need kp, kd >= 0, got {self.kp}, {self.kd}"
        )
        object.__setattr__(self, "params_vector", pack(self))

    def initial_state(self, y0: np.ndarray) -> np.ndarray:
        return _EMPTY

    def step(self, t: float, y: np.ndarray, state: np.ndarray) -> ControlStep:
        u, e = K.motor_pd(self.params_vector, y[0], y[1])
        return ControlStep(np.array([u]), state, np.array([e]))
