"""Virtual torsion sensor (VTS) and PD position control with torsion feedback.

**Observer** (VTS paper, eqs. 8–11). With p = J θ̇ the generalized-momentum observer
``d/dt p̂ = u − f(θ̇) − r``, ``r = L (p̂ − p)`` is equivalent to the first-order filter

    ṙ + L r = L τ,     τ = u − f(θ̇) − J θ̈                          (10)

of the transmitted torque, using motor-side signals only. Discretisation at the control period
T (exact for this linear filter when τ is held at its interval mean): over [t_{n−1}, t_n] the
mean torque is, from the motor's momentum balance with u held,

    τ̄ = u_{n−1} − f(θ̇_{n−1}) − J (θ̇_n − θ̇_{n−1}) / T

and ``r_n = e^{−LT} r_{n−1} + (1 − e^{−LT}) τ̄``, r_0 = 0. ``u_{n−1}`` is read from the motor
torque sensor (the torque the actuator delivered over the last interval).

**Inverse torsion map** (eq. 11) ``x̃ = h⁻¹(r)``:

* ``memoryless``: the exact inverse of ``k x + p x³`` (the Coulomb term is ignored);
* ``hysteretic``: the exact inverse of ``k x + p x³ + F`` with ``F`` a stop element of
  stiffness ``k_stick`` and limit ``c`` *that keeps its own memory* ``(x̃⁻, F⁻)``: the map
  ``x ↦ k x + p x³ + clip(F⁻ + k_stick (x − x̃⁻), −c, c)`` is strictly increasing, so
  ``h(x) = r`` has one root, found in closed form on the elastic or the sliding branch.

**Controller** (eqs. 4, 12): ``u = u_ff + Kp (θ_r − θ) − Kd θ̇ + Kp x̃`` where x̃ comes from
the selected source: ``none`` (x̃ = 0), ``vts`` (the observer above) or ``encoder``
(x̃ = θ − q from a link-side encoder). Only the ``encoder`` source declares the link sensor,
so ``vts`` cannot see it.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Literal

import numpy as np

from hysteresis import Polynomial, require
from hysteresis.layout import pack

from . import kernels as K
from .base import Controller, ControlStep

__all__ = ["MOTOR_SIDE_SENSORS", "TorsionInverse", "VTSController", "VTSObserver"]

#: What the VTS controller reads of a flexible joint: the motor side only (the link encoder
#: too for the encoder torsion source).
MOTOR_SIDE_SENSORS = ("motor_angle", "motor_velocity", "motor_torque")

TorsionSource = Literal["none", "vts", "encoder"]
InverseKind = Literal["memoryless", "hysteretic"]


@dataclass(frozen=True)
class TorsionInverse:
    """x̃ = h⁻¹(r) for h(x) = k x + p x³ (+ a stop element of limit c, stiffness k_stick).

    State (hysteretic kind only): ``[x̃⁻, F⁻]``.
    """

    k: float
    p: float = 0.0
    c: float = 0.0
    k_stick: float = 1.0
    kind: InverseKind = "memoryless"

    def __post_init__(self) -> None:
        Polynomial(self.k, self.p)  # validates k > 0, p >= 0
        require(self.c >= 0, f"TorsionInverse: need c >= 0, got c={self.c}")
        require(self.k_stick > 0, f"TorsionInverse: need k_stick > 0, got {self.k_stick}")
        require(self.kind in ("memoryless", "hysteretic"), f"unknown inverse kind {self.kind!r}")
        object.__setattr__(self, "params_vector", pack(self))

    @property
    def state_size(self) -> int:
        return 2 if self.kind == "hysteretic" else 0

    def initial_state(self) -> np.ndarray:
        return np.zeros(self.state_size)

    def invert(self, r: float, state: np.ndarray) -> tuple[float, np.ndarray]:
        """``(x̃, new state)`` with ``h(x̃; state) = r``."""
        out = np.array(state, dtype=float)
        x = K.torsion_invert(self.params_vector, 0, r, out, 0)
        return x, out


@dataclass(frozen=True)
class VTSObserver:
    """Discrete momentum observer of the joint torque (eq. 10 at period ``T``)."""

    J: float
    L: float
    T: float
    B: float = 0.0

    def __post_init__(self) -> None:
        require(self.J > 0, f"VTSObserver: need J > 0, got J={self.J}")
        require(self.L > 0, f"VTSObserver: need gain L > 0, got L={self.L}")
        require(self.T > 0, f"VTSObserver: need period T > 0, got T={self.T}")
        require(self.B >= 0, f"VTSObserver: need B >= 0, got B={self.B}")
        object.__setattr__(self, "params_vector", pack(self))

    def friction(self, theta_dot: float) -> float:
        """Motor friction model f(θ̇) = B θ̇."""
        return self.B * theta_dot

    def update(self, r: float, theta_dot_prev: float, theta_dot: float, u_prev: float) -> float:
        """r_n from r_{n−1}, the motor velocity at both ends and the torque held between."""
        friction = self.friction(theta_dot_prev)
        return K.observer_step(
            self.J, self.L, self.T, r, friction, theta_dot_prev, theta_dot, u_prev
        )


def base_observer(observer: VTSObserver) -> VTSObserver:
    """``observer``'s :class:`VTSObserver` fields as a plain VTSObserver."""
    return VTSObserver(**{f.name: getattr(observer, f.name) for f in fields(VTSObserver)})


@dataclass(frozen=True)
class VTSController(Controller):
    """PD position control (eq. 4) with torsion feedback (eq. 12) from ``source``.

    State: ``[r, θ̇⁻, started, inverse memory…]``. Internals: ``r``, ``x_hat``, ``e``.
    """

    kp: float
    kd: float
    observer: VTSObserver
    inverse: TorsionInverse
    source: TorsionSource = "vts"
    theta_ref: float = 0.0
    u_ff: float = 0.0

    internal_names = ("r", "x_hat", "e")
    actuators = ("motor",)

    def __post_init__(self) -> None:
        require(self.kp >= 0 and self.kd >= 0, f"need Kp, Kd >= 0, got {self.kp}, {self.kd}")
        require(
            self.source in ("none", "vts", "encoder"),
            f"unknown torsion feedback {self.source!r}; choose none, vts or encoder",
        )
        # The kernel's observer is VTSObserver's (friction B θ̇); a subclass with its own
        # friction model runs its update() in Python, the rest of the law in the kernel.
        base = base_observer(self.observer)
        object.__setattr__(self, "kernel_observer", type(self.observer) is VTSObserver)
        object.__setattr__(self, "params_vector", pack(self, {"observer": base}))

    @property
    def sensors(self) -> tuple[str, ...]:  # type: ignore[override]
        motor_side = MOTOR_SIDE_SENSORS
        return (*motor_side, "link_angle") if self.source == "encoder" else motor_side

    def initial_state(self, y0: np.ndarray) -> np.ndarray:
        return np.concatenate([[0.0, y0[1], 0.0], self.inverse.initial_state()])

    def step(self, t: float, y: np.ndarray, state: np.ndarray) -> ControlStep:
        new_state = np.empty(len(state))
        u, w = np.empty(1), np.empty(3)
        if self.kernel_observer:
            K.vts_step(self.params_vector, y, state, new_state, u, w)
        else:
            r = state[0]
            if state[2] != 0.0:
                r = self.observer.update(r, state[1], y[1], y[2])
            K.vts_law(self.params_vector, y, r, state, new_state, u, w)
        return ControlStep(u, new_state, w)
