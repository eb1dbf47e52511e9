"""Motor friction: Coulomb + viscous + Stribeck, and a VTS observer that uses such a model.

The friction torque opposing the motor velocity v is

    f(v) = [f_c + (f_s − f_c) exp(−(v/v_s)²)] · tanh(v/v_ε) + B v

with Coulomb level ``f_c``, static (break-away) level ``f_s ≥ f_c``, Stribeck velocity ``v_s``,
viscous coefficient ``B`` and the regularisation velocity ``v_ε`` of the sign function (the
plant integrates f as a smooth force; see docs/sensing.md for the stability bound on v_ε).
``f_s = 0`` means "no Stribeck peak" (f_s = f_c).

The same function is the plant's friction (applied on the motor hinge) and, with its own
parameters, the observer's model f(θ̇) (VTS paper, eq. 10), so the two can differ.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from hysteresis import require

from .vts import VTSObserver

__all__ = ["FrictionObserver", "StribeckFriction"]


@dataclass(frozen=True)
class StribeckFriction:
    """f(v) = [f_c + (f_s − f_c) e^{−(v/v_s)²}] tanh(v/v_ε) + B v (see module doc)."""

    fc: float = 0.0
    fs: float = 0.0
    vs: float = 0.01
    B: float = 0.0
    v_eps: float = 1e-3

    def __post_init__(self) -> None:
        for key in ("fc", "fs", "B"):
            value = getattr(self, key)
            require(math.isfinite(value) and value >= 0, f"need friction {key} >= 0, got {value}")
        require(
            self.fs == 0.0 or self.fs >= self.fc,
            f"need static friction fs >= Coulomb fc (or fs = 0: no peak), got fs={self.fs}, "
            f"fc={self.fc}",
        )
        require(math.isfinite(self.vs) and self.vs > 0, f"need Stribeck vs > 0, got {self.vs}")
        require(
            math.isfinite(self.v_eps) and self.v_eps > 0,
            f"need friction regularisation v_eps > 0, got {self.v_eps}",
        )

    @property
    def static_level(self) -> float:
        """The break-away torque f_s (f_c when no Stribeck peak is set)."""
        return self.fs if self.fs > 0.0 else self.fc

    @property
    def has_dry_friction(self) -> bool:
        return self.fc > 0.0 or self.fs > 0.0

    def torque(self, v: float) -> float:
        """The friction torque f(v) opposing the velocity v."""
        level = self.fc + (self.static_level - self.fc) * math.exp(-((v / self.vs) ** 2))
        return level * math.tanh(v / self.v_eps) + self.B * v


@dataclass(frozen=True)
class FrictionObserver(VTSObserver):
    """The VTS observer (eq. 10) with friction model ``model`` instead of B θ̇."""

    model: StribeckFriction = StribeckFriction()

    def friction(self, theta_dot: float) -> float:
        return self.model.torque(theta_dot)
