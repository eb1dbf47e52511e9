"""The linearised two-mass model of one flexible joint, and the zoo's one tuning rule.

**Model** (VTS paper eqs. 1–3 with h(x) ≈ k x, x = θ − q, link load d)::

    J θ̈ = u − k x − D ẋ − B θ̇,     H q̈ = k x + D ẋ − d,     ḋ = 0

state ``[θ, θ̇, q, q̇]`` (``with_load``: ``[θ, θ̇, q, q̇, d]``), input u, zero-order hold at the
control period T (``Φ = e^{AT}``, ``Γ = ∫₀ᵀ e^{As} ds B``).

**Tuning rule** (the same for every entry of the zoo, never tuned per case): all designs use
the nominal model (Table I's J, k, D, B; the link inertia ``H_NOMINAL`` = 1 kg m², the
geometric mean of the specified range [0.5, 2], never the case's true H) and place

* every closed-loop bandwidth at ω_c = ω_lr, the locked-rotor (anti-resonance) frequency
  ``√(k/H)`` of the nominal model (= 100 rad/s for Table I, where Kp = J ω_c² and
  Kd = 2 J ω_c reproduce the paper's gains 10⁴ and 200);
* every observer bandwidth at ω_o = ``OBSERVER_RATIO`` · ω_lr (the common "observer three
  times faster than the loop" rule);
* integral action at ω_i = ω_c / ``INTEGRAL_RATIO`` (Ki = Kp ω_i = 4 Kp for Table I).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from hysteresis import require

__all__ = [
    "H_NOMINAL",
    "INTEGRAL_RATIO",
    "OBSERVER_RATIO",
    "TwoMassModel",
    "riccati_doubling",
]

#: Nominal link inertia of every design [kg m²]: √(0.5 · 2), the geometric mean of Table I's
#: range, so the design is off by at most a factor 2 either way.
H_NOMINAL = 1.0
OBSERVER_RATIO = 3.0
INTEGRAL_RATIO = 25.0


@dataclass(frozen=True)
class TwoMassModel:
    """Nominal linear two-mass model at control period ``T``."""

    J: float
    H: float
    k: float
    D: float
    B: float
    T: float

    def __post_init__(self) -> None:
        for name in ("J", "H", "k", "T"):
            v = getattr(self, name)
            require(math.isfinite(v) and v > 0, f"TwoMassModel: need {name} > 0, got {v}")
        for name in ("D", "B"):
            v = getattr(self, name)
            require(math.isfinite(v) and v >= 0, f"TwoMassModel: need {name} >= 0, got {v}")

    # --------------------------------------------------------------- the tuning rule
    @property
    def omega_lr(self) -> float:
        """Locked-rotor frequency √(k/H) [rad/s]."""
        return math.sqrt(self.k / self.H)

    @property
    def omega_c(self) -> float:
        """Closed-loop bandwidth of every controller [rad/s]."""
        return self.omega_lr

    @property
    def omega_o(self) -> float:
        """Bandwidth of every observer [rad/s]."""
        return OBSERVER_RATIO * self.omega_lr

    @property
    def omega_i(self) -> float:
        """Corner of every integral action [rad/s]."""
        return self.omega_c / INTEGRAL_RATIO

    def pd_gains(self) -> tuple[float, float]:
        """Motor PD with both poles at −ω_c: ``Kp = J ω_c²``, ``Kd = 2 J ω_c``."""
        return self.J * self.omega_c**2, 2.0 * self.J * self.omega_c

    # --------------------------------------------------------------- the model
    def continuous(self, with_load: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """``(A, B)`` of ẋ = A x + B u."""
        J, H, k, D, B = self.J, self.H, self.k, self.D, self.B
        A = np.array(
            [
                [0.0, 1.0, 0.0, 0.0],
                [-k / J, -(D + B) / J, k / J, D / J],
                [0.0, 0.0, 0.0, 1.0],
                [k / H, D / H, -k / H, -D / H],
            ]
        )
        b = np.array([0.0, 1.0 / J, 0.0, 0.0])
        if with_load:
            A = np.pad(A, ((0, 1), (0, 1)))
            A[3, 4] = -1.0 / H
            b = np.append(b, 0.0)
        return A, b

    def discrete(self, with_load: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """``(Φ, Γ)``: the zero-order-hold discretisation at T (one matrix exponential)."""
        A, b = self.continuous(with_load)
        n = len(b)
        M = np.zeros((n + 1, n + 1))
        M[:n, :n] = A
        M[:n, n] = b
        E = scipy.linalg.expm(M * self.T)
        return E[:n, :n], E[:n, n]


def riccati_doubling(
    A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray, tol: float = 1e-13
) -> np.ndarray:
    """Stabilising solution X of the discrete algebraic Riccati equation
    ``X = Aᵀ X A − Aᵀ X B (R + Bᵀ X B)⁻¹ Bᵀ X A + Q`` by the structure-preserving doubling
    algorithm (Chu, Fan, Lin, Wang, "Structure-preserving algorithms for periodic discrete-time
    algebraic Riccati equations", Int. J. Control 77(8), 2004): ``A₀ = A``, ``G₀ = B R⁻¹ Bᵀ``,
    ``H₀ = Q``, ``W = I + G H``, ``A ← A W⁻¹ A``, ``G ← G + A W⁻¹ G Aᵀ``,
    ``H ← H + Aᵀ H W⁻¹ A``; H → X quadratically."""
    n = A.shape[0]
    Ak = np.array(A, dtype=float)
    G = B @ np.linalg.solve(np.atleast_2d(R), B.T)
    Hk = np.array(Q, dtype=float)
    for _ in range(200):
        W = np.eye(n) + G @ Hk
        WA = np.linalg.solve(W, Ak)
        WG = np.linalg.solve(W, G)
        H_new = Hk + Ak.T @ Hk @ WA
        G = G + Ak @ WG @ Ak.T
        Ak = Ak @ WA
        # H_{k+1} − H_k is quadratic in A_k: once A_k has vanished, H has converged
        done = np.max(np.abs(Ak)) < 1e-30 or np.max(np.abs(H_new - Hk)) <= tol * max(
            1.0, np.max(np.abs(H_new))
        )
        Hk = H_new
        if done:
            break
    else:  # pragma: no cover - the doubling converges quadratically for a stabilisable pair
        raise ValueError("riccati_doubling: no convergence in 200 doublings")
    return 0.5 * (Hk + Hk.T)
