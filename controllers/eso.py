"""Extended state observer (ADRC) of the joint torque, from the motor angle alone.

J. Han, "From PID to active disturbance rejection control", IEEE Trans. Ind. Electron.
56(3):900–906, 2009 (the extended state); Z. Gao, "Scaling and bandwidth-parameterization based
controller tuning", Proc. American Control Conf., 2003, pp. 4989–4996 (all observer poles at
−ω_o); R. Miklosovic, A. Radke, Z. Gao, "Discrete implementation and generalization of the
extended state observer", Proc. American Control Conf., 2006 (the current discrete form).

The motor is ``θ̈ = b₀ u + f`` with b₀ = 1/J and the total disturbance f = −(τ + B θ̇)/J
extended as a state (ḟ = 0): ``z = [θ, θ̇, f]``, Φ = [[1, T, T²/2], [0, 1, T], [0, 0, 1]],
Γ = b₀ [T²/2, T, 0], y = θ. The current-form gain with every error pole at β = e^{−ω_o T}
(Miklosovic, Radke and Gao's closed form)::

    L = [1 − β³,  3 (1 − β)² (1 + β) / (2T),  (1 − β)³ / T²]

and τ̂ = −J f̂ − B θ̇. Tuning rule: ω_o (:mod:`controllers.two_mass`).
"""

from __future__ import annotations

import math

import numpy as np

from .linear_observer import LinearTorqueObserver
from .two_mass import TwoMassModel

__all__ = ["extended_state_observer"]


def extended_state_observer(
    model: TwoMassModel, omega_o: float | None = None
) -> LinearTorqueObserver:
    """The ESO of ``model``'s motor at bandwidth ``omega_o`` (default: the rule's ω_o)."""
    w = model.omega_o if omega_o is None else omega_o
    T, J = model.T, model.J
    beta = math.exp(-w * T)
    phi = np.array([[1.0, T, T * T / 2], [0.0, 1.0, T], [0.0, 0.0, 1.0]])
    gamma = np.array([T * T / 2, T, 0.0]) / J
    gain = np.array(
        [1 - beta**3, 3 * (1 - beta) ** 2 * (1 + beta) / (2 * T), (1 - beta) ** 3 / T**2]
    )
    C = np.array([[1.0, 0.0, 0.0]])
    init = np.array([[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]])
    return LinearTorqueObserver.of(
        phi, gamma, gain, C, [0.0, 0.0, -J], -model.B, init, np.zeros(3), "eso"
    )
