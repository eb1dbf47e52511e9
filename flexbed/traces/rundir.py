"""Output directories that never mix two runs' files.

:func:`lock` takes an advisory ``fcntl.flock`` on the directory itself (no lock file): a
second process on the same ``--out`` is refused at once, and the lock goes away with the
process however it ends. :func:`claim_run_dir` also refuses a directory that already holds
files, unless ``overwrite`` is set; then it first removes the earlier run's files (those a run
writes, and the ones listed in its ``run.json``) and refuses if anything else is there.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import shutil
from dataclasses import dataclass
from pathlib import Path

from flexbed.errors import FlexbedError, OutputBusyError

__all__ = ["RUN_FILES", "DirLock", "claim_run_dir", "lock", "make_dir"]

#: What a run directory holds (figures are listed in run.json's ``files``).
RUN_FILES = ("run.json", "metrics.json", "trace.rrd", ".trajectory", ".write-test")


class OutputDirError(FlexbedError, OSError):
    """The output directory cannot be created or written."""


@dataclass
class DirLock:
    """An exclusive advisory lock on a directory, held until :meth:`release`."""

    path: Path
    fd: int | None

    def release(self) -> None:
        if self.fd is not None:
            os.close(self.fd)
            self.fd = None


def make_dir(out: Path) -> bool:
    """Create ``out`` (and parents); True if it did not exist. :class:`OutputDirError` if
    it cannot be created or is not a directory."""
    existed = out.is_dir()
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / ".write-test"
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        raise OutputDirError(
            f"cannot write to output directory {out}: {exc.strerror or exc}; "
            "choose another --out"
        ) from None
    return not existed


def lock(out: Path, what: str) -> DirLock:
    """Lock the existing directory ``out`` for this process (``what``: "run", "campaign")."""
    fd = os.open(out, os.O_RDONLY | os.O_DIRECTORY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        raise OutputBusyError(
            f"{out} is in use by another flexbed process; wait for it to finish or choose "
            f"another --out for this {what}"
        ) from None
    return DirLock(out, fd)


def _earlier_run_files(out: Path) -> set[str]:
    names = set(RUN_FILES)
    with contextlib.suppress(OSError, ValueError, AttributeError):
        names.update(Path(f).name for f in json.loads((out / "run.json").read_text())["files"])
    names.update(p.name for p in out.glob("*.png"))  # figures of runs that did not list them
    return names


def claim_run_dir(out: Path, overwrite: bool) -> tuple[DirLock, bool]:
    """Create (or, with ``overwrite``, empty) and lock ``out`` for one run.

    Returns ``(lock, created)``. Raises :class:`OutputBusyError` if another process holds
    it, or if it holds files and ``overwrite`` is not set (or files that are not a run's).
    """
    created = make_dir(out)
    held = lock(out, "run")
    try:
        present = sorted(p.name for p in out.iterdir())
        if present and not overwrite:
            raise OutputBusyError(
                f"{out} already holds files ({', '.join(present[:4])}"
                f"{', ...' if len(present) > 4 else ''}); pass --overwrite to replace that "
                "run, or choose another --out"
            )
        if present:
            ours = _earlier_run_files(out)
            foreign = [n for n in present if n not in ours]
            if foreign:
                raise OutputBusyError(
                    f"{out} holds files that are not a flexbed run's ({', '.join(foreign[:4])}); "
                    "--overwrite only replaces a run: choose another --out"
                )
            for name in present:
                path = out / name
                if path.is_dir() and not path.is_symlink():
                    shutil.rmtree(path)
                else:
                    path.unlink()
    except BaseException:
        held.release()
        raise
    return held, created


def remove_if_empty(out: Path) -> bool:
    """Remove ``out`` if it is an empty directory (a run that wrote nothing)."""
    try:
        out.rmdir()
    except OSError:
        return False
    return True
