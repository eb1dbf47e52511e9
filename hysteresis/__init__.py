"""Hysteresis operators with explicit memory. Nothing here imports MuJoCo or Rerun.

See :mod:`hysteresis.base` for the interface every operator implements and
:mod:`hysteresis.analysis` for loop energy, lost motion and passivity.
"""

from . import analysis
from .base import HysteresisOperator, InvalidParameterError, require
from .composite import Parallel
from .elementary import Play, Polynomial, Stop
from .extended import ExtendedHysteresis, Segment, SegmentLine
from .joint_law import JointTorqueLaw

__all__ = [
    "ExtendedHysteresis",
    "HysteresisOperator",
    "InvalidParameterError",
    "JointTorqueLaw",
    "Parallel",
    "Play",
    "Polynomial",
    "Segment",
    "SegmentLine",
    "Stop",
    "analysis",
    "require",
]
