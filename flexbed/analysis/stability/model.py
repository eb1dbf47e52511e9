"""Linear part of the VTS torsion-feedback loop, VTS paper Section V (eqs. 33, 35, 36).

State ``x = [q, q̇, θ, θ̇, x̃]``, regulation to θ_r = 0, f = Bθ̇::

    ẋ = A x − b ψ,   y = cᵀ x = θ − q,   G(s) = cᵀ (sI − A)⁻¹ b,

    H q̈ = k y + D ẏ + ψ                                    (1), h(y) = k y + ψ
    J θ̈ = −Kp θ − Kd θ̇ + Kp x̃ − B θ̇ − k y − D ẏ − ψ         (2), (4), (12)
    x̃̇  = L (y − x̃)                                         (32)  [observer="lag", paper]
    x̃̇  = L (y − x̃) + (L D / k) ẏ + (L / k) ψ                (10), x̃ = r/k  [="linear_inverse"]

ψ = γ(y) = p y³ (sector [0, k2]) closes the loop through G(s); the hysteresis term ψ = δ(ẏ) =
c·sign(ẏ) (sector [0, ∞]) closes it through s·G(s) = cᵀA (sI − A)⁻¹ b + cᵀb (Fig. 5).
The physical defaults are Table I's (:data:`flexbed.vts_table.TABLE_I`), as in the scenarios.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import control
import numpy as np
from numpy.typing import NDArray

from flexbed.vts_table import TABLE_I
from hysteresis import require

__all__ = [
    "K2_FIELDS",
    "Array",
    "LoopName",
    "ObserverModel",
    "StabilityParams",
    "build_A",
    "build_b",
    "build_c",
    "frequency_response",
    "loop_output_vector",
    "state_space",
    "transfer_function",
]

ObserverModel = Literal["lag", "linear_inverse"]
LoopName = Literal["G", "sG"]
Array = NDArray[np.float64]
#: The sector bounds, the only fields that may be infinite.
K2_FIELDS = ("k2_gamma", "k2_delta")


@dataclass(frozen=True)
class StabilityParams:
    """Parameters of the linear part (Table I defaults, H = Hmax) and of the Popov tests.

    J, H, D, Kp, Kd, k, L, B: eqs. (1)–(4), (10), (12); p: cubic γ(y) = p y³ (34);
    H_min, H_max: link-inertia bounds (reported in addition to H);
    k2_gamma: sector bound of γ (default p·1², i.e. |y| ≤ 1 since p y² ≤ k2);
    k2_delta: sector bound of δ = c·sign(ẏ) (default ∞, the paper's [0, ∞]; override ``inf``);
    observer: "lag" = eq. (32) as in the paper's A (35); "linear_inverse" = eq. (10) with
    x̃ = r/k (adds the damping term (LD/k)ẏ and ψ·L/k to the x̃ row);
    points_per_decade, span: the ω grid; n_sweep: H values in the [H_min, H_max] RHP sweep.
    """

    J: float = TABLE_I.J
    H: float = TABLE_I.H_max
    D: float = TABLE_I.D
    Kp: float = TABLE_I.Kp
    Kd: float = TABLE_I.Kd
    k: float = TABLE_I.k
    L: float = TABLE_I.L
    B: float = TABLE_I.B
    p: float = TABLE_I.p
    H_min: float = TABLE_I.H_min
    H_max: float = TABLE_I.H_max
    k2_gamma: float = TABLE_I.p  # p·y² at |y| = 1
    k2_delta: float = math.inf
    observer: ObserverModel = "lag"
    points_per_decade: int = 1000
    span: float = 1e4
    n_sweep: int = 61

    def __post_init__(self) -> None:
        for name in ("J", "H", "k", "L", "Kp", "H_min", "H_max"):
            value = getattr(self, name)
            require(math.isfinite(value) and value > 0, f"need {name} > 0, got {name}={value}")
        for name in ("D", "Kd", "B", "p"):
            value = getattr(self, name)
            require(math.isfinite(value) and value >= 0, f"need {name} >= 0, got {name}={value}")
        for name in K2_FIELDS:
            value = getattr(self, name)
            require(value > 0 and not math.isnan(value), f"need {name} > 0, got {name}={value}")
        require(self.H_min <= self.H_max, f"need H_min <= H_max, got {self.H_min} > {self.H_max}")
        require(
            self.observer in ("lag", "linear_inverse"),
            f"unknown observer '{self.observer}'; choose lag or linear_inverse",
        )
        require(
            50 <= self.points_per_decade <= 100_000,
            f"need 50 <= points_per_decade <= 100000, got {self.points_per_decade}",
        )
        require(
            math.isfinite(self.span) and 10.0 <= self.span <= 1e8,
            f"need 10 <= span <= 1e8, got span={self.span}",
        )
        require(2 <= self.n_sweep <= 1001, f"need 2 <= n_sweep <= 1001, got {self.n_sweep}")


def build_A(params: StabilityParams) -> Array:
    """System matrix (35); x̃ row per ``params.observer``. B adds to the θ̇ damping."""
    J, H, D, k, L = params.J, params.H, params.D, params.k, params.L
    Kp, Kd, B = params.Kp, params.Kd, params.B
    A = np.array(
        [
            [0.0, 1.0, 0.0, 0.0, 0.0],
            [-k / H, -D / H, k / H, D / H, 0.0],
            [0.0, 0.0, 0.0, 1.0, 0.0],
            [k / J, D / J, -(k + Kp) / J, -(D + Kd + B) / J, Kp / J],
            [-L, 0.0, L, 0.0, -L],
        ]
    )
    if params.observer == "linear_inverse":
        A[4, 1] = -L * D / k
        A[4, 3] = L * D / k
    return A


def build_b(params: StabilityParams) -> Array:
    """Input vector (36) of ẋ = Ax − bψ: b = [0, −1/H, 0, 1/J, 0 (or −L/k)]ᵀ."""
    b5 = -params.L / params.k if params.observer == "linear_inverse" else 0.0
    return np.array([0.0, -1.0 / params.H, 0.0, 1.0 / params.J, b5])


def build_c() -> Array:
    """Output vector (36): y = cᵀx = θ − q, cᵀ = [−1, 0, 1, 0, 0]."""
    return np.array([-1.0, 0.0, 1.0, 0.0, 0.0])


def loop_output_vector(A: Array, b: Array, c: Array, loop: LoopName) -> tuple[Array, float]:
    """(c_F, d_F) with F(s) = c_Fᵀ(sI − A)⁻¹b + d_F: G → (c, 0); sG → (Aᵀc, cᵀb)."""
    if loop == "G":
        return c.copy(), 0.0
    return A.T @ c, float(c @ b)


def state_space(params: StabilityParams, loop: LoopName = "G") -> control.StateSpace:
    """G(s) (or s·G(s)) as a python-control StateSpace (A, b, c_F, d_F)."""
    A, b, c = build_A(params), build_b(params), build_c()
    cF, dF = loop_output_vector(A, b, c, loop)
    return control.ss(A, b.reshape(-1, 1), cF.reshape(1, -1), [[dF]])


def transfer_function(params: StabilityParams, loop: LoopName = "G") -> control.TransferFunction:
    """G(s) (or s·G(s) = G(s) times s, exactly) as a TransferFunction from ss2tf; numerator
    coefficients below 1e-12·max are zeroed (round-off where cᵀb = 0 makes them exactly zero)."""
    tf = control.ss2tf(state_space(params, "G"))
    num = np.array(tf.num[0][0], dtype=float)
    den = np.array(tf.den[0][0], dtype=float)
    num[np.abs(num) < 1e-12 * np.max(np.abs(num))] = 0.0
    num = np.trim_zeros(num, "f")
    if loop == "sG":
        num = np.append(num, 0.0)
    return control.tf(num, den)


def frequency_response(A: Array, b: Array, cF: Array, dF: float, w: Array) -> NDArray:
    """F(jω) = c_Fᵀ(jωI − A)⁻¹b + d_F by a batched LU solve (no inversion)."""
    w = np.atleast_1d(np.asarray(w, dtype=float))
    n = A.shape[0]
    M = 1j * w[:, None, None] * np.eye(n)[None] - A[None]
    rhs = np.broadcast_to(b.astype(complex)[None, :, None], (w.size, n, 1))
    return np.linalg.solve(M, rhs)[:, :, 0] @ cF + dF
