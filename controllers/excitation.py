"""Open-loop identification excitation: a chirp of decaying amplitude on the motor.

    u(t) = offset + a e^{−t/T_d} sin(2π (f_0 t + (f_1 − f_0) t² / (2 T_s)))

The frequency sweeps linearly from ``f_0`` to ``f_1`` over ``T_s`` (and keeps rising after it);
the decaying envelope makes the later loops minor loops nested in the first ones. The
controller also reads the motor and link encoders and reports the torsion they measure,
``x_m = θ_m − q_m`` and its rate ``ẋ_m = θ̇_m − q̇_m`` (internals ``torsion``,
``torsion_velocity``), so a sensing layer between plant and controller acts on them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hysteresis import require

from .base import Controller, ControlStep

__all__ = ["ChirpTorque"]

_EMPTY = np.zeros(0)


@dataclass(frozen=True)
class ChirpTorque(Controller):
    """Decaying linear chirp on ``actuator`` (see the module doc for the formula)."""

    amplitude: float = 1.0
    f_start: float = 0.5
    f_stop: float = 10.0
    sweep_time: float = 1.0
    decay: float = math.inf
    offset: float = 0.0
    actuator: str = "motor"

    sensors = ("motor_angle", "link_angle", "motor_velocity", "link_velocity")
    internal_names = ("torsion", "torsion_velocity")

    def __post_init__(self) -> None:
        for key in ("amplitude", "f_start", "f_stop", "offset"):
            value = getattr(self, key)
            require(math.isfinite(value), f"ChirpTorque: {key} must be finite, got {value}")
        require(self.f_start >= 0 and self.f_stop >= 0, "ChirpTorque: need frequencies >= 0")
        require(self.sweep_time > 0, f"ChirpTorque: need sweep_time > 0, got {self.sweep_time}")
        require(self.decay > 0, f"ChirpTorque: need decay > 0 (inf: none), got {self.decay}")

    @property
    def actuators(self) -> tuple[str, ...]:  # type: ignore[override]
        return (self.actuator,)

    def torque(self, t: float) -> float:
        phase = self.f_start * t + 0.5 * (self.f_stop - self.f_start) * t * t / self.sweep_time
        envelope = math.exp(-t / self.decay)
        return self.offset + self.amplitude * envelope * math.sin(2.0 * math.pi * phase)

    def initial_state(self, y0: np.ndarray) -> np.ndarray:
        return _EMPTY

    def step(self, t: float, y: np.ndarray, state: np.ndarray) -> ControlStep:
        torsion = np.array([y[0] - y[1], y[2] - y[3]])
        return ControlStep(np.array([self.torque(t)]), state, torsion)
