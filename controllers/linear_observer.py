"""A current-form linear observer of the joint torque (the common form of the Kalman filter,
the Luenberger observer and the extended state observer).

At update n, from the estimate x̂_{n−1}, the torque u_{n−1} held over the last period (the
motor-torque sensor) and the measurement y_n (the first ``m`` entries of the motor-side vector
``[θ, θ̇]``)::

    x̂⁻ = Φ x̂_{n−1} + Γ u_{n−1},   x̂_n = x̂⁻ + L (y_n − C x̂⁻),   τ̂_n = c_τ·x̂_n + d_τ θ̇_n

so on a plant that is the model, the estimation error obeys e_n = (I − L C) Φ e_{n−1}: its poles
are the eigenvalues of (I − L C) Φ (:meth:`LinearTorqueObserver.error_poles`). The first update
only sets x̂_0 = M y_0 + x_0 (``init_gain``, ``init_offset``). Kernel:
:func:`controllers.zoo_kernels.linear_observe`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hysteresis import require
from hysteresis.layout import record

from . import zoo_kernels as Z

__all__ = ["LinearTorqueObserver"]


def _matrix(rows: tuple[tuple[float, ...], ...]) -> np.ndarray:
    return np.array(rows, dtype=float)


@dataclass(frozen=True)
class LinearTorqueObserver:
    """``Φ`` (n×n), ``Γ`` (n), ``L`` (n×m), ``C`` (m×n), torque readout ``c_τ`` (n), ``d_τ``,
    initial state ``x̂_0 = M [θ_0, θ̇_0] + x_0`` (``M`` n×2). ``name`` says which design."""

    phi: tuple[tuple[float, ...], ...]
    gamma: tuple[float, ...]
    gain: tuple[tuple[float, ...], ...]
    C: tuple[tuple[float, ...], ...]
    c_tau: tuple[float, ...]
    d_tau: float
    init_gain: tuple[tuple[float, ...], ...]
    init_offset: tuple[float, ...]
    name: str = "linear"

    def __post_init__(self) -> None:
        phi, L, C = _matrix(self.phi), _matrix(self.gain), _matrix(self.C)
        n = phi.shape[0]
        m = C.shape[0]
        require(phi.shape == (n, n) and n >= 1, f"{self.name}: Φ must be square, got {phi.shape}")
        require(1 <= m <= 2, f"{self.name}: 1 or 2 measured outputs, got {m}")
        require(C.shape == (m, n), f"{self.name}: C must be {m}×{n}, got {C.shape}")
        require(L.shape == (n, m), f"{self.name}: L must be {n}×{m}, got {L.shape}")
        require(len(self.gamma) == n and len(self.c_tau) == n, f"{self.name}: Γ, c_τ need {n}")
        require(_matrix(self.init_gain).shape == (n, 2), f"{self.name}: M must be {n}×2")
        require(len(self.init_offset) == n, f"{self.name}: x_0 needs {n} entries")
        values = np.concatenate([phi.ravel(), L.ravel(), C.ravel(), self.gamma, self.c_tau])
        require(bool(np.all(np.isfinite(values))), f"{self.name}: non-finite matrices")

    @classmethod
    def of(cls, phi, gamma, gain, C, c_tau, d_tau, init_gain, init_offset, name="linear"):
        """Build from numpy arrays."""

        def rows(a):
            return tuple(tuple(float(v) for v in r) for r in np.atleast_2d(a))

        def vec(a):
            return tuple(float(v) for v in np.ravel(a))

        return cls(
            rows(phi), vec(gamma), rows(np.reshape(gain, (len(vec(gamma)), -1))), rows(C),
            vec(c_tau), float(d_tau), rows(init_gain), vec(init_offset), name,
        )  # fmt: skip

    @property
    def size(self) -> int:
        return len(self.gamma)

    def block(self) -> np.ndarray:
        """The kernel's parameter block ``[OBS_LINEAR, n, m, Φ, Γ, L, C, c_τ, d_τ]``."""
        m = len(self.C)
        return np.concatenate(
            [
                record(Z.LINEAR_HEAD, kind=Z.OBS_LINEAR, n=self.size, m=m),
                _matrix(self.phi).ravel(),
                self.gamma,
                _matrix(self.gain).ravel(),
                _matrix(self.C).ravel(),
                self.c_tau,
                [self.d_tau],
            ]
        )

    def initial_state(self, y0: np.ndarray) -> np.ndarray:
        return _matrix(self.init_gain) @ np.asarray(y0[:2], float) + np.array(self.init_offset)

    def error_poles(self) -> np.ndarray:
        """Eigenvalues of (I − L C) Φ."""
        closed = np.eye(self.size) - _matrix(self.gain) @ _matrix(self.C)
        return np.linalg.eigvals(closed @ _matrix(self.phi))
