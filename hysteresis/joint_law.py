"""Torsion–torque laws of a compliant joint: ``τ = h[x] + D ẋ``.

``h`` is any :class:`~hysteresis.base.HysteresisOperator` of the torsion ``x = θ − q``; ``D`` is
the viscous damping of the transmission. The VTS paper's three laws are constructors:

* ``linear(k, D)``:        ``τ = k x + D ẋ``
* ``cubic(k, p, D)``:      ``τ = k x + p x³ + D ẋ``                       (eq. 34)
* ``hysteretic(k, p, c, D, k_stick)``:
  ``τ = k x + p x³ + F + D ẋ`` with ``F`` a stop (Jenkins) element of pre-sliding stiffness
  ``k_stick`` and limit ``c``. ``F → c·sign(ẋ)`` as ``k_stick → ∞`` (eq. 39), but the element
  sticks at rest and carries any ``|F| ≤ c`` instead of chattering; the pre-sliding band is
  ``2c/k_stick``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import kernels as K
from .base import HysteresisOperator, require
from .composite import Parallel
from .elementary import Polynomial, Stop

__all__ = ["JointTorqueLaw"]


@dataclass(frozen=True)
class JointTorqueLaw:
    """``τ(x, ẋ, memory) = torsion_map.output(x, memory) + damping · ẋ``."""

    torsion_map: HysteresisOperator
    damping: float = 0.0

    def __post_init__(self) -> None:
        require(
            isinstance(self.torsion_map, HysteresisOperator),
            "JointTorqueLaw: torsion_map must be a HysteresisOperator",
        )
        require(
            math.isfinite(self.damping) and self.damping >= 0,
            f"JointTorqueLaw: need damping D >= 0, got D={self.damping}",
        )

    @classmethod
    def linear(cls, k: float, D: float = 0.0) -> JointTorqueLaw:
        return cls(Polynomial(k, 0.0), D)

    @classmethod
    def cubic(cls, k: float, p: float, D: float = 0.0) -> JointTorqueLaw:
        return cls(Polynomial(k, p), D)

    @classmethod
    def hysteretic(
        cls, k: float, p: float, c: float, D: float = 0.0, k_stick: float | None = None
    ) -> JointTorqueLaw:
        """Eq. (39) with a sticking Coulomb term; ``k_stick`` defaults to ``1000 k``.

        ``1000 k`` keeps the pre-sliding band (``2c/k_stick``) well below the torsion and
        reproduces MuJoCo's constraint-based ``frictionloss`` stick/slip switching times to
        about a millisecond (``tests/test_plant_references.py``).
        """
        k_stick = 1000.0 * k if k_stick is None else k_stick
        return cls(Parallel((Polynomial(k, p), Stop(k_stick, c))), D)

    @property
    def state_size(self) -> int:
        return self.torsion_map.state_size

    @property
    def memory_names(self) -> tuple[str, ...]:
        return self.torsion_map.memory_names

    def initial_state(self, x0: float = 0.0) -> np.ndarray:
        return self.torsion_map.initial_state(x0)

    def torque(self, x: float, xdot: float, state: np.ndarray) -> float:
        """Transmitted joint torque (eq. 3), pure in ``state``."""
        return K.joint_torque(self.torsion_map.output(x, state), self.damping, xdot)

    def advance(self, x: float, state: np.ndarray) -> np.ndarray:
        """Memory after the torsion reaches ``x``."""
        return self.torsion_map.advance(x, state)

    def describe(self) -> dict[str, float | str]:
        out = {f"map.{k}": v for k, v in self.torsion_map.describe().items()}
        out["D"] = self.damping
        return out
