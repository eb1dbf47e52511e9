"""Controller plug-ins that misbehave, for the error-contract tests (``plugin_faults``)."""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass

import numpy as np

from controllers import Controller, ControlStep


@dataclass(frozen=True)
class Faulty(Controller):
    """A motor PD that misbehaves from step ``after`` on, as ``how`` says."""

    how: str
    after: int = 0
    sensors = ("motor_angle", "motor_velocity")
    actuators = ("motor",)
    internal_names = ()

    def initial_state(self, y0):
        return np.zeros(1)

    def step(self, t, y, state):
        k = int(state[0])
        nxt = np.array([k + 1.0])
        if k >= self.after:
            if self.how == "exit0":
                sys.exit(0)
            if self.how == "exit3":
                sys.exit(3)
            if self.how == "none":
                return None
            if self.how == "string":
                return ControlStep("full throttle", nxt, np.zeros(0))
            if self.how == "block":
                time.sleep(3600)
            if self.how == "configured":
                return ControlStep(COMMAND[0], nxt, np.zeros(0))
        return ControlStep(np.array([-1e4 * y[0] - 200 * y[1]]), nxt, np.zeros(0))


#: What ``configured`` commands (set by the fuzz test before each run, in-process).
COMMAND: list[object] = [np.zeros(1)]


def configured(params, plant):
    return Faulty("configured")


def exit_in_factory(params, plant):
    sys.exit(0)


def exit0_mid_run(params, plant):
    return Faulty("exit0", after=20)


def exit3_mid_run(params, plant):
    return Faulty("exit3", after=20)


def none_mid_run(params, plant):
    return Faulty("none", after=20)


def string_command(params, plant):
    return Faulty("string")


def string_mid_run(params, plant):
    return Faulty("string", after=20)


def blocks(params, plant):
    """Blocks (sleeps an hour) from the 20th step on: a hung plug-in."""
    return Faulty("block", after=20)
