"""SIGINT, SIGTERM and SIGHUP handled alike: each raises :class:`~flexbed.errors.Interrupted`.

The first signal raises at whatever Python is doing; later ones are ignored, so that the
clean-up after the first (closing the trace, writing ``run.json``) is never cut short. Inside
:func:`deferred` a signal is only noted, and raised when the block ends. Where Python swallows
the handler's exception (it can land in a weakref callback during an import), :func:`check`
raises it at the next check point instead. Standard library only: :mod:`flexbed.entry` installs
these handlers before anything heavy is imported.
"""

from __future__ import annotations

import signal
from contextlib import contextmanager
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from collections.abc import Callable, Iterator

__all__ = [
    "SIGNALS",
    "Interrupted",
    "acknowledge",
    "check",
    "deferred",
    "handling",
    "hold",
    "install",
    "interrupt_in",
    "note_saved",
    "restore",
    "saved_note",
]

SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


class _State:
    received: int | None = None  # the first signal; later ones are ignored
    acknowledged = False  # its Interrupted has been caught by a clean-up path
    depth = 0  # nesting of hold()/deferred()
    saved: str | None = None  # what the command has completed on disk (see note_saved)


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


def interrupt_in(exc: BaseException) -> KeyboardInterrupt | None:
    """The interrupt behind ``exc``: itself, or one it was raised from or during, or else the
    signal received and not yet handled (a signal inside a C extension's import surfaces as
    an unrelated ``ImportError``, e.g. "initialization failed")."""
    seen: set[int] = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return exc
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    if _State.received is not None and not _State.acknowledged:
        return _interrupted(_State.received)
    return None


def _handler(signum: int, frame) -> None:
    if _State.received is not None:
        return
    _State.received = signum
    if not _State.depth:
        raise _interrupted(signum)


def check() -> None:
    """Raise the signal received if nothing has handled it yet: where Python swallows an
    exception (a weakref callback, ``__del__``) the handler's raise is lost, so the command
    line and the runner call this at their check points."""
    if _State.received is not None and not _State.acknowledged and not _State.depth:
        _State.acknowledged = True
        raise _interrupted(_State.received)


def note_saved(text: str | None) -> None:
    """Record what the command has finished writing, so that a signal arriving after that
    says so (instead of "nothing was written yet")."""
    _State.saved = text


def saved_note() -> str | None:
    """What :func:`note_saved` last recorded in this command (None: nothing yet)."""
    return _State.saved


def acknowledge() -> None:
    """The signal's Interrupted has been caught by a clean-up path: do not raise it again."""
    _State.acknowledged = True


def install() -> dict[int, object]:
    """Install the handlers (main thread only); returns the previous ones for :func:`restore`."""
    if signal.getsignal(signal.SIGTERM) is _handler:  # already ours (the console script)
        return {}
    _State.received, _State.acknowledged, _State.depth = None, False, 0
    _State.saved = None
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
        check()

    return release


@contextmanager
def deferred() -> Iterator[None]:
    """A block a signal must not cut: a signal received inside raises when it ends."""
    release = hold()
    try:
        yield
    finally:
        release()
