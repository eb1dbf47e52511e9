"""Model-based observers of the joint torque on the two-mass model with a load state.

Model: :meth:`controllers.two_mass.TwoMassModel.discrete` with the link load d as a fifth,
constant state, x = [θ, θ̇, q, q̇, d]; measured y = [θ, θ̇] (motor side only), the
motor-torque sensor as the input; τ̂ = k (θ̂ − q̂) + D (θ̂̇ − q̂̇). (With θ alone, the
anti-resonance pair stays near the unit circle for every noise intensity: two outputs are
needed for the one-scalar rule below to reach ω_o.) Both are current-form observers
(:mod:`controllers.linear_observer`), started at x̂_0 = [θ_0, θ̇_0, θ_0, θ̇_0, d_0] (zero
torsion, the load the controller feeds forward).

* **Luenberger** (D. G. Luenberger, "Observing the state of a linear system", IEEE Trans.
  Military Electronics 8(2):74–80, 1964): the error poles of (I − L C) Φ placed at
  e^{−ρ_i ω_o T}, ρ = 1, 1.25, 1.5, 1.75, 2 (``scipy.signal.place_poles`` on the pair
  (Φᵀ, (C Φ)ᵀ)).
* **Kalman** (R. E. Kalman, "A new approach to linear filtering and prediction problems",
  J. Basic Eng. 82:35–45, 1960), steady state: P the a-priori covariance, the stabilising
  solution of ``P = Φ P Φᵀ − Φ P Cᵀ (C P Cᵀ + R)⁻¹ C P Φᵀ + Q`` (by doubling,
  :func:`controllers.two_mass.riccati_doubling`), ``L = P Cᵀ (C P Cᵀ + R)⁻¹``. Noise model
  (assumed, documented): R = diag(σ_θ², 2 σ_θ²/T²), σ_θ = Δ/√12 of a 2¹⁷-count encoder and
  the variance of the backward difference of that quantised angle; Q = q G Gᵀ,
  G = [[0, T/J, 0, 0, 0], [0, 0, 0, 0, T]]ᵀ (white torque on the motor, random walk of the
  load). Tuning rule: the one scalar q is set (bisection on log q) so that the slowest error
  pole sits at e^{−ω_o T}.
"""

from __future__ import annotations

import math
import warnings
from functools import cache

import numpy as np
import scipy.signal

from .linear_observer import LinearTorqueObserver
from .two_mass import TwoMassModel, riccati_doubling

__all__ = ["LUENBERGER_SPREAD", "kalman_gain", "kalman_observer", "luenberger_observer"]

LUENBERGER_SPREAD = (1.0, 1.25, 1.5, 1.75, 2.0)
REFERENCE_COUNTS = 2**17
C_MOTOR = np.array([[1.0, 0, 0, 0, 0], [0, 1.0, 0, 0, 0]])
INIT = np.array([[1.0, 0], [0, 1.0], [1.0, 0], [0, 1.0], [0, 0]])


def _observer(model: TwoMassModel, gain: np.ndarray, d0: float, name: str) -> LinearTorqueObserver:
    phi, gamma = model.discrete(with_load=True)
    c_tau = [model.k, model.D, -model.k, -model.D, 0.0]
    offset = [0.0, 0.0, 0.0, 0.0, d0]
    return LinearTorqueObserver.of(phi, gamma, gain, C_MOTOR, c_tau, 0.0, INIT, offset, name)


@cache
def luenberger_observer(model: TwoMassModel, d0: float = 0.0) -> LinearTorqueObserver:
    """Error poles at e^{−ρ_i ω_o T}."""
    phi, _ = model.discrete(with_load=True)
    poles = np.exp(-np.array(LUENBERGER_SPREAD) * model.omega_o * model.T)
    with warnings.catch_warnings():  # a robustness-iteration notice, not a placement error
        warnings.simplefilter("ignore", UserWarning)  # (the poles are checked in the tests)
        placed = scipy.signal.place_poles(phi.T, (C_MOTOR @ phi).T, poles)
    return _observer(model, placed.gain_matrix.T, d0, "luenberger")


def noise_covariances(model: TwoMassModel, q: float) -> tuple[np.ndarray, np.ndarray]:
    """``(Q, R)`` of the Kalman design for process-noise intensity ``q``."""
    sigma = 2 * math.pi / REFERENCE_COUNTS / math.sqrt(12.0)
    R = np.diag([sigma**2, 2 * sigma**2 / model.T**2])
    G = np.zeros((5, 2))
    G[1, 0] = model.T / model.J
    G[4, 1] = model.T
    return q * G @ G.T, R


def kalman_gain(phi: np.ndarray, C: np.ndarray, Q: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Steady-state current-form Kalman gain ``P Cᵀ (C P Cᵀ + R)⁻¹`` (the DARE solved for
    Q/r, R/r, r = mean diagonal of R: the gain is the same and the doubling well scaled)."""
    r = float(np.trace(R)) / len(R)
    P = riccati_doubling(phi.T, C.T, Q / r, R / r)
    return P @ C.T @ np.linalg.inv(C @ P @ C.T + R / r)


def _slowest(phi: np.ndarray, gain: np.ndarray) -> float:
    return float(np.max(np.abs(np.linalg.eigvals((np.eye(len(phi)) - gain @ C_MOTOR) @ phi))))


@cache
def kalman_intensity(model: TwoMassModel) -> float:
    """The q whose filter has its slowest error pole at e^{−ω_o T} (bisection on log q)."""
    phi, _ = model.discrete(with_load=True)
    target = math.exp(-model.omega_o * model.T)
    lo, hi = 0.0, 30.0

    def slow(logq: float) -> float:
        try:
            return _slowest(phi, kalman_gain(phi, C_MOTOR, *noise_covariances(model, 10**logq)))
        except np.linalg.LinAlgError:  # q too small for the scaled doubling: a slow filter
            return 1.0

    if not slow(hi) < target < slow(lo):
        raise ValueError(f"kalman_intensity: pole target {target} outside the reachable range")
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if slow(mid) > target:
            lo = mid
        else:
            hi = mid
    return 10 ** (0.5 * (lo + hi))


def kalman_observer(model: TwoMassModel, d0: float = 0.0) -> LinearTorqueObserver:
    """Steady-state Kalman filter at the rule's noise intensity."""
    phi, _ = model.discrete(with_load=True)
    Q, R = noise_covariances(model, kalman_intensity(model))
    return _observer(model, kalman_gain(phi, C_MOTOR, Q, R), d0, "kalman")
