"""Open-loop torque profiles (no feedback): a sum of sines plus a constant."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hysteresis import require
from hysteresis.layout import pack

from . import kernels as K
from .base import Controller, ControlStep

__all__ = ["SineTorque"]

_EMPTY = np.zeros(0)


@dataclass(frozen=True)
class SineTorque(Controller):
    """``u(t) = offset + Σ_i a_i sin(2π f_i t)`` on one actuator (reads no sensor)."""

    amplitudes: tuple[float, ...] = (1.0,)
    frequencies: tuple[float, ...] = (1.0,)
    offset: float = 0.0
    actuator: str = "motor"

    sensors = ()
    internal_names = ()

    def __post_init__(self) -> None:
        require(
            len(self.amplitudes) == len(self.frequencies),
            f"SineTorque: {len(self.amplitudes)} amplitudes, {len(self.frequencies)} frequencies",
        )
        require(
            all(math.isfinite(a) for a in (*self.amplitudes, *self.frequencies, self.offset)),
            "SineTorque: amplitudes, frequencies and offset must be finite",
        )
        object.__setattr__(self, "params_vector", pack(self))

    @property
    def actuators(self) -> tuple[str, ...]:  # type: ignore[override]
        return (self.actuator,)

    def torque(self, t: float) -> float:
        return K.sine_torque(self.params_vector, t)

    def initial_state(self, y0: np.ndarray) -> np.ndarray:
        return _EMPTY

    def step(self, t: float, y: np.ndarray, state: np.ndarray) -> ControlStep:
        return ControlStep(np.array([self.torque(t)]), state, _EMPTY)
