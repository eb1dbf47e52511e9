"""Exceptions a user can cause. The CLI prints each as one line and exits with status 2."""

from __future__ import annotations

from hysteresis import InvalidParameterError

__all__ = [
    "DivergenceError",
    "FlexbedError",
    "InvalidParameterError",
    "OverrideError",
    "UnknownScenarioError",
]


class FlexbedError(Exception):
    """Base of flexbed's user-facing errors."""


class UnknownScenarioError(FlexbedError, KeyError):
    """A scenario name that is not registered."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0])


class OverrideError(FlexbedError, ValueError):
    """A ``--set key=value`` override with an unknown key or a value of the wrong type."""


class DivergenceError(FlexbedError, RuntimeError):
    """The simulation produced NaN/Inf or MuJoCo flagged an unstable state."""

    def __init__(self, message: str, time: float, step: int) -> None:
        super().__init__(message)
        self.time = time
        self.step = step

    @classmethod
    def in_step(cls, time: float, step: int, what: str) -> DivergenceError:
        """The error for a step from ``time`` that produced a bad state (``what``)."""
        return cls(
            f"simulation diverged in the step from t={time:.6g} s ({what}): "
            "reduce dt, switch to integrator=implicitfast or rk4, or lower the gains",
            time=time,
            step=step,
        )
