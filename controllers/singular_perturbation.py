"""Singular-perturbation (composite) control of the flexible joint.

M. W. Spong, "Modeling and control of elastic joint robots", ASME J. Dyn. Syst. Meas. Control
109(4):310–319, 1987: u = u_s + u_f, the slow control u_s designed on the rigid model (the joint
locked, inertia J + H) and a fast corrective feedback on the torsion rate that damps the
elastic mode, u_f = −K_v ẋ (ẋ = θ̇ − q̇). Here::

    u_s = u_ff + (J + H) (ω_s² (θ_r − q) − 2 ω_s q̇),    u_f = −K_v (θ̇ − q̇),   K_v = 2 J ω_f

a critically damped rigid loop at ω_s and the fast (torsion) mode, ẍ ≈ −ω_f² x − (K_v/J) ẋ with
ω_f = √(k (1/J + 1/H)), critically damped too. Tuning rule: the nominal H and ω_s = ω_c /
``SLOW_RATIO`` (:mod:`controllers.two_mass`): the method assumes the slow loop well below the
elastic mode, and at ω_s = ω_c (100 rad/s against ω_f = 141 rad/s for Table I) the closed loop
of the linear model is unstable for every H in [0.5, 2] (tests/test_zoo_controllers.py).
Written as full-state feedback (:class:`controllers.state_feedback.StateFeedback`),
K = [0, K_v, (J + H) ω_s², 2 (J + H) ω_s − K_v].
"""

from __future__ import annotations

import math

from .state_feedback import StateFeedback
from .two_mass import TwoMassModel

__all__ = ["SLOW_RATIO", "make_singular_perturbation", "singular_perturbation_gain"]

SLOW_RATIO = 2.0


def singular_perturbation_gain(
    model: TwoMassModel, slow_ratio: float = SLOW_RATIO
) -> tuple[float, float, float, float]:
    """``K`` of u = u_ff − K·x̃ for the composite law above (ω_s = ω_c / slow_ratio)."""
    w = model.omega_c / slow_ratio
    M = model.J + model.H
    omega_f = math.sqrt(model.k * (1 / model.J + 1 / model.H))
    kv = 2.0 * model.J * omega_f
    return (0.0, kv, M * w * w, 2.0 * M * w - kv)


def make_singular_perturbation(model: TwoMassModel, x_ref, u_ff: float, **source) -> StateFeedback:
    K = singular_perturbation_gain(model)
    return StateFeedback(
        K, tuple(x_ref), u_ff, model.k, model.D, name="singular-perturbation", **source
    )
