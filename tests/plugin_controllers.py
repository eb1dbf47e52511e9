"""Controller plug-ins used by the plug-in tests (imported as ``plugin_controllers``)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controllers import Controller, ControlStep, MotorPD

NOT_A_FACTORY = 42


@dataclass(frozen=True)
class RatePD(Controller):
    """``u = u_ff + kp (θ_r − θ) − kd θ̇``, written out again outside the package."""

    kp: float
    kd: float
    u_ff: float = 0.0
    sensors = ("motor_angle", "motor_velocity")
    actuators = ("motor",)
    internal_names = ("e",)

    def initial_state(self, y0):
        return np.zeros(0)

    def step(self, t, y, state):
        e = -y[0]
        u = self.u_ff + self.kp * e - self.kd * y[1]
        return ControlStep(np.array([u]), state, np.array([e]))


def pd(params, plant):
    """The joint.pd scenario's law from its parameters (must equal the built-in MotorPD)."""
    assert "motor" in plant.actuators and plant.control_period == params.dt
    u_ff = getattr(params, "u_ff", params.g if getattr(params, "gravity_ff", False) else 0.0)
    return RatePD(params.kp, params.kd, u_ff)


def soft_pd(params, plant):
    """Half the scenario's gains: differs from the built-in controller."""
    return RatePD(params.kp / 2, params.kd / 2)


def builtin_pd(params, plant):
    """A built-in controller type: runs on backend=compiled too."""
    return MotorPD(params.kp, params.kd, params.theta_ref, params.u_ff)


def raises(params, plant):
    raise RuntimeError("gain schedule missing\nsecond line")


def wrong_type(params, plant):
    return "not a controller"


def undeclared_sensor(params, plant):
    c = RatePD(1.0, 1.0)
    object.__setattr__(c, "sensors", ("motor_angle", "link_acceleration"))
    return c


def undeclared_actuator(params, plant):
    c = RatePD(1.0, 1.0)
    object.__setattr__(c, "actuators", ("elbow",))
    return c


@dataclass(frozen=True)
class _Shape(RatePD):
    def step(self, t, y, state):
        return ControlStep(np.array([1.0, 2.0]), state, np.array([0.0]))


@dataclass(frozen=True)
class _NaN(RatePD):
    def step(self, t, y, state):
        return ControlStep(np.array([np.nan]), state, np.array([0.0]))


def wrong_shape(params, plant):
    return _Shape(1.0, 1.0)


def nan_command(params, plant):
    return _NaN(1.0, 1.0)


@dataclass(frozen=True)
class _StepRaises(RatePD):
    def step(self, t, y, state):
        raise ZeroDivisionError("division by zero")


@dataclass(frozen=True)
class _Internals(RatePD):
    def step(self, t, y, state):
        return ControlStep(np.array([0.0]), state, np.zeros(3))


def step_raises(params, plant):
    return _StepRaises(1.0, 1.0)


def wrong_internals(params, plant):
    return _Internals(1.0, 1.0)


@dataclass(frozen=True)
class StatePD(Controller):
    """``v = −kp x1 − kd x2`` on the one-link SMC plant, with no internals."""

    kp: float
    kd: float
    sensors = ("angle", "velocity")
    actuators = ("actuator",)
    internal_names = ()

    def initial_state(self, y0):
        return np.zeros(0)

    def step(self, t, y, state):
        return ControlStep(np.array([-self.kp * y[0] - self.kd * y[1]]), state, np.zeros(0))


def smc_like(params, plant):
    """A plain state feedback for the SMC scenarios (none of the SMC internals)."""
    return StatePD(20.0, 5.0)
