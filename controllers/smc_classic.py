"""The classic sliding-mode baseline: a linear actuator assumed, the hysteresis ignored."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

from hysteresis import require

from . import kernels as K
from .smc_sliding import SlidingController

__all__ = ["ClassicSMC"]


@dataclass(frozen=True)
class ClassicSMC(SlidingController):
    """Baseline that ignores the hysteresis, assuming a linear actuator ``u = gain·v``:
    ``v = (−w − κ ρ̄ sat(s/ε)) / (r gain)``."""

    gain: float = 1.0
    kernel_kind: ClassVar[int] = K.SMC_CLASSIC

    def __post_init__(self) -> None:
        super().__post_init__()
        require(math.isfinite(self.gain) and self.gain > 0, "ClassicSMC: need gain > 0")
