"""The observer/controller zoo: every entry built from one joint description by one rule.

An entry is a name and a builder ``JointDesign → Controller``. Every builder uses the nominal
two-mass model of :mod:`controllers.two_mass` and its tuning rule (ω_c = ω_lr, ω_o = 3 ω_lr,
ω_i = ω_c/25; H = ``H_NOMINAL``), never the case's true link inertia. ``OBSERVERS`` names the
entries that estimate the torsion from motor-side signals (scored on x̂ − x too): every
observer-feedback PD, the integral law (VTS) and LQG (the Kalman state's θ̂ − q̂).

======================  ================================================================
entry                   law (source)
======================  ================================================================
``pd``                  motor PD (VTS paper eq. 4), no torsion feedback
``pd+encoder``          PD + torsion from the link encoder, x̃ = θ − q
``pd+vts``              PD + VTS (paper eqs. 10–12), memoryless inverse
``pd+vts-hyst``         PD + VTS with the hysteretic inverse (stop element with memory)
``pd+dob``              PD + Ohnishi disturbance observer (:mod:`controllers.dob`)
``pd+eso``              PD + extended state observer (:mod:`controllers.eso`)
``pd+luenberger``       PD + Luenberger observer (:mod:`controllers.two_mass_observers`)
``pd+kalman``           PD + steady-state Kalman filter (same module)
``pi+vts``              PD + VTS + integral (:mod:`controllers.pi_vts`)
``lqr``                 LQR on the two-mass model, encoder state (:mod:`controllers.lqr`)
``lqg``                 the same gain on the Kalman filter's state (motor side only)
``singular-perturbation``  Spong's composite law, encoder state
``sliding-mode``        Huang–Chen link-chain sliding mode, encoder state
======================  ================================================================
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from hysteresis import require
from hysteresis.kernels import cubic_inverse

from .base import Controller
from .dob import DisturbanceObserver
from .eso import extended_state_observer
from .link_smc import make_link_smc
from .lqr import make_lqr
from .pd import MotorPD
from .pi_vts import IntegralVTS
from .singular_perturbation import make_singular_perturbation
from .torsion_pd import TorqueObserver, TorsionFeedbackPD
from .two_mass import H_NOMINAL, TwoMassModel
from .two_mass_observers import kalman_observer, luenberger_observer
from .vts import TorsionInverse, VTSObserver

__all__ = ["ENTRIES", "OBSERVERS", "JointDesign", "build"]


@dataclass(frozen=True)
class JointDesign:
    """What a design may know of one joint: the motor side (J, B), the torsion law
    h(x) = k x + p x³ (+ a stop of limit c, stiffness k_stick), damping D, control period T,
    the fed-forward load u_ff and the reference θ_r; ``hysteretic``: whether the hysteretic
    inverse has a Coulomb term to model."""

    J: float
    k: float
    p: float
    c: float
    k_stick: float
    D: float
    B: float
    T: float
    u_ff: float = 0.0
    theta_ref: float = 0.0

    def __post_init__(self) -> None:
        require(self.T > 0, f"JointDesign: need T > 0, got {self.T}")

    @property
    def model(self) -> TwoMassModel:
        return TwoMassModel(self.J, H_NOMINAL, self.k, self.D, self.B, self.T)

    def inverse(self, hysteretic: bool = False) -> TorsionInverse:
        kind = "hysteretic" if hysteretic and self.c > 0 else "memoryless"
        return TorsionInverse(self.k, self.p, self.c, self.k_stick, kind)

    @property
    def x_ref(self) -> tuple[float, float, float, float]:
        """``[θ_r + h⁻¹(u_ff), 0, θ_r, 0]``."""
        x_eq = cubic_inverse(self.k, self.p, self.u_ff)
        return (self.theta_ref + x_eq, 0.0, self.theta_ref, 0.0)

    @property
    def unmodelled_torque(self) -> float:
        """What the linear model k x leaves out at the equilibrium: ``c + p x_eq³`` [N m]."""
        x_eq = self.x_ref[0] - self.theta_ref
        return self.c + self.p * x_eq**3


def _pd(d: JointDesign, observer: TorqueObserver | None, feedback: str, hyst=False):
    kp, kd = d.model.pd_gains()
    inv = d.inverse(hyst)
    return TorsionFeedbackPD(
        kp, kd, inv, observer, feedback=feedback, theta_ref=d.theta_ref, u_ff=d.u_ff  # type: ignore[arg-type]
    )


def _vts(d: JointDesign) -> VTSObserver:
    return VTSObserver(d.J, d.model.omega_o, d.T, d.B)


def _motor_pd(d: JointDesign) -> Controller:
    kp, kd = d.model.pd_gains()
    return MotorPD(kp, kd, d.theta_ref, d.u_ff)


def _pi_vts(d: JointDesign) -> Controller:
    kp, _ = d.model.pd_gains()
    return IntegralVTS(_pd(d, _vts(d), "observer"), kp * d.model.omega_i, d.T)


def _kalman(d: JointDesign):
    return kalman_observer(d.model, d.u_ff)


ENTRIES: dict[str, Callable[[JointDesign], Controller]] = {
    "pd": _motor_pd,
    "pd+encoder": lambda d: _pd(d, None, "encoder"),
    "pd+vts": lambda d: _pd(d, _vts(d), "observer"),
    "pd+vts-hyst": lambda d: _pd(d, _vts(d), "observer", hyst=True),
    "pd+dob": lambda d: _pd(d, DisturbanceObserver(d.J, d.model.omega_o, d.T, B=d.B), "observer"),
    "pd+eso": lambda d: _pd(d, extended_state_observer(d.model), "observer"),
    "pd+luenberger": lambda d: _pd(d, luenberger_observer(d.model, d.u_ff), "observer"),
    "pd+kalman": lambda d: _pd(d, _kalman(d), "observer"),
    "pi+vts": _pi_vts,
    "lqr": lambda d: make_lqr(d.model, d.x_ref, d.u_ff),
    "lqg": lambda d: make_lqr(d.model, d.x_ref, d.u_ff, source="observer", observer=_kalman(d)),
    "singular-perturbation": lambda d: make_singular_perturbation(d.model, d.x_ref, d.u_ff),
    "sliding-mode": lambda d: make_link_smc(d.model, d.x_ref, d.u_ff, d.unmodelled_torque),
}

#: Entries whose torsion estimate comes from motor-side signals (and the observer each uses).
OBSERVERS: dict[str, str] = {
    "pd+vts": "vts",
    "pd+vts-hyst": "vts (hysteretic inverse)",
    "pd+dob": "dob",
    "pd+eso": "eso",
    "pd+luenberger": "luenberger",
    "pd+kalman": "kalman",
    "pi+vts": "vts",
    "lqg": "kalman (full state: x̂ = θ̂ − q̂)",
}


def build(name: str, design: JointDesign) -> Controller:
    """The zoo entry ``name`` for ``design``."""
    if name not in ENTRIES:
        raise ValueError(f"unknown zoo entry {name!r}; choose one of {', '.join(ENTRIES)}")
    return ENTRIES[name](design)
