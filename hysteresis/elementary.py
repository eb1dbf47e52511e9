"""Memoryless polynomial springs and the elementary play and stop operators.

Polynomial spring (VTS paper, eq. 34): ``y = k u + p u³``. Memoryless; strictly increasing for
``k > 0, p ≥ 0``, so its inverse exists and is computed in closed form (Cardano).

Stop operator (elastic–perfectly-plastic, a Jenkins element: a spring of stiffness ``k_s`` in
series with a Coulomb slider of limit ``c``)::

    y = clip(y⁻ + k_s (u − u⁻), −c, c)

Exact for any step along a monotone input. As ``k_s → ∞`` it tends to ``c·sign(u̇)`` with true
sticking: at rest it carries any value in ``[−c, c]``. Its pre-sliding displacement is
``2c/k_s`` peak to peak.

Play operator (backlash of half-width ``r``)::

    y = max(u − r, min(u + r, y⁻))

Both are rate-independent and obey ``stop_r(u) + play_r(u) = u`` for unit stiffness and a
consistent initial state.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import kernels as K
from .base import HysteresisOperator, require
from .kernels import cubic_inverse
from .layout import pack, record

__all__ = ["Play", "Polynomial", "Stop", "cubic_inverse"]

_EMPTY = np.zeros(0)


@dataclass(frozen=True)
class Polynomial(HysteresisOperator):
    """Memoryless spring ``y = k u + p u³`` (``k > 0``, ``p ≥ 0``)."""

    k: float
    p: float = 0.0

    def __post_init__(self) -> None:
        require(math.isfinite(self.k) and self.k > 0, f"Polynomial: need k > 0, got k={self.k}")
        require(math.isfinite(self.p) and self.p >= 0, f"Polynomial: need p >= 0, got p={self.p}")
        object.__setattr__(self, "params_vector", pack(self))

    @property
    def state_size(self) -> int:
        return 0

    def initial_state(self, u0: float = 0.0) -> np.ndarray:
        return _EMPTY.copy()

    def output(self, u: float, state: np.ndarray) -> float:
        return K.polynomial_output(self.params_vector, state, u)

    def advance(self, u: float, state: np.ndarray) -> np.ndarray:
        return _EMPTY.copy()

    def step_knots(self, u: float, state: np.ndarray) -> np.ndarray | None:
        return _EMPTY.copy() if self.p == 0.0 else None

    def inverse(self, y: float | np.ndarray) -> float | np.ndarray:
        """Exact inverse of ``k u + p u³``: the single real root of ``p u³ + k u − y = 0``.

        With ``q = y/(2p)`` and ``r = k/(3p)``: ``u = cbrt(q + √(q² + r³)) + cbrt(q − √(q² + r³))``
        in the cancellation-free form ``u = 2q / (a² + r + r²/a²)``,
        ``a = cbrt(|q| + √(q² + r³))``.
        """
        if np.ndim(y) == 0:
            return cubic_inverse(self.k, self.p, float(y))
        y_arr = np.asarray(y, dtype=float)
        flat = [cubic_inverse(self.k, self.p, float(v)) for v in y_arr.ravel()]
        return np.array(flat).reshape(y_arr.shape)


@dataclass(frozen=True)
class Stop(HysteresisOperator):
    """Stop operator / Jenkins element: stiffness ``stiffness``, output limit ``limit``.

    State: ``[u⁻, y⁻]``.
    """

    stiffness: float
    limit: float

    def __post_init__(self) -> None:
        require(
            math.isfinite(self.stiffness) and self.stiffness > 0,
            f"Stop: need stiffness > 0, got stiffness={self.stiffness}",
        )
        require(
            math.isfinite(self.limit) and self.limit >= 0,
            f"Stop: need limit >= 0, got limit={self.limit}",
        )
        object.__setattr__(self, "params_vector", pack(self))

    @property
    def state_size(self) -> int:
        return len(K.STOP_MEMORY)

    @property
    def memory_names(self) -> tuple[str, ...]:
        return K.STOP_MEMORY

    def initial_state(self, u0: float = 0.0) -> np.ndarray:
        return np.array(record(K.STOP_MEMORY, x=u0, y=0.0))

    def output(self, u: float, state: np.ndarray) -> float:
        return K.stop_output(self.params_vector, state, u)

    def advance(self, u: float, state: np.ndarray) -> np.ndarray:
        out = np.array(state, dtype=float)
        K.stop_advance(self.params_vector, out, u)
        return out

    def step_knots(self, u: float, state: np.ndarray) -> np.ndarray | None:
        """Where the clip engages: ``u⁻ + (±limit − y⁻)/stiffness``."""
        u0, y0 = float(state[K.STOP_MEM_X]), float(state[K.STOP_MEM_Y])
        lo, hi = min(u0, u), max(u0, u)
        cand = [u0 + (c - y0) / self.stiffness for c in (-self.limit, self.limit)]
        return np.array(sorted((k for k in cand if lo < k < hi), reverse=u < u0))


@dataclass(frozen=True)
class Play(HysteresisOperator):
    """Play operator (backlash) of half-width ``radius``. State: ``[y⁻]``."""

    radius: float

    def __post_init__(self) -> None:
        require(
            math.isfinite(self.radius) and self.radius >= 0,
            f"Play: need radius >= 0, got radius={self.radius}",
        )
        object.__setattr__(self, "params_vector", pack(self))

    @property
    def state_size(self) -> int:
        return len(K.PLAY_MEMORY)

    @property
    def memory_names(self) -> tuple[str, ...]:
        return K.PLAY_MEMORY

    def initial_state(self, u0: float = 0.0) -> np.ndarray:
        return np.array(record(K.PLAY_MEMORY, y=u0))

    def output(self, u: float, state: np.ndarray) -> float:
        return K.play_output(self.params_vector, state, u)

    def advance(self, u: float, state: np.ndarray) -> np.ndarray:
        out = np.array(state, dtype=float)
        K.play_advance(self.params_vector, out, u)
        return out

    def step_knots(self, u: float, state: np.ndarray) -> np.ndarray | None:
        """Where the output starts to follow the input: ``y⁻ + r`` (rising) or ``y⁻ − r``."""
        y0 = float(state[K.PLAY_MEM_Y])
        if y0 + self.radius < u:
            return np.array([y0 + self.radius])
        if y0 - self.radius > u:
            return np.array([y0 - self.radius])
        return _EMPTY.copy()
