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

from .base import HysteresisOperator, require

__all__ = ["Play", "Polynomial", "Stop", "cubic_inverse"]

_EMPTY = np.zeros(0)


def cubic_inverse(k: float, p: float, y: float) -> float:
    """The real root of ``p u³ + k u = y`` (``k > 0, p ≥ 0``), scalar fast path of
    :meth:`Polynomial.inverse` (same operations, so the same bits)."""
    if p == 0.0:
        return y / k
    q = y / (2.0 * p)
    r = k / (3.0 * p)
    a = math.cbrt(abs(q) + math.sqrt(q * q + r * r * r))
    return 2.0 * q / (a * a + r + (r * r) / (a * a))


@dataclass(frozen=True)
class Polynomial(HysteresisOperator):
    """Memoryless spring ``y = k u + p u³`` (``k > 0``, ``p ≥ 0``)."""

    k: float
    p: float = 0.0

    def __post_init__(self) -> None:
        require(math.isfinite(self.k) and self.k > 0, f"Polynomial: need k > 0, got k={self.k}")
        require(math.isfinite(self.p) and self.p >= 0, f"Polynomial: need p >= 0, got p={self.p}")

    @property
    def state_size(self) -> int:
        return 0

    def initial_state(self, u0: float = 0.0) -> np.ndarray:
        return _EMPTY.copy()

    def output(self, u: float, state: np.ndarray) -> float:
        return self.k * u + self.p * u * u * u

    def advance(self, u: float, state: np.ndarray) -> np.ndarray:
        return _EMPTY.copy()

    def output_batch(self, u: np.ndarray, states: np.ndarray) -> np.ndarray:
        u = np.asarray(u, dtype=float)
        return self.k * u + self.p * u**3

    def advance_batch(self, u: np.ndarray, states: np.ndarray) -> np.ndarray:
        return np.zeros((len(np.asarray(u)), 0))

    def step_knots(self, u: float, state: np.ndarray) -> np.ndarray | None:
        return _EMPTY.copy() if self.p == 0.0 else None

    def inverse(self, y: float | np.ndarray) -> float | np.ndarray:
        """Exact inverse of ``k u + p u³``: the single real root of ``p u³ + k u − y = 0``.

        With ``q = y/(2p)`` and ``r = k/(3p)``: ``u = cbrt(q + √(q² + r³)) + cbrt(q − √(q² + r³))``
        in the cancellation-free form ``u = 2q / (a² + r + r²/a²)``,
        ``a = cbrt(|q| + √(q² + r³))``.
        """
        if isinstance(y, float):
            return cubic_inverse(self.k, self.p, y)
        y_arr = np.asarray(y, dtype=float)
        if self.p == 0.0:
            result = y_arr / self.k
        else:
            q = y_arr / (2.0 * self.p)
            r = self.k / (3.0 * self.p)
            a = np.cbrt(np.abs(q) + np.sqrt(q * q + r * r * r))
            result = 2.0 * q / (a * a + r + (r * r) / (a * a))
        return float(result) if np.ndim(result) == 0 else result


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

    @property
    def state_size(self) -> int:
        return 2

    def initial_state(self, u0: float = 0.0) -> np.ndarray:
        return np.array([u0, 0.0])

    def output(self, u: float, state: np.ndarray) -> float:
        y = state[1] + self.stiffness * (u - state[0])
        return min(self.limit, max(-self.limit, y))

    def advance(self, u: float, state: np.ndarray) -> np.ndarray:
        return np.array([u, self.output(u, state)])

    def step_knots(self, u: float, state: np.ndarray) -> np.ndarray | None:
        """Where the clip engages: ``u⁻ + (±limit − y⁻)/stiffness``."""
        u0, y0 = float(state[0]), float(state[1])
        lo, hi = min(u0, u), max(u0, u)
        cand = [u0 + (c - y0) / self.stiffness for c in (-self.limit, self.limit)]
        return np.array(sorted((k for k in cand if lo < k < hi), reverse=u < u0))

    def output_batch(self, u: np.ndarray, states: np.ndarray) -> np.ndarray:
        states = np.asarray(states, dtype=float)
        y = states[:, 1] + self.stiffness * (np.asarray(u, dtype=float) - states[:, 0])
        return np.clip(y, -self.limit, self.limit)

    def advance_batch(self, u: np.ndarray, states: np.ndarray) -> np.ndarray:
        u = np.asarray(u, dtype=float)
        return np.column_stack([u, self.output_batch(u, states)])


@dataclass(frozen=True)
class Play(HysteresisOperator):
    """Play operator (backlash) of half-width ``radius``. State: ``[y⁻]``."""

    radius: float

    def __post_init__(self) -> None:
        require(
            math.isfinite(self.radius) and self.radius >= 0,
            f"Play: need radius >= 0, got radius={self.radius}",
        )

    @property
    def state_size(self) -> int:
        return 1

    def initial_state(self, u0: float = 0.0) -> np.ndarray:
        return np.array([u0])

    def output(self, u: float, state: np.ndarray) -> float:
        return max(u - self.radius, min(u + self.radius, state[0]))

    def advance(self, u: float, state: np.ndarray) -> np.ndarray:
        return np.array([self.output(u, state)])

    def step_knots(self, u: float, state: np.ndarray) -> np.ndarray | None:
        """Where the output starts to follow the input: ``y⁻ + r`` (rising) or ``y⁻ − r``."""
        y0 = float(state[0])
        if y0 + self.radius < u:
            return np.array([y0 + self.radius])
        if y0 - self.radius > u:
            return np.array([y0 - self.radius])
        return _EMPTY.copy()

    def output_batch(self, u: np.ndarray, states: np.ndarray) -> np.ndarray:
        u = np.asarray(u, dtype=float)
        return np.maximum(u - self.radius, np.minimum(u + self.radius, states[:, 0]))

    def advance_batch(self, u: np.ndarray, states: np.ndarray) -> np.ndarray:
        return self.output_batch(u, states)[:, None]
