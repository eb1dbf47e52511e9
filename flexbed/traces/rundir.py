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
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from flexbed.errors import FlexbedError, OutputBusyError

__all__ = [
    "RUN_FILES",
    "DirLock",
    "claim_output_dir",
    "claim_run_dir",
    "lock",
    "make_dir",
    "refuse_used",
    "write_atomic",
    "write_json_atomic",
]

#: What a run directory holds (figures are listed in run.json's ``files``).
RUN_FILES = (
    "run.json", "metrics.json", "trace.rrd", ".trajectory", ".write-test", ".run.json.tmp",
    ".metrics.json.tmp",
)  # fmt: skip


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


def refuse_used(
    out: Path, overwrite: bool, what: str, resumable: Callable[[Path], bool] | None = None
) -> list[str]:
    """The names ``out`` holds (none if it does not exist); :class:`OutputBusyError` if it
    holds any and neither ``overwrite`` nor ``resumable(out)`` allows using it. Touches
    nothing: a command can call it before its slow set-up, and again once ``out`` is locked."""
    present = sorted(p.name for p in out.iterdir()) if out.is_dir() else []
    if present and not overwrite and not (resumable is not None and resumable(out)):
        raise OutputBusyError(
            f"{out} already holds files ({', '.join(present[:4])}"
            f"{', ...' if len(present) > 4 else ''}); pass --overwrite to replace the "
            f"earlier {what}, or choose another --out"
        )
    return present


def claim_run_dir(out: Path, overwrite: bool) -> tuple[DirLock, bool]:
    """Create (or, with ``overwrite``, empty) and lock ``out`` for one run.

    Returns ``(lock, created)``. Raises :class:`OutputBusyError` if another process holds
    it, or if it holds files and ``overwrite`` is not set (or files that are not a run's).
    """
    return claim_output_dir(out, overwrite, "run", _earlier_run_files)


def claim_output_dir(
    out: Path,
    overwrite: bool,
    what: str,
    ours: Callable[[Path], set[str]],
    *,
    resumable: Callable[[Path], bool] | None = None,
) -> tuple[DirLock, bool]:
    """Create and lock ``out`` for one ``what`` ("run", "identify", "stability", "campaign").

    A directory that holds files is refused unless ``overwrite`` (then the files named by
    ``ours(out)`` are removed first, and anything else is refused) or ``resumable(out)`` says
    it holds the same work to continue (a campaign's own directory). Returns
    ``(lock, created)``.
    """
    created = make_dir(out)
    held = lock(out, what)
    try:
        present = refuse_used(out, overwrite, what, resumable)
        if present and overwrite:
            known = ours(out)
            foreign = [n for n in present if n not in known]
            if foreign:
                raise OutputBusyError(
                    f"{out} holds files that are not a flexbed {what}'s ({', '.join(foreign[:4])}"
                    f"); --overwrite only replaces a {what}'s output: choose another --out"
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


def files_named(*names: str, patterns: tuple[str, ...] = ("*.png",)) -> Callable[[Path], set[str]]:
    """An ``ours`` for :func:`claim_output_dir`: these names and files matching ``patterns``."""

    def ours(out: Path) -> set[str]:
        found = set(names) | {".write-test"}
        for pattern in patterns:
            found.update(p.name for p in out.glob(pattern))
        return found

    return ours


def write_atomic(path: Path, data: bytes) -> None:
    """Write ``path`` through a temporary file in the same directory and a rename, so that a
    reader (or a crash, a full disk) never sees a partial file: on failure the temporary file
    is removed and the ``OSError`` (naming ``path``) is raised."""
    tmp = path.with_name(f".{path.name}.tmp")
    try:
        with open(tmp, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except OSError as exc:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise OSError(exc.errno, exc.strerror or str(exc), str(path)) from None


def write_json_atomic(path: Path, obj: object, **kwargs) -> None:
    """``obj`` as indented JSON in ``path``, atomically (:func:`write_atomic`)."""
    write_atomic(path, (json.dumps(obj, indent=2, **kwargs) + "\n").encode())


def remove_if_empty(out: Path) -> bool:
    """Remove ``out`` if it is an empty directory (a run that wrote nothing)."""
    try:
        out.rmdir()
    except OSError:
        return False
    return True
