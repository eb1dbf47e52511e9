"""Observers and controllers. Nothing here imports MuJoCo or Rerun: they see only the
measurements they declare and return actuator commands (see :mod:`controllers.base`)."""

from .base import Controller, ControlStep
from .open_loop import SineTorque
from .pd import MotorPD
from .vts import TorsionInverse, VTSController, VTSObserver

__all__ = [
    "ControlStep",
    "Controller",
    "MotorPD",
    "SineTorque",
    "TorsionInverse",
    "VTSController",
    "VTSObserver",
]
