"""Bouc–Wen hysteresis, integrated per input increment (rate independent by construction).

    y = α k u + (1 − α) k z,      dz = (A − (β sgn(du·z) + γ) |z|^n) du

Parameters: stiffness ``k > 0``, stiffness ratio ``α ∈ [0, 1]`` (``ratio``), ``A > 0``, ``n > 0``
and ``β, γ`` with ``β + γ > 0`` and ``β ≥ |γ|`` (bounded, clockwise loops; then
``|z| ≤ z_max = (A/(β + γ))^{1/n}`` is invariant). State ``[u⁻, z⁻]``.

**Integration scheme.** ``dz/du`` depends on ``du`` only through its sign, so over a monotone step
of length ``d`` and direction ``s`` the variable ``ζ = s z`` obeys the direction-free ODE

    dζ/dd = A − (β sgn ζ + γ) |ζ|^n,     d ∈ [0, |u − u⁻|].

* ``n = 1``: the ODE is linear on each side of ``ζ = 0`` and is solved **exactly**
  (exponentials, with the crossing of ``ζ = 0`` located in closed form): one big step equals many
  small ones to rounding.
* ``n ≠ 1``: classical RK4 in ``d`` with ``m = ⌈d / max_substep⌉`` equal sub-steps. Measured
  (``tests/test_hysteresis_dahl_bouc_wen.py``, unit step, ``A = 2, β = 0.7, γ = 0.3``): where
  ``ζ`` keeps its sign the error is fourth order (halving ``max_substep`` divides it by 16–19;
  ``n = 2``: 8.5e-6 at 0.1, 4.9e-7 at 0.05, 1.8e-9 at 0.0125); a step that crosses ``ζ = 0``,
  where ``β sgn ζ |ζ|^n`` has a kink, converges more slowly (ratios 4–6; ``n = 2``: 2.8e-6 at
  0.1, 2.7e-8 at 0.0125). Time never enters, so the output is exactly rate independent;
  splitting a step changes it only by this integration error.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import kernels as K
from .base import HysteresisOperator, require
from .layout import pack, record

__all__ = ["BoucWen"]


@dataclass(frozen=True)
class BoucWen(HysteresisOperator):
    """Bouc–Wen model ``y = ratio·k·u + (1 − ratio)·k·z``."""

    k: float = 1.0
    ratio: float = 0.1
    A: float = 1.0
    beta: float = 0.5
    gamma: float = 0.5
    n: float = 1.0
    max_substep: float = 0.01

    def __post_init__(self) -> None:
        name = "BoucWen"
        for key in ("k", "ratio", "A", "beta", "gamma", "n", "max_substep"):
            value = getattr(self, key)
            require(
                isinstance(value, (int, float)) and math.isfinite(value),
                f"{name}: {key} must be finite, got {key}={value!r}",
            )
        require(self.k > 0, f"{name}: need k > 0, got k={self.k}")
        require(0 <= self.ratio <= 1, f"{name}: need 0 <= ratio <= 1, got ratio={self.ratio}")
        require(self.A > 0, f"{name}: need A > 0, got A={self.A}")
        require(self.n > 0, f"{name}: need n > 0, got n={self.n}")
        require(self.max_substep > 0, f"{name}: need max_substep > 0, got {self.max_substep}")
        require(
            self.beta + self.gamma > 0 and self.beta >= abs(self.gamma),
            f"{name}: need beta + gamma > 0 and beta >= |gamma| (bounded clockwise loops), "
            f"got beta={self.beta}, gamma={self.gamma}",
        )
        object.__setattr__(self, "params_vector", pack(self))

    @property
    def z_max(self) -> float:
        """Bound of the invariant set ``|z| ≤ (A/(β + γ))^{1/n}``."""
        return (self.A / (self.beta + self.gamma)) ** (1.0 / self.n)

    @property
    def state_size(self) -> int:
        return len(K.BOUC_WEN_MEMORY)

    @property
    def memory_names(self) -> tuple[str, ...]:
        return K.BOUC_WEN_MEMORY

    def initial_state(self, u0: float = 0.0) -> np.ndarray:
        return np.array(record(K.BOUC_WEN_MEMORY, x=u0, z=0.0))

    def output(self, u: float, state: np.ndarray) -> float:
        return K.bouc_wen_output(self.params_vector, state, u)

    def advance(self, u: float, state: np.ndarray) -> np.ndarray:
        out = np.array(state, dtype=float)
        K.bouc_wen_advance(self.params_vector, out, u)
        return out
