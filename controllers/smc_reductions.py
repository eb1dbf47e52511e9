"""The SMC paper's Remark 2.1 reductions: backlash and dead-zone laws.

Their defaults are the lines of the nominal :class:`~hysteresis.ExtendedHysteresis`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from hysteresis import ExtendedHysteresis, require

from . import kernels as K
from .smc_sliding import SlidingController

__all__ = ["BacklashSMC", "DeadZoneSMC"]

#: The nominal actuator whose lines the backlash and dead-zone laws default to.
_NOMINAL = ExtendedHysteresis()


@dataclass(frozen=True)
class BacklashSMC(SlidingController):
    """Backlash law (Remark 2.1, the paper's reduction to its ref. [3]).

    Backlash ``u = m (v − c_r)`` while rising, ``u = m (v − c_l)`` while falling, with
    ``|Δm| ≤ rho_m``, ``|Δc_k| ≤ rho_ck``::

        s < 0:  v = c_r − w/(r m) + κ f_r,   s > 0:  v = c_l − w/(r m) − κ f_l,
        f_k = rho_ck + (ρ̄ + ρ_m |w|/m) / (r (m − rho_m)).
    """

    slope: float = _NOMINAL.m_r
    c_r: float = _NOMINAL.c_r
    c_l: float = _NOMINAL.c_l
    rho_m: float = 0.75
    rho_cr: float = 0.35
    rho_cl: float = 0.35
    kernel_kind: ClassVar[int] = K.SMC_BACKLASH

    def __post_init__(self) -> None:
        super().__post_init__()
        require(
            self.slope - self.rho_m > 0 and min(self.rho_m, self.rho_cr, self.rho_cl) >= 0,
            f"BacklashSMC: need slope > rho_m >= 0 and rho_c >= 0, got slope={self.slope}, "
            f"rho_m={self.rho_m}",
        )


@dataclass(frozen=True)
class DeadZoneSMC(SlidingController):
    """Dead-zone law (Remark 2.1): ``u = m_r (v − c_r)`` for ``v ≥ c_r``, 0 between,
    ``m_l (v − c_l)`` for ``v ≤ c_l``, with bounds ``rho_m*``, ``rho_c*``.

    For ``s < 0`` the right branch ``v = max{c_r − w/(r m_r) + κ f_r, c_r + rho_cr}`` (outside
    every dead band), unless the left branch ``c_l − w/(r m_l) + κ f_l`` already lies left of
    ``c_l − rho_cl`` (a negative ``u`` suffices); ``f_k`` as in the v-form margin. Mirror for
    ``s > 0``.
    """

    m_r: float = _NOMINAL.m_r
    m_l: float = _NOMINAL.m_l
    c_r: float = _NOMINAL.c_r
    c_l: float = _NOMINAL.c_l
    rho_mr: float = 0.75
    rho_ml: float = 1.2
    rho_cr: float = 0.35
    rho_cl: float = 0.35
    kernel_kind: ClassVar[int] = K.SMC_DEADZONE

    def __post_init__(self) -> None:
        super().__post_init__()
        require(
            self.m_r > self.rho_mr >= 0 and self.m_l > self.rho_ml >= 0,
            "DeadZoneSMC: need m_k > rho_mk >= 0",
        )
