"""Hysteresis operators with explicit memory. Nothing here imports MuJoCo or Rerun.

See :mod:`hysteresis.base` for the interface every operator implements.
"""

from .base import HysteresisOperator, InvalidParameterError, require
from .composite import Parallel
from .elementary import Play, Polynomial, Stop
from .joint_law import JointTorqueLaw

__all__ = [
    "HysteresisOperator",
    "InvalidParameterError",
    "JointTorqueLaw",
    "Parallel",
    "Play",
    "Polynomial",
    "Stop",
    "require",
]
