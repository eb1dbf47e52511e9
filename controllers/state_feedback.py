"""Full-state feedback on the two-mass state x = [θ, θ̇, q, q̇] of one flexible joint.

The common form of the LQR/LQG, singular-perturbation and sliding-mode laws of the zoo::

    x̃ = x − x_ref,   s = S·x̃,   u = u_ff − K·x̃ − c sat(s/ε)

``x_ref = [θ_r + x_eq, 0, θ_r, 0]`` with x_eq the torsion that carries the fed-forward load
(x_eq = h⁻¹(u_ff)), so x = x_ref, u = u_ff is an equilibrium of the nonlinear joint. The state
comes from ``source``: ``encoder`` (the motor and link encoders and velocities) or
``observer`` (x̂[:4] of a :class:`controllers.linear_observer.LinearTorqueObserver` on the
two-mass model with load, from motor-side signals only: with a Kalman filter and an LQR gain
this is LQG). Kernel: :func:`controllers.zoo_kernels.state_feedback_step`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from hysteresis import require

from . import zoo_kernels as Z
from .base import Controller, ControlStep
from .linear_observer import LinearTorqueObserver
from .zoo_layout import values

__all__ = ["StateFeedback"]

Source = Literal["encoder", "observer"]
Vec4 = tuple[float, float, float, float]


@dataclass(frozen=True)
class StateFeedback(Controller):
    """``u = u_ff − K·x̃ − c sat(S·x̃/ε)``. ``k``, ``D``: the model's stiffness and damping
    (for the logged torque r = k x + D ẋ). State ``[started, θ̇⁻, x̂…]``; internals ``r``,
    ``x_hat`` (θ − q of the state used), ``e`` (θ_r − q), ``s``."""

    K: Vec4
    x_ref: Vec4
    u_ff: float
    k: float
    D: float
    source: Source = "encoder"
    observer: LinearTorqueObserver | None = None
    S: Vec4 = (0.0, 0.0, 0.0, 0.0)
    c: float = 0.0
    epsilon: float = 1.0
    name: str = "state feedback"

    internal_names = ("r", "x_hat", "e", "s")
    actuators = ("motor",)

    def __post_init__(self) -> None:
        vals = [*self.K, *self.x_ref, *self.S, self.u_ff, self.c, self.k, self.D]
        require(all(math.isfinite(v) for v in vals), f"{self.name}: gains must be finite")
        require(len(self.K) == len(self.x_ref) == len(self.S) == 4, f"{self.name}: need 4 states")
        require(self.c >= 0 and self.epsilon > 0, f"{self.name}: need c >= 0 and epsilon > 0")
        require(self.source in ("encoder", "observer"), f"unknown state source {self.source!r}")
        if self.source == "observer":
            require(
                self.observer is not None and self.observer.size == 5,
                f"{self.name}: source=observer needs a two-mass observer with load (5 states)",
            )
        block = self.observer.block() if self.source == "observer" else np.zeros(1)
        head = values(self, Z.STATE_FEEDBACK_LAYOUT)
        object.__setattr__(self, "params_vector", np.concatenate([head, block]))

    @property
    def sensors(self) -> tuple[str, ...]:  # type: ignore[override]
        if self.source == "observer":
            return ("motor_angle", "motor_velocity", "motor_torque")
        return ("motor_angle", "motor_velocity", "link_angle", "link_velocity")

    def initial_state(self, y0: np.ndarray) -> np.ndarray:
        est = self.observer.initial_state(y0) if self.source == "observer" else np.zeros(0)
        return np.concatenate([[0.0, y0[1]], est])

    def step(self, t: float, y: np.ndarray, state: np.ndarray) -> ControlStep:
        new_state = np.empty(len(state))
        u, w = np.empty(1), np.empty(4)
        Z.state_feedback_step(self.params_vector, y, state, new_state, u, w)
        return ControlStep(u, new_state, w)
