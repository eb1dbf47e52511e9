"""Dahl friction model (Dahl 1968), integrated in closed form.

    dF/dx = σ (1 − (F/F_c) sgn ẋ)^α

``σ`` is the rest (pre-sliding) stiffness, ``F_c`` the Coulomb force, ``α > 0`` the shape
exponent. Rate independent (only the input path matters) and clockwise (``∮ F dx ≥ 0``); ``|F| ≤
F_c`` is invariant. It does **not** wipe out: minor loops approach the outer one only
asymptotically.

Closed form for a monotone step of length ``d = |x − x⁻|`` and direction ``s = sgn(x − x⁻)``:
with ``w = 1 − s F/F_c ∈ [0, 2]`` and ``a = σ/F_c``, ``dw/dd = −a w^α``, so

    α = 1:  w = w⁻ e^{−a d}
    α ≠ 1:  w = max(0, w⁻^{1−α} − (1 − α) a d)^{1/(1−α)}     (α < 1 reaches w = 0 in finite d)

and ``F = s F_c (1 − w)``. Exact for any step size. State ``[x⁻, F⁻]``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import kernels as K
from .base import HysteresisOperator, require
from .layout import pack, record

__all__ = ["Dahl"]


@dataclass(frozen=True)
class Dahl(HysteresisOperator):
    """Dahl model with rest stiffness ``sigma``, Coulomb force ``fc`` and exponent ``alpha``."""

    sigma: float
    fc: float
    alpha: float = 1.0

    def __post_init__(self) -> None:
        for key in ("sigma", "fc", "alpha"):
            value = getattr(self, key)
            require(math.isfinite(value) and value > 0, f"Dahl: need {key} > 0, got {key}={value}")
        object.__setattr__(self, "params_vector", pack(self))

    @property
    def state_size(self) -> int:
        return len(K.DAHL_MEMORY)

    @property
    def memory_names(self) -> tuple[str, ...]:
        return K.DAHL_MEMORY

    def initial_state(self, u0: float = 0.0) -> np.ndarray:
        return np.array(record(K.DAHL_MEMORY, x=u0, f=0.0))

    def output(self, u: float, state: np.ndarray) -> float:
        return K.dahl_output(self.params_vector, state, u)

    def advance(self, u: float, state: np.ndarray) -> np.ndarray:
        out = np.array(state, dtype=float)
        K.dahl_advance(self.params_vector, out, u)
        return out
