"""Process-global MuJoCo callbacks, installed for one model and always restored.

MuJoCo's callbacks are global: the last one set wins, and setting a Python callback while a
model compiles fails. :func:`installed_passive` therefore installs only after compilation, lets
the previous callback handle every other model, and restores it on exit, even on error. The
previous callback may be Python or compiled (a ctypes function pointer, see
:mod:`flexbed.compiled.callbacks`); either is forwarded to.
"""

from __future__ import annotations

import ctypes
from collections.abc import Callable, Iterator
from contextlib import contextmanager

import mujoco

__all__ = ["captured_warnings", "installed_act_bias", "installed_passive"]

PassiveFn = Callable[[mujoco.MjModel, mujoco.MjData], None]


def _forwardable(previous):
    """``previous`` as a callable of MuJoCo's Python objects (a ctypes function pointer is
    called with the structs' addresses)."""
    if isinstance(previous, ctypes._CFuncPtr):
        return lambda m, d, *rest: previous(m._address, d._address, *rest)
    return previous


@contextmanager
def installed_passive(model: mujoco.MjModel, fn: PassiveFn) -> Iterator[None]:
    """Run ``fn(m, d)`` as ``mjcb_passive`` for ``model`` within the ``with`` block."""
    previous = mujoco.get_mjcb_passive()
    forward = _forwardable(previous)

    def dispatch(m: mujoco.MjModel, d: mujoco.MjData) -> None:
        if m is model:
            fn(m, d)
        elif forward is not None:
            forward(m, d)

    mujoco.set_mjcb_passive(dispatch)
    try:
        yield
    finally:
        mujoco.set_mjcb_passive(previous)


@contextmanager
def installed_act_bias(
    model: mujoco.MjModel, fn: Callable[[mujoco.MjModel, mujoco.MjData, int], float]
) -> Iterator[None]:
    """Run ``fn(m, d, id)`` as ``mjcb_act_bias`` for ``model`` within the ``with`` block."""
    previous = mujoco.get_mjcb_act_bias()
    forward = _forwardable(previous)

    def dispatch(m: mujoco.MjModel, d: mujoco.MjData, i: int) -> float:
        if m is model:
            return fn(m, d, i)
        return forward(m, d, i) if forward is not None else 0.0

    mujoco.set_mjcb_act_bias(dispatch)
    try:
        yield
    finally:
        mujoco.set_mjcb_act_bias(previous)


@contextmanager
def captured_warnings(sink: list[str]) -> Iterator[None]:
    """Collect MuJoCo's warning texts into ``sink`` instead of printing them."""
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(lambda msg: sink.append(str(msg).strip()))
    try:
        yield
    finally:
        mujoco.set_mju_user_warning(previous)
