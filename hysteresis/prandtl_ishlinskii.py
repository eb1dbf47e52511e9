"""Prandtl–Ishlinskii operator: a weighted superposition of play operators.

    y = Σ_{i=0}^{n} w_i F_{r_i}[u],    0 ≤ r_0 < r_1 < … < r_n,
    F_r[u]: z⁺ = max(u − r, min(u + r, z⁻))    (play / backlash of half-width r)

State: the play outputs ``z_i`` (``|z_i − u⁻| ≤ r_i``). Exact for any monotone step, rate
independent, wiping out (a monotone move from ``u_a`` to ``u_b`` with inner excursions that stay in
``[u_a, u_b]`` leaves the same memory as the direct move). With positive weights the loop is
counter-clockwise (``∮ y du ≤ 0``).

**Inverse** (Krasnosel'skii–Pokrovskii, Kuhnen 2003). With ``r_0 = 0`` and all partial sums
``W_i = Σ_{j≤i} w_j > 0`` the initial loading curve ``φ(r) = Σ_i w_i (r − r_i)⁺`` is strictly
increasing and the inverse is again a PI operator, with

    r'_i = φ(r_i) = Σ_{j≤i} w_j (r_i − r_j),   w'_0 = 1/w_0,   w'_i = −w_i / (W_i W_{i−1}),

and memory ``z'_i = W_i z_i + Σ_{j>i} w_j z_j`` (so ``z'_0 = y``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import kernels as K
from .base import HysteresisOperator, require
from .layout import pack

__all__ = ["PrandtlIshlinskii"]


@dataclass(frozen=True)
class PrandtlIshlinskii(HysteresisOperator):
    """``y = Σ w_i play_{r_i}[u]``; ``radii`` strictly increasing from ``≥ 0``, finite weights."""

    radii: tuple[float, ...]
    weights: tuple[float, ...]

    def __post_init__(self) -> None:
        name = "PrandtlIshlinskii"
        object.__setattr__(self, "radii", tuple(float(r) for r in self.radii))
        object.__setattr__(self, "weights", tuple(float(w) for w in self.weights))
        r, w = self.radii, self.weights
        require(len(r) > 0, f"{name}: need at least one play operator")
        require(
            len(r) == len(w),
            f"{name}: radii and weights must have equal length, got {len(r)} and {len(w)}",
        )
        require(all(math.isfinite(x) for x in r + w), f"{name}: radii and weights must be finite")
        require(r[0] >= 0, f"{name}: need radii >= 0, got r_0={r[0]}")
        bad = [i for i in range(1, len(r)) if not r[i] > r[i - 1]]
        require(
            not bad,
            f"{name}: radii must be strictly increasing, "
            + (f"got r_{bad[0] - 1}={r[bad[0] - 1]} >= r_{bad[0]}={r[bad[0]]}" if bad else ""),
        )
        object.__setattr__(self, "_r", np.array(r))
        object.__setattr__(self, "_w", np.array(w))
        object.__setattr__(self, "params_vector", pack(self))

    @classmethod
    def uniform(
        cls, n: int, r_max: float, w0: float = 1.0, total: float = 1.0
    ) -> PrandtlIshlinskii:
        """``n`` plays, radii ``0 … r_max`` evenly spaced, weight ``w0`` on ``r = 0`` and
        ``total/(n−1)`` on each of the others."""
        require(n >= 2, f"PrandtlIshlinskii.uniform: need n >= 2, got n={n}")
        radii = tuple(np.linspace(0.0, r_max, n))
        return cls(radii, (w0,) + (total / (n - 1),) * (n - 1))

    @property
    def state_size(self) -> int:
        return len(self.radii)

    @property
    def memory_names(self) -> tuple[str, ...]:
        return tuple(f"play[{i}]" for i in range(len(self.radii)))  # each play's output

    def initial_state(self, u0: float = 0.0) -> np.ndarray:
        """Every play at rest at ``u0`` (a demagnetised virgin state)."""
        return np.full(len(self.radii), float(u0))

    def output(self, u: float, state: np.ndarray) -> float:
        return K.prandtl_ishlinskii_output(self.params_vector, state, u)

    def advance(self, u: float, state: np.ndarray) -> np.ndarray:
        out = np.array(state, dtype=float)
        K.prandtl_ishlinskii_advance(self.params_vector, out, u)
        return out

    def step_knots(self, u: float, state: np.ndarray) -> np.ndarray:
        """Inputs at which a play starts to move: ``z_i + r_i`` (rising) or ``z_i − r_i``."""
        z = np.asarray(state, dtype=float)
        up, down = z + self._r, z - self._r
        knots = np.concatenate([up[up < u], down[down > u]])
        return np.sort(knots) if knots.size and knots[0] < u else np.sort(knots)[::-1]

    def loading_curve(self, r: float | np.ndarray) -> float | np.ndarray:
        """Initial loading curve ``φ(r) = Σ w_i (r − r_i)⁺`` (output from the virgin state at 0
        when the input rises to ``r``)."""
        rr = np.asarray(r, dtype=float)[..., None]
        out = np.maximum(rr - self._r, 0.0) @ self._w
        return float(out) if np.ndim(out) == 0 else out

    # ----------------------------------------------------------------------------- inverse
    def _check_invertible(self) -> np.ndarray:
        W = np.cumsum(self._w)
        require(
            self.radii[0] == 0.0,
            f"PrandtlIshlinskii inverse: need r_0 = 0 (a linear part), got r_0={self.radii[0]}",
        )
        bad = np.flatnonzero(W <= 0)
        require(
            bad.size == 0,
            "PrandtlIshlinskii inverse: need every partial weight sum W_i = Σ_{j<=i} w_j > 0, "
            + (f"got W_{bad[0]}={W[bad[0]]}" if bad.size else ""),
        )
        return W

    def inverse_operator(self) -> PrandtlIshlinskii:
        """The PI operator ``H⁻¹`` with ``H⁻¹[H[u]] = u`` ; see :meth:`inverse_state`."""
        W = self._check_invertible()
        r, w = self._r, self._w
        r_inv = np.array([np.sum(w[: i + 1] * (r[i] - r[: i + 1])) for i in range(len(r))])
        w_inv = np.empty_like(w)
        w_inv[0] = 1.0 / w[0]
        w_inv[1:] = -w[1:] / (W[1:] * W[:-1])
        return PrandtlIshlinskii(tuple(r_inv), tuple(w_inv))

    def inverse_state(self, state: np.ndarray) -> np.ndarray:
        """Inverse memory matching ``state``: ``z'_i = W_i z_i + Σ_{j>i} w_j z_j``."""
        W = self._check_invertible()
        z = np.asarray(state, dtype=float)
        wz = self._w * z
        tail = np.concatenate([np.cumsum(wz[::-1])[::-1][1:], [0.0]])
        return W * z + tail

    def inverse(self, y: float, state: np.ndarray) -> float:
        """Input ``u`` with ``output(u, state) = y`` (a monotone move from the memory's input)."""
        return self.inverse_operator().output(y, self.inverse_state(state))

    def describe(self) -> dict[str, float | str]:
        return {
            "model": "PrandtlIshlinskii",
            "n": len(self.radii),
            "radii": ",".join(f"{r:.6g}" for r in self.radii),
            "weights": ",".join(f"{w:.6g}" for w in self.weights),
        }
