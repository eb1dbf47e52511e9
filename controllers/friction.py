"""Motor friction: Coulomb + viscous + Stribeck, and a VTS observer that uses such a model.

The friction torque opposing the motor velocity v is

    f(v) = [f_c + (f_s − f_c) exp(−(v/v_s)²)] · tanh(v/v_ε) + B v

with Coulomb level ``f_c``, static (break-away) level ``f_s ≥ f_c``, Stribeck velocity ``v_s``,
viscous coefficient ``B`` and the regularisation velocity ``v_ε`` of the sign function (the
plant integrates f as a smooth force; see docs/sensing.md for the stability bound on v_ε).
``f_s = 0`` means "no Stribeck peak" (f_s = f_c).

The levels may differ by direction: ``fc_neg``, ``fs_neg``, ``B_neg`` apply for v < 0 (< 0:
the same as for v > 0).

The same levels are the plant's friction (applied on the motor hinge) and, with its own
parameters, the observer's model f(θ̇) (VTS paper, eq. 10), so the two can differ. The plant's
default is the **exact stick** (``flexbed.sim.drive_kernels.stick_friction``, the one
definition for both backends): at rest the friction carries any drive within the break-away
levels ``[−f_s⁻, f_s⁺]`` and the motor does not move; sliding it is the Stribeck level without
the tanh (flexbed.sim.motor_stick).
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
    fc_neg: float = -1.0
    fs_neg: float = -1.0
    B_neg: float = -1.0

    def __post_init__(self) -> None:
        for key in ("fc", "fs", "B", "fc_neg", "fs_neg", "B_neg"):
            value = getattr(self, key)
            if key.endswith("_neg") and value < 0.0:
                continue  # the same as for v > 0
            require(math.isfinite(value) and value >= 0, f"need friction {key} >= 0, got {value}")
        fc_n, fs_n, _ = self.levels(-1.0)
        fs_n = self.fs if self.fs_neg < 0.0 else self.fs_neg
        for fs, fc, tail in ((self.fs, self.fc, ""), (fs_n, fc_n, "_neg")):
            require(
                fs == 0.0 or fs >= fc,
                f"need static friction fs{tail} >= Coulomb fc{tail} (or fs{tail} = 0: no peak), "
                f"got fs{tail}={fs}, fc{tail}={fc}",
            )
        require(math.isfinite(self.vs) and self.vs > 0, f"need Stribeck vs > 0, got {self.vs}")
        require(
            math.isfinite(self.v_eps) and self.v_eps > 0,
            f"need friction regularisation v_eps > 0, got {self.v_eps}",
        )

    def levels(self, direction: float) -> tuple[float, float, float]:
        """``(f_c, f_s, B)`` for motion in ``direction`` (> 0 or < 0); f_s = f_c if no peak."""
        if direction >= 0.0:
            fc, fs, B = self.fc, self.fs, self.B
        else:
            fc = self.fc if self.fc_neg < 0.0 else self.fc_neg
            fs = self.fs if self.fs_neg < 0.0 else self.fs_neg
            B = self.B if self.B_neg < 0.0 else self.B_neg
        return fc, (fs if fs > 0.0 else fc), B

    @property
    def static_level(self) -> float:
        """The larger break-away torque f_s of the two directions (f_c if no Stribeck peak)."""
        return max(self.levels(1.0)[1], self.levels(-1.0)[1])

    @property
    def has_dry_friction(self) -> bool:
        return self.static_level > 0.0

    def dry_level(self, v: float) -> float:
        """Sliding dry level ``f_c + (f_s − f_c) e^{−(v/v_s)²}`` of the direction of ``v``."""
        fc, fs, _ = self.levels(v)
        return fc + (fs - fc) * math.exp(-((v / self.vs) ** 2))

    def torque(self, v: float) -> float:
        """The regularised friction torque f(v) = level(v) tanh(v/v_ε) + B± v."""
        return self.dry_level(v) * math.tanh(v / self.v_eps) + self.levels(v)[2] * v


@dataclass(frozen=True)
class FrictionObserver(VTSObserver):
    """The VTS observer (eq. 10) with friction model ``model`` instead of B θ̇."""

    model: StribeckFriction = StribeckFriction()

    def friction(self, theta_dot: float) -> float:
        return self.model.torque(theta_dot)
