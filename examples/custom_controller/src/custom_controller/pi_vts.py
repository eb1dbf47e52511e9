"""PD + virtual torsion sensor + an integral of the estimated link error.

The VTS paper's law (eq. 12) is ``u = u_ff + Kp (θ_r − θ + x̃) − Kd θ̇`` with x̃ = h⁻¹(r) the
torsion estimated from motor-side signals only. Its equilibrium under a constant link load g
satisfies ``Kp (θ_r − θ + x̃) = g − u_ff``: any load the feed-forward does not cancel leaves the
estimated link error ``ê = θ_r − (θ − x̃)`` at ``(g − u_ff)/Kp``. This controller adds

    z[n+1] = z[n] + T ê[n],     u = u_VTS + Ki z

so that at any equilibrium ê = 0, i.e. the estimated link angle θ − x̃ reaches θ_r whatever the
load. What it cannot remove is the error of the estimate itself: where the joint's hysteresis
makes x̃ ≠ x, the link still settles at q = θ_r + x̃ − x (see README.md for the numbers).

Plug-in: ``flexbed run vts.nohyst_grav --controller custom_controller.pi_vts:make``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controllers import Controller, ControlStep, VTSController

#: Integral gain relative to Kp [1/s]: the integral's zero sits at KI_OVER_KP rad/s, a decade
#: and more below the PD's bandwidth (sqrt(Kp/J) = 100 rad/s for Table I).
KI_OVER_KP = 4.0


@dataclass(frozen=True)
class IntegralVTS(Controller):
    """``inner`` (a :class:`controllers.VTSController`) plus ``ki ∫ ê dt``.

    State: ``[inner state…, z]``. Internals: the inner ones (``r``, ``x_hat``, ``e``) and ``z``.
    """

    inner: VTSController
    ki: float
    period: float

    actuators = ("motor",)
    internal_names = ("r", "x_hat", "e", "z")

    def __post_init__(self) -> None:
        if not (self.ki >= 0 and self.period > 0):
            raise ValueError(f"need ki >= 0 and period > 0, got {self.ki}, {self.period}")

    @property
    def sensors(self) -> tuple[str, ...]:  # type: ignore[override]
        return self.inner.sensors

    def initial_state(self, y0: np.ndarray) -> np.ndarray:
        return np.append(self.inner.initial_state(y0), 0.0)

    def step(self, t: float, y: np.ndarray, state: np.ndarray) -> ControlStep:
        z = float(state[-1])
        u, inner_state, w = self.inner.step(t, y, state[:-1])
        x_hat = float(w[1])
        e_hat = self.inner.theta_ref - float(y[0]) + x_hat
        new_state = np.append(inner_state, z + self.period * e_hat)
        return ControlStep(u + self.ki * z, new_state, np.append(w, z))


def make(params, plant) -> IntegralVTS:
    """Factory for flexbed's VTS scenarios: wraps the scenario's own PD + VTS controller."""
    inner = plant.builtin
    if not isinstance(inner, VTSController):
        raise TypeError(f"needs a VTS scenario (vts.*), got {plant.scenario}")
    return IntegralVTS(inner, KI_OVER_KP * inner.kp, plant.control_period)
