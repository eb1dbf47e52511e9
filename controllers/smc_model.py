"""The one-link plant as the SMC controllers know it (SMC paper, eq. 1–2 and 11), and the design.

Plant (paper eq. 1–2 specialised to the one-link example, eq. 11)::

    ẋ1 = x2,   ẋ2 = −a1 x2 + a2 φ(x) − a3 sin x1 + u,   u = f(v)   (extended hysteresis)

The controller writes the command ``v``; the actuator delivers ``u``. With nominal ``â_i`` and
``|Δa_i| ≤ δ_a â_i`` the drift's deviation is bounded by
``ρ(x) = δ_a (â1 |x2| + â2 |φ| + â3 |sin x1|)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from hysteresis import require
from hysteresis.layout import choices, pack

from . import kernels as K

__all__ = [
    "DELTA_A", "DELTA_C", "DELTA_M", "EPSILON", "ETA", "KAPPA", "LAMBDA",
    "OneLinkModel", "PhiKind", "PhiTerm", "phi", "phi_code",
]  # fmt: skip

PhiKind = Literal["x1cos", "x2sqcos", "none"]

#: The SMC paper's Section 5 design, the defaults of the controllers, the uncertainty box and
#: the scenarios (flexbed.scenarios.smc): surface slope λ, boundary layer ε, reaching margin η,
#: smallest Θ κ, and the relative bounds δ_a (plant a_i), δ_m (slopes), δ_c (intercepts).
LAMBDA, EPSILON, ETA, KAPPA = 7.0, 0.05, 0.2, 1.0
DELTA_A, DELTA_M, DELTA_C = 0.25, 0.15, 0.35


def phi_code(kind: PhiKind) -> float:
    """Kernel code of a φ kind (its index among :data:`PhiKind`'s choices)."""
    return float(choices(OneLinkModel, "phi").index(kind))


def phi(kind: PhiKind, x1: float, x2: float) -> float:
    """The paper's illegible middle term: ``x1 cos x1``, ``x2² cos x1`` or 0."""
    return K.phi_term(phi_code(kind), x1, x2)


@dataclass(frozen=True)
class PhiTerm:
    """``φ(x1, x2)`` of one kind as a callable (the plant's generalized force ``a2 φ``)."""

    kind: PhiKind

    def __post_init__(self) -> None:
        object.__setattr__(self, "code", phi_code(self.kind))

    def __call__(self, x1: float, x2: float) -> float:
        return K.phi_term(self.code, x1, x2)


@dataclass(frozen=True)
class OneLinkModel:
    """Nominal one-link model of eq. (11) as the controller knows it, and its uncertainty.

    ``a1 = 1/T``, ``a2 = m a``, ``a3 = m g a`` (T = 1 s, m = 1 kg, a = 3.5 m); every ``a_i``
    may deviate by ``delta_a·a_i``.
    """

    a1: float = 1.0
    a2: float = 3.5
    a3: float = 9.81 * 3.5
    phi: PhiKind = "x1cos"
    delta_a: float = DELTA_A

    def __post_init__(self) -> None:
        for name in ("a1", "a2", "a3", "delta_a"):
            value = getattr(self, name)
            require(
                math.isfinite(value) and value >= 0,
                f"OneLinkModel: need {name} >= 0, got {value}",
            )
        require(
            self.phi in ("x1cos", "x2sqcos", "none"),
            f"OneLinkModel: phi must be x1cos, x2sqcos or none, got {self.phi!r}",
        )
        object.__setattr__(self, "params_vector", pack(self))

    def drift(self, x1: float, x2: float) -> tuple[float, float]:
        """Nominal ``ẋ2`` without input, and the bound ``ρ`` on its deviation."""
        return K.one_link_drift(self.params_vector, 0, x1, x2)
