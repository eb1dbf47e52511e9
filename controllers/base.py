"""The controller interface: a discrete-time system with explicit state.

A controller declares the sensors it reads and the actuators it writes, by name. The
simulation gathers exactly those sensors into ``y`` (in the declared order) and writes the
returned ``u`` into exactly those actuators, so a controller cannot see what it did not
declare: a VTS controller that declares only motor-side sensors *cannot* use the link encoder.

One control update is ``x[n+1], u[n], w[n] = step(t[n], y[n], x[n])`` with ``x`` the state
(never mutated in place), ``u`` the actuator commands and ``w`` named internal signals for
logging (``internal_names``). The same code runs in closed loop and on a recorded sensor
stream (replay).
"""

from __future__ import annotations

import abc
from typing import NamedTuple

import numpy as np

__all__ = ["ControlStep", "Controller"]


class ControlStep(NamedTuple):
    u: np.ndarray
    state: np.ndarray
    internals: np.ndarray


class Controller(abc.ABC):
    """Base class for controllers and observer–controller pairs."""

    #: Sensor names read, in the order of ``y``.
    sensors: tuple[str, ...] = ()
    #: Actuator names written, in the order of ``u``.
    actuators: tuple[str, ...] = ()
    #: Names of the entries of ``internals``.
    internal_names: tuple[str, ...] = ()

    @abc.abstractmethod
    def initial_state(self, y0: np.ndarray) -> np.ndarray:
        """State at the first update, given the first measurement."""

    @abc.abstractmethod
    def step(self, t: float, y: np.ndarray, state: np.ndarray) -> ControlStep:
        """One update (pure: ``state`` is not modified)."""
