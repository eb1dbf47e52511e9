"""Maxwell-slip model: N elasto-slide (Jenkins) elements in parallel, plus an optional spring.

Each element ``i`` is a spring of stiffness ``k_i`` in series with a Coulomb slider of break-away
force ``f_i`` (a stop operator)::

    F_i⁺ = clip(F_i⁻ + k_i (x − x⁻), −f_i, f_i),      y = k_0 x + Σ_i F_i

The usual model of harmonic-drive (and other geared) joint hysteresis: a piecewise-linear,
clockwise (``∮ y dx ≥ 0``), rate-independent, wiping-out loop whose tangent stiffness drops from
``k_0 + Σ k_i`` at a reversal to ``k_0`` once every element slips (after ``2 f_i/k_i`` each).
Exact for any monotone step. State: ``[x⁻, F_1, …, F_N]``.

Since ``stop_{k,f}[x] = k (x − play_{f/k}[x])`` it equals the Prandtl–Ishlinskii operator with
``w_0 = k_0 + Σ k_i`` at ``r_0 = 0`` and ``w_i = −k_i`` at ``r_i = f_i/k_i``
(:meth:`MaxwellSlip.to_prandtl_ishlinskii`), which is invertible iff ``k_0 > 0``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import kernels as K
from .base import HysteresisOperator, require
from .layout import pack
from .prandtl_ishlinskii import PrandtlIshlinskii

__all__ = ["MaxwellSlip"]


@dataclass(frozen=True)
class MaxwellSlip(HysteresisOperator):
    """``y = k_0 x + Σ stop_{k_i, f_i}[x]`` with ``stiffness = (k_i)``, ``limits = (f_i)``."""

    stiffness: tuple[float, ...]
    limits: tuple[float, ...]
    linear_stiffness: float = 0.0

    def __post_init__(self) -> None:
        name = "MaxwellSlip"
        object.__setattr__(self, "stiffness", tuple(float(k) for k in self.stiffness))
        object.__setattr__(self, "limits", tuple(float(f) for f in self.limits))
        k, f = self.stiffness, self.limits
        require(len(k) > 0, f"{name}: need at least one element")
        require(
            len(k) == len(f),
            f"{name}: stiffness and limits must have equal length, got {len(k)} and {len(f)}",
        )
        for i, (ki, fi) in enumerate(zip(k, f, strict=True)):
            require(math.isfinite(ki) and ki > 0, f"{name}: need k_{i} > 0, got k_{i}={ki}")
            require(math.isfinite(fi) and fi >= 0, f"{name}: need f_{i} >= 0, got f_{i}={fi}")
        k0 = self.linear_stiffness
        require(math.isfinite(k0) and k0 >= 0, f"{name}: need linear_stiffness >= 0, got {k0}")
        object.__setattr__(self, "_k", np.array(k))
        object.__setattr__(self, "_f", np.array(f))
        object.__setattr__(self, "params_vector", pack(self))

    @classmethod
    def from_breakaway(
        cls, stiffness: tuple[float, ...], slip_displacements: tuple[float, ...], k0: float = 0.0
    ) -> MaxwellSlip:
        """Elements given by stiffness ``k_i`` and the deflection ``Δ_i = f_i/k_i`` at which they
        slip (how harmonic-drive data are usually quoted)."""
        f = tuple(k * d for k, d in zip(stiffness, slip_displacements, strict=True))
        return cls(tuple(stiffness), f, k0)

    @property
    def state_size(self) -> int:
        return K.MS_MEM_FORCES + len(self.stiffness)  # the forces run to the end

    @property
    def memory_names(self) -> tuple[str, ...]:
        x, forces = K.MAXWELL_SLIP_MEMORY  # x, then one force per element
        return (x, *(f"{forces}[{i}]" for i in range(len(self.stiffness))))

    def initial_state(self, u0: float = 0.0) -> np.ndarray:
        """Input at ``u0`` with every element unloaded."""
        out = np.zeros(self.state_size)
        out[K.MS_MEM_X] = float(u0)
        return out

    def output(self, u: float, state: np.ndarray) -> float:
        return K.maxwell_slip_output(self.params_vector, state, u)

    def advance(self, u: float, state: np.ndarray) -> np.ndarray:
        out = np.array(state, dtype=float)
        K.maxwell_slip_advance(self.params_vector, out, u)
        return out

    def step_knots(self, u: float, state: np.ndarray) -> np.ndarray:
        """Inputs at which an element starts to slip: ``x⁻ + (±f_i − F_i)/k_i``."""
        x0, forces = float(state[K.MS_MEM_X]), state[K.MS_MEM_FORCES :]
        cand = np.concatenate(
            [x0 + (self._f - forces) / self._k, x0 + (-self._f - forces) / self._k]
        )
        lo, hi = min(x0, u), max(x0, u)
        knots = np.sort(cand[(cand > lo) & (cand < hi)])
        return knots if u > x0 else knots[::-1]

    def to_prandtl_ishlinskii(self) -> PrandtlIshlinskii:
        """The equivalent PI operator (elements sorted by ``f_i/k_i``; equal radii merged)."""
        radii = self._f / self._k
        order = np.argsort(radii, kind="stable")
        r_list, w_list = [0.0], [self.linear_stiffness + float(np.sum(self._k))]
        for i in order:
            if radii[i] == r_list[-1]:
                w_list[-1] -= float(self._k[i])
            else:
                r_list.append(float(radii[i]))
                w_list.append(-float(self._k[i]))
        return PrandtlIshlinskii(tuple(r_list), tuple(w_list))

    def pi_state(self, state: np.ndarray) -> np.ndarray:
        """PI memory matching ``state``: plays ``z_i = x − F_i/k_i``."""
        x = float(state[K.MS_MEM_X])
        radii = self._f / self._k
        order = np.argsort(radii, kind="stable")
        z = [x]
        last = 0.0
        for i in order:
            if radii[i] != last:
                z.append(x - float(state[K.MS_MEM_FORCES + i]) / float(self._k[i]))
                last = float(radii[i])
        return np.array(z)

    def describe(self) -> dict[str, float | str]:
        return {
            "model": "MaxwellSlip",
            "n": len(self.stiffness),
            "stiffness": ",".join(f"{k:.6g}" for k in self.stiffness),
            "limits": ",".join(f"{f:.6g}" for f in self.limits),
            "linear_stiffness": self.linear_stiffness,
        }
