"""PD on the motor angle with torsion feedback from any torque observer or the link encoder.

The VTS paper's law (eqs. 4, 12) with the torsion estimate taken from a choice of sources::

    u = u_ff + Kp (θ_r − θ + x̃) − Kd θ̇

``feedback``: ``observer`` (x̃ = h⁻¹(τ̂), τ̂ from ``observer``: :class:`controllers.VTSObserver`,
:class:`controllers.dob.DisturbanceObserver` or a
:class:`controllers.linear_observer.LinearTorqueObserver`), ``encoder`` (x̃ = θ − q from the
link encoder) or ``none`` (plain motor PD). h⁻¹ is a :class:`controllers.TorsionInverse`
(memoryless or hysteretic). With a VTS observer this is :class:`controllers.VTSController`
step for step (tests/test_zoo_controllers.py). The observer still runs under ``encoder`` or
``none`` (its estimate is logged), so the same entry can be scored as an observer.
Kernel: :func:`controllers.zoo_kernels.torsion_pd_step`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from hysteresis import require

from . import zoo_kernels as Z
from .base import Controller, ControlStep
from .dob import DisturbanceObserver
from .kernels import OBSERVER_LAYOUT
from .linear_observer import LinearTorqueObserver
from .vts import TorsionInverse, VTSObserver
from .zoo_layout import values

__all__ = ["TorqueObserver", "TorsionFeedbackPD", "observer_block"]

TorqueObserver = VTSObserver | DisturbanceObserver | LinearTorqueObserver
Feedback = Literal["none", "observer", "encoder"]
_FEEDBACK = {
    "none": Z.FEEDBACK_NONE,
    "observer": Z.FEEDBACK_OBSERVER,
    "encoder": Z.FEEDBACK_ENCODER,
}


def observer_block(observer: TorqueObserver | None) -> np.ndarray:
    """The kernel's parameter block of ``observer`` (``[0]`` for none)."""
    if observer is None:
        return np.zeros(1)
    if type(observer) is VTSObserver:
        return np.array([Z.OBS_VTS, *values(observer, OBSERVER_LAYOUT)])
    if isinstance(observer, (DisturbanceObserver, LinearTorqueObserver)):
        return observer.block()
    raise TypeError(
        f"no kernel for observer {type(observer).__name__}; use VTSObserver, "
        "DisturbanceObserver or LinearTorqueObserver"
    )


def observer_initial(observer: TorqueObserver | None, y0: np.ndarray) -> np.ndarray:
    if observer is None:
        return np.zeros(0)
    if isinstance(observer, VTSObserver):
        return np.zeros(1)  # r_0 = 0
    return observer.initial_state(y0)


@dataclass(frozen=True)
class TorsionFeedbackPD(Controller):
    """PD + torsion feedback. State ``[started, θ̇⁻, observer…, inverse memory…]``;
    internals ``r`` (τ̂, 0 without observer), ``x_hat`` (h⁻¹(τ̂)), ``e``."""

    kp: float
    kd: float
    inverse: TorsionInverse
    observer: TorqueObserver | None = None
    feedback: Feedback = "observer"
    theta_ref: float = 0.0
    u_ff: float = 0.0

    internal_names = ("r", "x_hat", "e")
    actuators = ("motor",)

    def __post_init__(self) -> None:
        for name in ("kp", "kd", "theta_ref", "u_ff"):
            require(math.isfinite(getattr(self, name)), f"TorsionFeedbackPD: {name} must be finite")
        require(self.kp >= 0 and self.kd >= 0, f"need Kp, Kd >= 0, got {self.kp}, {self.kd}")
        require(
            self.feedback in _FEEDBACK,
            f"unknown torsion feedback {self.feedback!r}; choose none, observer or encoder",
        )
        require(
            self.observer is not None or self.feedback != "observer",
            "TorsionFeedbackPD: feedback=observer needs an observer",
        )
        params = np.concatenate([values(self, Z.TORSION_PD_LAYOUT), observer_block(self.observer)])
        object.__setattr__(self, "params_vector", params)

    @property
    def sensors(self) -> tuple[str, ...]:  # type: ignore[override]
        motor_side = ("motor_angle", "motor_velocity", "motor_torque")
        return (*motor_side, "link_angle") if self.feedback == "encoder" else motor_side

    def initial_state(self, y0: np.ndarray) -> np.ndarray:
        return np.concatenate(
            [[0.0, y0[1]], observer_initial(self.observer, y0), self.inverse.initial_state()]
        )

    def step(self, t: float, y: np.ndarray, state: np.ndarray) -> ControlStep:
        new_state = np.empty(len(state))
        u, w = np.empty(1), np.empty(3)
        Z.torsion_pd_step(self.params_vector, y, state, new_state, u, w)
        return ControlStep(u, new_state, w)
