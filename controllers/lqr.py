"""LQR (and LQG) on the linearised two-mass model.

Discrete LQR (B. D. O. Anderson, J. B. Moore, "Optimal Control: Linear Quadratic Methods",
Prentice Hall, 1990, ch. 2–3) on (Φ, Γ) of :class:`controllers.two_mass.TwoMassModel`: minimise
Σ (q̃_n² + ρ u_n²) (the link error only); X the stabilising solution of the DARE (by doubling,
:func:`controllers.two_mass.riccati_doubling`), ``K = (ρ + Γᵀ X Γ)⁻¹ Γᵀ X Φ``. Tuning rule
(Bryson's rule with the PD's authority): ρ = (1 rad / Kp·1 rad)² with Kp = J ω_c² the rule's PD
gain, i.e. one radian of link error is worth the torque the PD spends on one radian of motor
error.
LQG = this gain on the state of the Kalman filter (:mod:`controllers.two_mass_observers`),
by the separation principle.
"""

from __future__ import annotations

import numpy as np

from .state_feedback import StateFeedback
from .two_mass import TwoMassModel, riccati_doubling

__all__ = ["lqr_gain", "lqr_weight", "make_lqr"]

Q_LINK = np.diag([0.0, 0.0, 1.0, 0.0])


def lqr_gain(phi: np.ndarray, gamma: np.ndarray, Q: np.ndarray, rho: float) -> np.ndarray:
    """``K = (ρ + Γᵀ X Γ)⁻¹ Γᵀ X Φ`` for the DARE of (Φ, Γ, Q, ρ)."""
    G = gamma.reshape(-1, 1)
    X = riccati_doubling(phi, G, Q, np.array([[rho]]))
    return (np.linalg.solve(rho + G.T @ X @ G, G.T @ X @ phi)).ravel()


def lqr_weight(model: TwoMassModel) -> float:
    """ρ = 1/Kp² (Bryson's rule with the PD's authority)."""
    kp, _ = model.pd_gains()
    return 1.0 / kp**2


def make_lqr(model: TwoMassModel, x_ref, u_ff: float, **source) -> StateFeedback:
    """LQR at the rule's ρ; ``source=observer, observer=kalman_observer(...)`` gives LQG."""
    phi, gamma = model.discrete()
    K = lqr_gain(phi, gamma, Q_LINK, lqr_weight(model))
    name = "lqg" if source.get("source") == "observer" else "lqr"
    return StateFeedback(tuple(K), tuple(x_ref), u_ff, model.k, model.D, name=name, **source)
