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

from .base import HysteresisOperator, require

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

    @property
    def state_size(self) -> int:
        return 2

    def initial_state(self, u0: float = 0.0) -> np.ndarray:
        return np.array([float(u0), 0.0])

    def _w(self, w0: np.ndarray | float, d: np.ndarray | float) -> np.ndarray | float:
        a = self.sigma / self.fc
        if self.alpha == 1.0:
            return w0 * np.exp(-a * d)
        e = 1.0 - self.alpha
        with np.errstate(divide="ignore"):
            base = np.maximum(np.power(w0, e) - e * a * d, 0.0)
            return np.power(base, 1.0 / e)

    def output(self, u: float, state: np.ndarray) -> float:
        x0, f0 = float(state[0]), float(state[1])
        d = u - x0
        if d == 0.0:
            return f0
        s = 1.0 if d > 0 else -1.0
        w0 = max(0.0, 1.0 - s * f0 / self.fc)
        return s * self.fc * (1.0 - float(self._w(w0, abs(d))))

    def advance(self, u: float, state: np.ndarray) -> np.ndarray:
        return np.array([float(u), self.output(u, state)])

    def output_batch(self, u: np.ndarray, states: np.ndarray) -> np.ndarray:
        u = np.asarray(u, dtype=float)
        states = np.asarray(states, dtype=float).reshape(len(u), 2)
        d = u - states[:, 0]
        s = np.where(d >= 0, 1.0, -1.0)
        w0 = np.maximum(0.0, 1.0 - s * states[:, 1] / self.fc)
        y = s * self.fc * (1.0 - self._w(w0, np.abs(d)))
        return np.where(d == 0.0, states[:, 1], y)

    def advance_batch(self, u: np.ndarray, states: np.ndarray) -> np.ndarray:
        u = np.asarray(u, dtype=float)
        return np.column_stack([u, self.output_batch(u, states)])
