"""Process-global MuJoCo callbacks, installed for one model and always restored.

MuJoCo's callbacks are global: the last one set wins, and a Python callback left set breaks
every later model compilation. :func:`installed_passive` therefore installs only after
compilation, lets the previous callback handle every other model, and restores it when the
last block using it ends, even on error and whatever the order in which blocks end. The
previous callback may be Python or compiled (a ctypes function pointer, see
:mod:`flexbed.sim.compiled.callbacks`); either is forwarded to.
"""

from __future__ import annotations

import ctypes
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

import mujoco

__all__ = [
    "LIBMUJOCO",
    "captured_warnings",
    "installed_act_bias",
    "installed_passive",
    "profiling_timers_off",
]

#: The ``libmujoco`` the bindings use, for the C globals and functions they do not expose.
LIBMUJOCO = ctypes.CDLL(str(next(Path(mujoco.__file__).parent.glob("libmujoco.so*"))))

PassiveFn = Callable[[mujoco.MjModel, mujoco.MjData], None]


def _forwardable(previous):
    """``previous`` as a callable of MuJoCo's Python objects (a ctypes function pointer is
    called with the structs' addresses)."""
    if isinstance(previous, ctypes._CFuncPtr):
        return lambda m, d, *rest: previous(m._address, d._address, *rest)
    return previous


class _Hook:
    """One process-global MuJoCo hook shared by any number of ``with`` blocks.

    Each block registers an entry; while any is registered, a dispatcher built for exactly
    the current entries is installed, and the hook found before the first entry is put back
    when the last leaves, in whatever order the blocks end (nested, interleaved or out of
    order), so no Python callback outlives them. If something else replaced the dispatcher
    meanwhile (a compiled callback), that one is left in place for its owner to restore.
    """

    def __init__(self, get: Callable, set_: Callable, make: Callable) -> None:
        self._get, self._set, self._make = get, set_, make
        self.entries: list[tuple[object, Callable]] = []
        self._outer = None
        self._installed = None

    def enter(self, key: object, fn: Callable) -> tuple[object, Callable]:
        entry = (key, fn)
        if not self.entries:
            self._outer = self._get()
        self.entries.append(entry)
        self._install(self._make(tuple(self.entries), self._outer))
        return entry

    def leave(self, entry: tuple[object, Callable]) -> None:
        self.entries = [e for e in self.entries if e is not entry]
        if self.entries:
            self._install(self._make(tuple(self.entries), self._outer))
            return
        outer, self._outer = self._outer, None
        if self._installed is None or self._get() is self._installed:
            self._set(outer)
        self._installed = None

    def _install(self, fn: Callable) -> None:
        current = self._get()
        if self._installed is None or current is self._installed or current is self._outer:
            self._set(fn)
            self._installed = fn


def _passive_dispatcher(entries, outer):
    outer = _forwardable(outer)
    if len(entries) == 1:  # the usual case, on the hot path: one identity test per call
        ((model, fn),) = entries

        def dispatch(m: mujoco.MjModel, d: mujoco.MjData) -> None:
            if m is model:
                fn(m, d)
            elif outer is not None:
                outer(m, d)

        return dispatch

    def dispatch_many(m: mujoco.MjModel, d: mujoco.MjData) -> None:
        for model, fn in reversed(entries):
            if m is model:
                fn(m, d)
                return
        if outer is not None:
            outer(m, d)

    return dispatch_many


def _bias_dispatcher(entries, outer):
    outer = _forwardable(outer)

    def dispatch(m: mujoco.MjModel, d: mujoco.MjData, i: int) -> float:
        for model, fn in reversed(entries):
            if m is model:
                return fn(m, d, i)
        return outer(m, d, i) if outer is not None else 0.0

    return dispatch


def _warning_dispatcher(entries, outer):
    sink = entries[-1][1]  # the newest block collects

    def dispatch(msg) -> None:
        sink(str(msg).strip())

    return dispatch


_PASSIVE = _Hook(mujoco.get_mjcb_passive, mujoco.set_mjcb_passive, _passive_dispatcher)
_ACT_BIAS = _Hook(mujoco.get_mjcb_act_bias, mujoco.set_mjcb_act_bias, _bias_dispatcher)
_WARNING = _Hook(mujoco.get_mju_user_warning, mujoco.set_mju_user_warning, _warning_dispatcher)


@contextmanager
def _registered(hook: _Hook, key: object, fn: Callable) -> Iterator[None]:
    entry = hook.enter(key, fn)
    try:
        yield
    finally:
        hook.leave(entry)


def installed_passive(model: mujoco.MjModel, fn: PassiveFn):
    """Run ``fn(m, d)`` as ``mjcb_passive`` for ``model`` within the ``with`` block; other
    models get the callback that was installed before."""
    return _registered(_PASSIVE, model, fn)


def installed_act_bias(
    model: mujoco.MjModel, fn: Callable[[mujoco.MjModel, mujoco.MjData, int], float]
):
    """Run ``fn(m, d, id)`` as ``mjcb_act_bias`` for ``model`` within the ``with`` block."""
    return _registered(_ACT_BIAS, model, fn)


def captured_warnings(sink: list[str]):
    """Collect MuJoCo's warning texts into ``sink`` instead of printing them (the newest
    active block collects)."""
    return _registered(_WARNING, None, sink.append)


_TIMER = ctypes.c_void_p.in_dll(LIBMUJOCO, "mjcb_time")


class _TimerSwitch:
    """The clock saved by the first open :func:`profiling_timers_off` block."""

    depth = 0
    saved: int | None = None


@contextmanager
def profiling_timers_off() -> Iterator[None]:
    """Within the block MuJoCo's profiling timers (``mjData.timer``) are off.

    The Python bindings install a clock as ``mjcb_time`` when they load; MuJoCo then reads it
    around every pipeline stage, about 40 % of a step of these small models (RK4: 2.8 µs of
    6.6 µs, ``flexbed bench``). The clock only feeds ``mjData.timer``, never the physics, so a
    run turns it off and computes the same state bit for bit. A clock the user installed
    (``mujoco.set_mjcb_time``) is left alone. Blocks nest and may end in any order; the clock
    comes back when the last one ends.
    """
    if mujoco.get_mjcb_time() is not None:  # the user's own clock: theirs to keep
        yield
        return
    sw = _TimerSwitch
    if sw.depth == 0:
        sw.saved = _TIMER.value
        _TIMER.value = None
    sw.depth += 1
    try:
        yield
    finally:
        sw.depth -= 1
        if sw.depth == 0:
            if mujoco.get_mjcb_time() is None:
                _TIMER.value = sw.saved
            sw.saved = None
