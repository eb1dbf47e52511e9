"""flexbed's exceptions and the one place that turns any exception into an exit status and one
line (see docs/errors.md for the contract).

* :class:`FlexbedError` — bad input (argument, parameter, path): exit 2.
* :class:`SimulationError` — the physics or the commands went wrong in a run: exit 1.
* :class:`Interrupted` — SIGINT/SIGTERM/SIGHUP: exit 128 + signal number (130/143/129).
* anything else — an unexpected failure: exit 1.
"""

from __future__ import annotations

import signal

from flexbed.signals import Interrupted, acknowledge, interrupt_in, saved_note
from hysteresis import InvalidParameterError

__all__ = [
    "CheckFailed",
    "DivergenceError",
    "FlexbedError",
    "Interrupted",
    "InvalidParameterError",
    "ModelCompileError",
    "MuJoCoWarningError",
    "OutputBusyError",
    "OverrideError",
    "SimulationError",
    "UnknownScenarioError",
    "WorkLimitError",
    "exit_request",
    "exit_status",
    "one_line",
    "report",
]

USER_ERROR = 2
RUN_FAILED = 1


class FlexbedError(Exception):
    """Base of flexbed's user-facing errors (exit status :attr:`exit_code`, default 2)."""

    exit_code = USER_ERROR


class UnknownScenarioError(FlexbedError, KeyError):
    """A scenario name that is not registered."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0])


class OverrideError(FlexbedError, ValueError):
    """A ``--set key=value`` override with an unknown key or a value of the wrong type."""


class ModelCompileError(FlexbedError, ValueError):
    """MuJoCo refused to compile the model built from the given parameters."""


class WorkLimitError(FlexbedError, ValueError):
    """A run whose step count or trace size would exceed a stated limit (refused up front)."""


class OutputBusyError(FlexbedError, OSError):
    """Another process holds the output directory, or it holds an earlier run's files."""


class CheckFailed(FlexbedError):
    """A ``--check`` comparison that found deviations or data it could not match (exit 1)."""

    exit_code = RUN_FAILED


class SimulationError(FlexbedError, RuntimeError):
    """A run whose physics or commands went wrong at ``time`` / ``step`` (exit 1).

    ``status`` is the word the run directory's ``run.json`` records.
    """

    exit_code = RUN_FAILED
    status = "failed"

    def __init__(self, message: str, time: float, step: int) -> None:
        super().__init__(message)
        self.time = time
        self.step = step


class DivergenceError(SimulationError):
    """The simulation produced NaN/Inf or MuJoCo flagged an unstable state."""

    status = "diverged"

    @classmethod
    def in_step(cls, time: float, step: int, what: str) -> DivergenceError:
        """The error for a step from ``time`` that produced a bad state (``what``)."""
        return cls(
            f"simulation diverged in the step from t={time:.6g} s ({what}): "
            "reduce dt, switch to integrator=implicitfast or rk4, or lower the gains",
            time=time,
            step=step,
        )


class MuJoCoWarningError(SimulationError):
    """MuJoCo raised a warning meaning it did not simulate what it was told (e.g. it zeroed
    a NaN/huge control, or dropped contacts)."""


def exit_request(exc: SystemExit) -> str:
    """What a ``sys.exit``/``SystemExit`` raised by code flexbed runs (a plug-in, a callback)
    becomes: one sentence; flexbed, not that code, chooses the exit status."""
    return (
        f"code run by flexbed (a controller plug-in or a callback) called sys.exit({exc.code!r}); "
        "a plug-in cannot end flexbed: raise an exception to fail the run instead"
    )


def one_line(text: object) -> str:
    """``text`` on one line: line breaks and runs of blanks become single separators."""
    lines = [" ".join(part.split()) for part in str(text).splitlines()]
    return "; ".join(line for line in lines if line)


def exit_status(exc: BaseException) -> int:
    """The exit status for ``exc`` (see module doc)."""
    exc = interrupt_in(exc) or exc
    if isinstance(exc, Interrupted):
        return 128 + exc.signum
    if isinstance(exc, KeyboardInterrupt):
        return 128 + signal.SIGINT
    if isinstance(exc, FlexbedError):
        return exc.exit_code
    if isinstance(exc, InvalidParameterError):
        return USER_ERROR
    return RUN_FAILED


def report(exc: BaseException) -> tuple[int, str]:
    """``(exit status, the one line to print)`` for an exception that ended a command."""
    code = exit_status(exc)
    interrupt = interrupt_in(exc)
    if interrupt is not None:
        acknowledge()
    if interrupt is not None and not isinstance(exc, KeyboardInterrupt):
        interrupt.saved = getattr(interrupt, "saved", None) or getattr(exc, "saved", None)
        exc = interrupt
    if isinstance(exc, KeyboardInterrupt):
        where = getattr(exc, "saved", None) or saved_note() or "nothing was written yet"
        what = exc if isinstance(exc, Interrupted) else Interrupted(signal.SIGINT)
        return code, f"flexbed: {what}; {where}"
    if isinstance(exc, OSError) and not isinstance(exc, FlexbedError) and exc.filename:
        return USER_ERROR, f"flexbed: error: cannot use {exc.filename}: {exc.strerror or exc}"
    if isinstance(exc, SystemExit) and getattr(exc, "summary", None) is None:
        exc.summary = exit_request(exc)
    text = getattr(exc, "summary", None)  # a run's own account of why it stopped
    if text is None:
        known = isinstance(exc, (FlexbedError, InvalidParameterError))
        text = one_line(exc) if known else f"{type(exc).__name__}: {one_line(exc)}"
    saved = getattr(exc, "saved", None)
    return code, f"flexbed: error: {text}" + (f" ({saved})" if saved else "")
