"""SIGINT, SIGTERM and SIGHUP handled alike: each raises :class:`~flexbed.errors.Interrupted`.

The first signal raises at whatever Python is doing; later ones are ignored, so that the
clean-up after the first (closing the trace, writing ``run.json``) is never cut short. Inside
:func:`deferred` a signal is only noted, and raised when the block ends (or as soon as a
:func:`deferred` block is not active). Standard library only: :mod:`flexbed.entry` installs
these handlers before anything heavy is imported.
"""

from __future__ import annotations

import signal
from contextlib import contextmanager
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from collections.abc import Callable, Iterator

__all__ = ["SIGNALS", "Interrupted", "deferred", "handling", "hold", "install", "restore"]

SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


class _State:
    raised = False  # the first signal has been raised; ignore the rest
    depth = 0  # nesting of deferred()
    pending: int | None = None


class Interrupted(KeyboardInterrupt):
    """A termination signal (SIGINT, SIGTERM, SIGHUP) received by a flexbed process.

    ``saved`` (set by whoever closed files on the way out) says what was kept."""

    def __init__(self, signum: int = signal.SIGINT) -> None:
        super().__init__(signum)
        self.signum = int(signum)
        self.saved: str | None = None

    @property
    def signame(self) -> str:
        return signal.Signals(self.signum).name

    def __str__(self) -> str:
        return f"interrupted by {self.signame}"


def _interrupted(signum: int) -> Interrupted:
    return Interrupted(signum)


def _handler(signum: int, frame) -> None:
    if _State.raised:
        return
    if _State.depth:
        _State.pending = _State.pending or signum
        return
    _State.raised = True
    raise _interrupted(signum)


def install() -> dict[int, object]:
    """Install the handlers (main thread only); returns the previous ones for :func:`restore`."""
    _State.raised, _State.depth, _State.pending = False, 0, None
    previous = {}
    try:
        for s in SIGNALS:
            previous[s] = signal.signal(s, _handler)
    except ValueError:  # not the main thread: signals stay with whoever handles them there
        restore(previous)
        return {}
    return previous


def restore(previous: dict[int, object]) -> None:
    for s, h in previous.items():
        signal.signal(s, h)


@contextmanager
def handling() -> Iterator[None]:
    """The handlers installed for the ``with`` block, the previous ones restored after."""
    previous = install()
    try:
        yield
    finally:
        restore(previous)


def hold() -> Callable[[], None]:
    """Start a stretch a signal must not cut (nestable); returns its ``release`` function,
    which raises a signal received meanwhile (and does nothing when called again)."""
    _State.depth += 1
    done = False

    def release() -> None:
        nonlocal done
        if done:
            return
        done = True
        _State.depth -= 1
        if not _State.depth and _State.pending is not None and not _State.raised:
            signum, _State.pending = _State.pending, None
            _State.raised = True
            raise _interrupted(signum)

    return release


@contextmanager
def deferred() -> Iterator[None]:
    """A block a signal must not cut: a signal received inside raises when it ends."""
    release = hold()
    try:
        yield
    finally:
        release()
