"""Sliding-mode control of the flexible joint on the link-side error chain.

A.-C. Huang, Y.-C. Chen, "Adaptive sliding control for single-link flexible-joint robot with
mismatched uncertainties", IEEE Trans. Control Syst. Technol. 12(5):770–775, 2004: the link
error e = q − θ_r of the flexible joint (undamped model, relative degree 4 from u to q) is
driven onto the surface ``s = e⃛ + c₂ ë + c₁ ė + c₀ e = 0``. With the nominal linear model
(D = 0 in the surface), ë = k x̃/H and e⃛ = k ẋ/H, so s = S·x̃ with

    S = [c₂ k/H, k/H, c₀ − c₂ k/H, c₁ − k/H],   (c₂, c₁, c₀) = (3ω_c, 3ω_c², ω_c³)

(all three sliding poles at −ω_c). The law is the equivalent control of the full nominal model
plus a switching term in a boundary layer::

    u = u_ff − (S A x̃)/(S b) − u_sw sat(s/ε)

This is the paper's law with the nominal model in place of its adaptive function approximation
(not reproduced). Tuning rule: ω_c; ε the value of s at a link error of ``E_BAND`` = 0.01 rad
(ε = ω_c³ E_BAND); the switching torque dominates the torque the linear model leaves out at the
fed-forward equilibrium, the Coulomb level c of the hysteresis and the cubic term p x_eq³, with
a margin: u_sw = ``SWITCH_MARGIN`` (c + p x_eq³) + J ω_c² E_BAND (the last term: the PD's torque
at the band, so that u_sw > 0 on a linear joint). E_BAND and the margin are assumed values.
"""

from __future__ import annotations

import numpy as np

from .state_feedback import StateFeedback
from .two_mass import TwoMassModel

__all__ = ["E_BAND", "SWITCH_MARGIN", "make_link_smc", "sliding_surface"]

E_BAND = 0.01
SWITCH_MARGIN = 1.5


def sliding_surface(model: TwoMassModel):
    """``S`` of s = S·x̃ (triple sliding pole at −ω_c)."""
    w, a = model.omega_c, model.k / model.H
    c2, c1, c0 = 3 * w, 3 * w * w, w**3
    return (c2 * a, a, c0 - c2 * a, c1 - a)


def make_link_smc(
    model: TwoMassModel, x_ref, u_ff: float, unmodelled: float = 0.0, **source
) -> StateFeedback:
    """The law above; ``unmodelled`` = c + p x_eq³ [N m]."""

    A, b = model.continuous()
    S = np.array(sliding_surface(model))
    sb = float(S @ b)
    K = tuple(float(v) for v in (S @ A) / sb)
    eps = model.omega_c**3 * E_BAND
    c = SWITCH_MARGIN * unmodelled + model.J * model.omega_c**2 * E_BAND
    return StateFeedback(
        K, tuple(x_ref), u_ff, model.k, model.D, S=tuple(S), c=c, epsilon=eps,
        name="sliding-mode", **source,
    )  # fmt: skip
