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

from .base import HysteresisOperator, require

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

    @property
    def z_max(self) -> float:
        """Bound of the invariant set ``|z| ≤ (A/(β + γ))^{1/n}``."""
        return (self.A / (self.beta + self.gamma)) ** (1.0 / self.n)

    @property
    def state_size(self) -> int:
        return 2

    def initial_state(self, u0: float = 0.0) -> np.ndarray:
        return np.array([float(u0), 0.0])

    # ------------------------------------------------------------------------ ζ-ODE along a step
    def _zeta_exact(self, zeta: np.ndarray, d: np.ndarray) -> np.ndarray:
        """Exact solution for ``n = 1`` (vectorised)."""
        A, bg, lam = self.A, self.beta + self.gamma, self.beta - self.gamma
        zeta, d = np.broadcast_arrays(np.asarray(zeta, float), np.asarray(d, float))
        # distance needed to reach ζ = 0 from ζ < 0:  A − λ ζ > 0 there
        with np.errstate(divide="ignore", invalid="ignore"):
            if lam > 0:
                d0 = np.log1p(-zeta * lam / A) / lam
            else:
                d0 = -zeta / A
        neg = zeta < 0
        d0 = np.where(neg, d0, 0.0)
        stays_neg = neg & (d < d0)
        if lam > 0:
            z_neg = A / lam + (zeta - A / lam) * np.exp(-lam * d)
        else:
            z_neg = zeta + A * d
        start = np.where(neg, 0.0, zeta)
        rest = np.maximum(d - d0, 0.0)
        z_inf = A / bg
        z_pos = z_inf + (start - z_inf) * np.exp(-bg * rest)
        return np.where(stays_neg, np.minimum(z_neg, 0.0), z_pos)

    def _rhs(self, zeta: np.ndarray) -> np.ndarray:
        return self.A - (self.beta * np.sign(zeta) + self.gamma) * np.abs(zeta) ** self.n

    def _zeta_rk4(self, zeta: np.ndarray, d: np.ndarray) -> np.ndarray:
        """RK4 with ``⌈d/max_substep⌉`` equal sub-steps per element (vectorised, masked)."""
        zeta = np.array(zeta, dtype=float, ndmin=1)
        d = np.array(d, dtype=float, ndmin=1)
        m = np.maximum(np.ceil(d / self.max_substep), 1.0)
        h = d / m
        for j in range(int(m.max()) if m.size else 0):
            active = j < m
            k1 = self._rhs(zeta)
            k2 = self._rhs(zeta + 0.5 * h * k1)
            k3 = self._rhs(zeta + 0.5 * h * k2)
            k4 = self._rhs(zeta + h * k3)
            zeta = np.where(active, zeta + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4), zeta)
        return zeta

    def _z_after(self, z0: np.ndarray, du: np.ndarray) -> np.ndarray:
        s = np.where(du >= 0, 1.0, -1.0)
        d = np.abs(du)
        zeta = self._zeta_exact(s * z0, d) if self.n == 1.0 else self._zeta_rk4(s * z0, d)
        return np.where(du == 0.0, z0, s * zeta)

    # ------------------------------------------------------------------------ interface
    def _y(self, u: np.ndarray | float, z: np.ndarray | float) -> np.ndarray | float:
        return self.ratio * self.k * u + (1.0 - self.ratio) * self.k * z

    def _z_scalar(self, u: float, state: np.ndarray) -> float:
        z0, du = float(state[1]), float(u) - float(state[0])
        if du == 0.0:
            return z0
        if self.n != 1.0:
            return float(self._z_after(np.array([z0]), np.array([du]))[0])
        # n = 1, same formulas as _zeta_exact in scalar arithmetic
        s = 1.0 if du > 0 else -1.0
        zeta, d = s * z0, abs(du)
        A, bg, lam = self.A, self.beta + self.gamma, self.beta - self.gamma
        if zeta < 0:
            d0 = math.log1p(-zeta * lam / A) / lam if lam > 0 else -zeta / A
            if d < d0:
                z_neg = A / lam + (zeta - A / lam) * math.exp(-lam * d) if lam > 0 else zeta + A * d
                return s * min(z_neg, 0.0)
            zeta, d = 0.0, d - d0
        z_inf = A / bg
        return s * (z_inf + (zeta - z_inf) * math.exp(-bg * d))

    def output(self, u: float, state: np.ndarray) -> float:
        return float(self._y(u, self._z_scalar(u, state)))

    def advance(self, u: float, state: np.ndarray) -> np.ndarray:
        return np.array([float(u), self._z_scalar(u, state)])

    def output_batch(self, u: np.ndarray, states: np.ndarray) -> np.ndarray:
        u = np.asarray(u, dtype=float)
        states = np.asarray(states, dtype=float).reshape(len(u), 2)
        return self._y(u, self._z_after(states[:, 1], u - states[:, 0]))

    def advance_batch(self, u: np.ndarray, states: np.ndarray) -> np.ndarray:
        u = np.asarray(u, dtype=float)
        states = np.asarray(states, dtype=float).reshape(len(u), 2)
        return np.column_stack([u, self._z_after(states[:, 1], u - states[:, 0])])
