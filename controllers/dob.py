"""Disturbance observer of the joint torque (Ohnishi).

K. Ohnishi, M. Shibata, T. Murakami, "Motion control for advanced mechatronics", IEEE/ASME
Trans. Mechatronics 1(1):56–67, 1996: the lumped disturbance on the motor is estimated as
``τ̂_d = g/(s + g) (u − J_n s θ̇)``, implemented without a derivative as
``g/(s + g) (u + J_n g θ̇) − J_n g θ̇`` (the "pseudo-derivative" form). In continuous time this
is the VTS paper's momentum observer (10) with L = g; the two differ in discretisation. Here
the low pass is the forward-Euler recurrence, for which the error decays as (1 − gT)^n exactly
(:func:`controllers.zoo_kernels.dob_observe`); the known viscous friction B θ̇ is subtracted
from the filter's input (τ̂ = g/(s + g) (u − B θ̇ − J_n s θ̇), as the VTS observer does), so τ̂
estimates the joint torque. Tuning rule: g = ω_o (:mod:`controllers.two_mass`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hysteresis import require

from . import zoo_kernels as Z
from .zoo_layout import values

__all__ = ["DisturbanceObserver"]


@dataclass(frozen=True)
class DisturbanceObserver:
    """Nominal motor inertia ``J``, filter bandwidth ``g`` [rad/s], period ``T``, friction ``B``."""

    J: float
    g: float
    T: float
    B: float = 0.0

    def __post_init__(self) -> None:
        require(
            self.J > 0 and math.isfinite(self.J), f"DisturbanceObserver: need J > 0, got {self.J}"
        )
        require(self.T > 0, f"DisturbanceObserver: need T > 0, got {self.T}")
        require(
            0 < self.g * self.T < 1,
            f"DisturbanceObserver: need 0 < g T < 1 (forward Euler), got g={self.g}, T={self.T}",
        )
        require(self.B >= 0, f"DisturbanceObserver: need B >= 0, got {self.B}")

    @property
    def size(self) -> int:
        return 1

    def block(self) -> np.ndarray:
        return np.array([Z.OBS_DOB, *values(self, Z.DOB_LAYOUT)])

    def initial_state(self, y0: np.ndarray) -> np.ndarray:
        return np.zeros(1)  # set at the first update (τ̂_0 = 0)

    def error_pole(self) -> float:
        return 1.0 - self.g * self.T
