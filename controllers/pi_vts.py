"""PD + torsion feedback + an integral of the estimated link error.

The VTS paper's law (eq. 12) leaves the estimated link error ``ê = θ_r − θ + x̃`` at
``(g − u_ff)/Kp`` under a load the feed-forward does not cancel. This adds

    z[n+1] = z[n] + T ê[n],     u = u_inner + Ki z

so that at any equilibrium ê = 0 (the estimated link angle θ − x̃ reaches θ_r). It cannot remove
the error of the estimate itself (hysteresis: q settles at θ_r + x̃ − x). The law of the example
plug-in ``examples/custom_controller`` (``custom_controller.pi_vts``), promoted; the benchmark
checks the two score bit for bit alike. Tuning rule: Ki = Kp ω_i (:mod:`controllers.two_mass`).
Kernel: :func:`controllers.zoo_kernels.integral_step` (with a TorsionFeedbackPD inside, the whole
step is :func:`controllers.zoo_kernels.integral_pd_step`, which the compiled backend runs).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hysteresis import require

from . import zoo_kernels as Z
from .base import Controller, ControlStep
from .torsion_pd import TorsionFeedbackPD
from .vts import VTSController
from .zoo_layout import values

__all__ = ["IntegralVTS"]


@dataclass(frozen=True)
class IntegralVTS(Controller):
    """``inner`` (a VTSController or TorsionFeedbackPD) plus ``ki ∫ ê dt``.

    State: ``[inner state…, z]``. Internals: the inner ones (``r``, ``x_hat``, ``e``) and ``z``.
    """

    inner: VTSController | TorsionFeedbackPD
    ki: float
    period: float

    actuators = ("motor",)
    internal_names = ("r", "x_hat", "e", "z")

    def __post_init__(self) -> None:
        require(
            self.ki >= 0 and self.period > 0,
            f"IntegralVTS: need ki >= 0 and period > 0, got {self.ki}, {self.period}",
        )
        if type(self.inner) is TorsionFeedbackPD:  # the kernel's form: layout, inner vector
            params = np.concatenate([values(self, Z.INTEGRAL_LAYOUT), self.inner.params_vector])
            object.__setattr__(self, "params_vector", params)

    @property
    def sensors(self) -> tuple[str, ...]:  # type: ignore[override]
        return self.inner.sensors

    def initial_state(self, y0: np.ndarray) -> np.ndarray:
        return np.append(self.inner.initial_state(y0), 0.0)

    def step(self, t: float, y: np.ndarray, state: np.ndarray) -> ControlStep:
        if type(self.inner) is TorsionFeedbackPD:
            new_state, u, w = np.empty(len(state)), np.empty(1), np.empty(4)
            Z.integral_pd_step(self.params_vector, y, state, new_state, u, w)
            return ControlStep(u, new_state, w)
        z = float(state[-1])
        u, inner_state, w = self.inner.step(t, y, state[:-1])
        z_new = Z.integral_step(self.ki, self.period, self.inner.theta_ref, y[0], w[1], z, u)
        return ControlStep(u, np.append(inner_state, z_new), np.append(w, z))
