"""Motor electrics: armature RL circuit with back-EMF, a PI current loop, limits, ripple, cogging.

Armature (SI units, back-EMF constant = torque constant k_t)::

    L di/dt = V − R i − k_t ω_m,      τ_m = k_t i (1 + r(θ_m)) + c(θ_m)

with the rotor angle θ_m and speed ω_m. Torque ripple ``r`` (relative) and cogging ``c``
(N·m) are Fourier series in θ_m: ``Σ a_h sin(n_h θ_m + φ_h)`` over the file's harmonics
(order n_h per revolution, amplitude a_h, phase φ_h).

Command: with a current-loop ``bandwidth`` ω_c > 0 the command is the current reference i*,
clipped to ±``current_limit``, and a continuous PI loop sets ``V = K_p (i* − i) + K_i ∫(i* − i)``
with ``K_p = L ω_c``, ``K_i = R ω_c``: its zero cancels the RL pole, so (back-EMF aside)
``i/i* = ω_c/(s + ω_c)``, a first-order loop whose −3 dB bandwidth is ω_c. With
``bandwidth = 0`` the command is the voltage V (open loop). V is clipped to ±``bus_voltage``;
while it is clipped the integrator holds (anti-windup).

Discretisation (:meth:`MotorElectrics.advance`): over one physics step h the rotor speed and
the command are held; the linear (i, ∫e) system is then integrated exactly with its matrix
exponential (RL alone: ``i(h) = i∞ + (i − i∞) e^{−R h/L}``), so the electrics are exact at the
samples for any h/τ_e. Whether V is clipped is decided at the start of the step.

The arithmetic is :mod:`flexbed.sim.drive_kernels` (shared with the compiled backend) on the
parameter vector :meth:`MotorElectrics.vector` of one step ``h``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import expm

from flexbed.sim import drive_kernels as K
from flexbed.sim.drive_kernels import ELECTRIC_SLOTS  # [i, ∫(i* − i), ω_m held over the step]
from hysteresis import require

__all__ = ["ELECTRIC_SLOTS", "Harmonic", "MotorElectrics"]

#: A Fourier term ``(order per revolution, amplitude, phase [rad])``.
Harmonic = tuple[float, float, float]


@dataclass(frozen=True)
class MotorElectrics:
    """k_t [N m/A], R [Ω], L [H]; bandwidth ω_c [rad/s] (0: voltage command); bus_voltage
    [V] and current_limit [A] (0: none); ripple (relative) and cogging [N m] harmonics."""

    torque_constant: float
    resistance: float
    inductance: float
    bandwidth: float = 0.0
    bus_voltage: float = 0.0
    current_limit: float = 0.0
    ripple: tuple[Harmonic, ...] = ()
    cogging: tuple[Harmonic, ...] = ()
    _cache: dict = field(default_factory=dict, init=False, compare=False, repr=False)

    def __post_init__(self) -> None:
        for key in ("torque_constant", "resistance", "inductance"):
            v = getattr(self, key)
            require(math.isfinite(v) and v > 0, f"need motor {key} > 0, got {v}")
        for key in ("bandwidth", "bus_voltage", "current_limit"):
            v = getattr(self, key)
            require(math.isfinite(v) and v >= 0, f"need motor {key} >= 0 (0: none), got {v}")
        for name in ("ripple", "cogging"):
            for h in getattr(self, name):
                require(
                    len(h) == 3 and all(math.isfinite(float(v)) for v in h) and h[0] > 0,
                    f"each {name} harmonic is [order > 0, amplitude, phase], got {list(h)}",
                )

    @property
    def time_constant(self) -> float:
        """Electrical time constant τ_e = L/R [s]."""
        return self.inductance / self.resistance

    @property
    def gains(self) -> tuple[float, float]:
        """PI gains ``(K_p, K_i) = (L ω_c, R ω_c)``."""
        return self.inductance * self.bandwidth, self.resistance * self.bandwidth

    def vector(self, h: float) -> np.ndarray:
        """The kernels' parameter vector (:data:`~flexbed.sim.drive_kernels.ELECTRICS_LAYOUT`)
        for steps of ``h`` [s]: the loop's ``E = e^{Ah}``, ``Φ = A⁻¹(E − I)`` (A of the
        state (i, ∫e) under the PI loop), the RL decay ``e^{−hR/L}``, the harmonics."""
        key = ("vector", h)
        if key not in self._cache:
            kp, ki = self.gains
            L, R = self.inductance, self.resistance
            E, Phi = np.eye(2), np.zeros((2, 2))
            if self.bandwidth > 0.0:
                A = np.array([[-(kp + R) / L, ki / L], [-1.0, 0.0]])
                E = expm(A * h)
                Phi = np.linalg.solve(A, E - np.eye(2))
            named = {
                "torque_constant": self.torque_constant, "resistance": R, "inductance": L,
                "bandwidth": self.bandwidth, "bus_voltage": self.bus_voltage,
                "current_limit": self.current_limit, "kp": kp, "ki": ki,
                "e00": E[0, 0], "e01": E[0, 1], "e10": E[1, 0], "e11": E[1, 1],
                "p00": Phi[0, 0], "p01": Phi[0, 1], "p10": Phi[1, 0], "p11": Phi[1, 1],
                "decay": math.exp(-h * R / L),
            }  # fmt: skip
            out = [float(named[n]) for n in K.ELECTRICS_LAYOUT if not n.endswith("[]")]
            for harmonics in (self.ripple, self.cogging):
                out.append(float(len(harmonics)))
                out += [float(v) for h3 in harmonics for v in h3]
            vec = np.array(out)
            vec.setflags(write=False)
            self._cache[key] = vec
        return self._cache[key]

    def torque(self, current: float, angle: float) -> float:
        """Motor torque ``k_t i (1 + r(θ_m)) + c(θ_m)`` at rotor angle θ_m."""
        return K.motor_torque(self.vector(0.0), current, angle)

    def initial_state(self) -> np.ndarray:
        """``[i, ∫(i* − i), ω_m]`` at rest."""
        return np.zeros(ELECTRIC_SLOTS)

    def voltage(self, command: float, state: np.ndarray) -> float:
        """The armature voltage at the start of a step (clipped to the bus)."""
        return K.electrics_voltage(self.vector(0.0), command, state[0], state[1])

    def advance(self, command: float, speed: float, state: np.ndarray, h: float) -> np.ndarray:
        """State after a step ``h`` with ``command`` and rotor speed ``speed`` held (exact)."""
        out = np.array(state, dtype=float)
        K.electrics_advance(self.vector(h), float(command), float(speed), out)
        return out
