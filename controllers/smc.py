"""Sliding-mode control through an uncertain extended hysteresis (SMC paper, Sections 3–5).

The public face of the SMC controllers; each job lives in its own module:

* :mod:`controllers.smc_model`: the one-link plant of eq. (11) as the controller knows it
  (:class:`OneLinkModel`, φ) and the Section 5 design constants;
* :mod:`controllers.smc_bounds`: the uncertainty box of Assumption 2.1, its worst-case lines,
  robustness margins and the domains where each line holds (:class:`HysteresisBounds`);
* :mod:`controllers.smc_sliding`: the surface ``s = x2 + λ x1`` and the boundary layer shared by
  every law (:class:`SlidingController`);
* :mod:`controllers.smc_theorem`: Theorem 3.1's Θ rule and Lemma 3.1;
* :mod:`controllers.smc_classic`: the baseline that ignores the hysteresis;
* :mod:`controllers.smc_reductions`: the backlash and dead-zone laws of Remark 2.1.

The arithmetic of every law is :func:`controllers.kernels.smc_step`.
"""

from __future__ import annotations

from .smc_bounds import C_PARAMS, M_PARAMS, Domain, HysteresisBounds, LineBound, Outer
from .smc_classic import ClassicSMC
from .smc_model import (
    DELTA_A,
    DELTA_C,
    DELTA_M,
    EPSILON,
    ETA,
    KAPPA,
    LAMBDA,
    OneLinkModel,
    PhiKind,
    PhiTerm,
    phi,
    phi_code,
)
from .smc_reductions import BacklashSMC, DeadZoneSMC
from .smc_sliding import INTERNALS, Choice, SlidingController
from .smc_theorem import Lemma31SMC, Theorem31SMC, line_table

__all__ = [
    "C_PARAMS",
    "DELTA_A",
    "DELTA_C",
    "DELTA_M",
    "EPSILON",
    "ETA",
    "INTERNALS",
    "KAPPA",
    "LAMBDA",
    "M_PARAMS",
    "BacklashSMC",
    "Choice",
    "ClassicSMC",
    "DeadZoneSMC",
    "Domain",
    "HysteresisBounds",
    "Lemma31SMC",
    "LineBound",
    "OneLinkModel",
    "Outer",
    "PhiKind",
    "PhiTerm",
    "SlidingController",
    "Theorem31SMC",
    "line_table",
    "phi",
    "phi_code",
]
