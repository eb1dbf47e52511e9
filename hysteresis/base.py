"""The operator interface shared by every hysteresis model in flexbed.

An operator maps an input signal ``u`` to an output ``y = H[u]`` whose value depends on the
input's history only through an explicit memory vector ``state`` (float64, length
``state_size``). Evaluation and update are separate and pure:

* ``output(u, state)`` is the output reached when the input moves from the memory's input to
  ``u``. Calling it twice with the same arguments gives the same answer, so a multi-stage
  integrator may evaluate trial inputs without committing them.
* ``advance(u, state)`` returns the memory after that move; ``state`` is never modified.

Both hold for any step size: the models here are exact for piecewise-monotone input between
samples, so one big step equals many small ones (for rate-independent operators, a monotone
move). ``output(u, advance(u, s)) == output(u, s)`` always.

The same interface serves as a compliant-joint torque law (torsion x → torque) and as an
actuator nonlinearity (command v → delivered input u).
"""

from __future__ import annotations

import abc
from dataclasses import dataclass, fields
from typing import ClassVar

import numpy as np

__all__ = ["HysteresisOperator", "InvalidParameterError", "require"]


class InvalidParameterError(ValueError):
    """A model parameter violates a documented condition; the message names it and its value."""


def require(condition: bool, message: str) -> None:
    """Raise :class:`InvalidParameterError` with ``message`` unless ``condition`` holds."""
    if not condition:
        raise InvalidParameterError(message)


@dataclass(frozen=True)
class HysteresisOperator(abc.ABC):
    """Base class: frozen, validated parameters plus pure ``output``/``advance``.

    Subclasses are frozen dataclasses whose fields are the model parameters and that validate
    them in ``__post_init__``.
    """

    rate_independent: ClassVar[bool] = True

    @property
    @abc.abstractmethod
    def state_size(self) -> int:
        """Length of the memory vector."""

    @property
    def memory_names(self) -> tuple[str, ...]:
        """The memory entries' names, in order (the trace's channels ``owner.name``); an
        operator without its own names has them by position, ``"0"``, ``"1"``, …"""
        return tuple(str(i) for i in range(self.state_size))

    @abc.abstractmethod
    def initial_state(self, u0: float = 0.0) -> np.ndarray:
        """Memory of a virgin operator whose input rests at ``u0``."""

    @abc.abstractmethod
    def output(self, u: float, state: np.ndarray) -> float:
        """Output when the input moves from the memory's input to ``u`` (pure)."""

    @abc.abstractmethod
    def advance(self, u: float, state: np.ndarray) -> np.ndarray:
        """Memory after the input moves to ``u`` (returns a new array)."""

    def step_knots(self, u: float, state: np.ndarray) -> np.ndarray | None:
        """Inputs strictly between the memory's input and ``u``, in the order met, at which a
        piecewise-linear output changes slope (extra points are harmless), or ``None`` if it is not
        piecewise linear in the input. :func:`hysteresis.analysis.trace` uses it for exact loops.
        """
        return None

    # Batched paths: ``u`` has shape (n,), ``states`` shape (n, state_size). Subclasses with a
    # vectorised form override these; the defaults loop over the scalar path.
    def output_batch(self, u: np.ndarray, states: np.ndarray) -> np.ndarray:
        u = np.asarray(u, dtype=float)
        states = np.asarray(states, dtype=float).reshape(len(u), self.state_size)
        return np.array([self.output(float(ui), si) for ui, si in zip(u, states, strict=True)])

    def advance_batch(self, u: np.ndarray, states: np.ndarray) -> np.ndarray:
        u = np.asarray(u, dtype=float)
        states = np.asarray(states, dtype=float).reshape(len(u), self.state_size)
        out = [self.advance(float(ui), si) for ui, si in zip(u, states, strict=True)]
        return np.array(out, dtype=float).reshape(len(u), self.state_size)

    def simulate(self, u: np.ndarray, state: np.ndarray | None = None) -> np.ndarray:
        """Outputs along an input sequence, starting from ``state`` (virgin at ``u[0]`` if None)."""
        u = np.asarray(u, dtype=float)
        s = self.initial_state(float(u[0])) if state is None else np.asarray(state, dtype=float)
        y = np.empty_like(u)
        for i, ui in enumerate(u):
            y[i] = self.output(float(ui), s)
            s = self.advance(float(ui), s)
        return y

    def describe(self) -> dict[str, float | str]:
        """Flat parameter record for run metadata."""
        out: dict[str, float | str] = {"model": type(self).__name__}
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, (int, float, str)):
                out[f.name] = value
        return out
