"""Hysteresis operators with explicit memory. Nothing here imports MuJoCo or Rerun.

See :mod:`hysteresis.base` for the interface every operator implements and
:mod:`hysteresis.analysis` for loop energy, lost motion and passivity.
"""

from . import analysis
from .base import HysteresisOperator, InvalidParameterError, require
from .bouc_wen import BoucWen
from .composite import Parallel
from .dahl import Dahl
from .elementary import Play, Polynomial, Stop
from .extended import ExtendedHysteresis, Segment, SegmentLine
from .joint_law import JointTorqueLaw
from .maxwell_slip import MaxwellSlip
from .prandtl_ishlinskii import PrandtlIshlinskii

__all__ = [
    "BoucWen",
    "Dahl",
    "ExtendedHysteresis",
    "HysteresisOperator",
    "InvalidParameterError",
    "JointTorqueLaw",
    "MaxwellSlip",
    "Parallel",
    "Play",
    "Polynomial",
    "PrandtlIshlinskii",
    "Segment",
    "SegmentLine",
    "Stop",
    "analysis",
    "require",
]
