"""Whether the compiled kernels are on disk, and what happens when they are not.

numba compiles the kernels once after an install (about 140 s on 2 idle cores for the whole
warm-up, minutes more on a loaded machine) and caches them (docs/kernels.md, "Numba's
cache"). This module tells a cold cache from a warm one without importing numba, and either
says so before compiling in the process or fills the cache in a background process while the
run itself goes on in Python:

* :data:`SOURCES` and :func:`stamp`: every source the compiled code holds functions or frozen
  constants of, and the hash numba's cache entries are stamped with
  (:mod:`flexbed.sim.compiled.jit` uses these);
* :func:`ready`: the warm-up (:mod:`flexbed.studies.kernel_warmup`) finished for this stamp, in
  this cache directory: it leaves a marker file named after the stamp;
* :func:`compile_now` — one line on stderr, then the warm-up, waited for;
* :func:`start_warm_up` — the background warm-up (at most one at a time, by a lock file),
  announced in one line.

Both backends give bit-identical results, so a run that goes on in Python while the kernels
compile gives the same numbers as a compiled one.
"""

from __future__ import annotations

import hashlib
import importlib.metadata
import os
import subprocess
import sys
import time
from pathlib import Path

import mujoco

import controllers.kernels
import controllers.zoo_kernels
import flexbed.sim.drive_kernels
import flexbed.sim.plant_kernels
import hysteresis.kernels
import hysteresis.layout

__all__ = [
    "COMPILE_SECONDS",
    "SOURCES",
    "announce_compile",
    "cache_dir",
    "compile_now",
    "mark_ready",
    "ready",
    "stamp",
    "start_warm_up",
]

#: What the notice quotes: the whole warm-up on 2 idle cores, 141.5 s measured with the zoo and
#: the drive kernels in the compiled package (docs/performance.md).
COMPILE_SECONDS = 140
#: Environment variable: ``foreground`` compiles in the run's own process, ``background``
#: lets ``backend=auto`` start a one-off run in Python while a background process compiles.
#: Unset: ``background`` when stderr is a terminal (someone is waiting), else ``foreground``
#: (a script, a CI job or a test gets the backend it asked for, and no process outlives it).
MODE_ENV = "FLEXBED_COMPILE"
_COMPILED_DIR = Path(__file__).resolve().parent / "compiled"

#: Every source the compiled code holds functions or frozen constants of.
SOURCES: tuple[str, ...] = tuple(
    sorted(
        {
            *(
                os.path.abspath(m.__file__)
                for m in (
                    hysteresis.kernels,
                    hysteresis.layout,
                    controllers.kernels,
                    controllers.zoo_kernels,
                    flexbed.sim.plant_kernels,
                    flexbed.sim.drive_kernels,
                )
            ),
            *(os.path.abspath(p) for p in _COMPILED_DIR.glob("*.py")),
        }
    )
)


def _numba_version() -> str:
    numba = sys.modules.get("numba")
    if numba is not None:
        return numba.__version__
    return importlib.metadata.version("numba")


def stamp(sources: tuple[str, ...] = SOURCES, numba_version: str | None = None) -> bytes:
    """The hash every cache entry of the compiled functions is stamped with: the sources'
    bytes, and the MuJoCo and numba versions."""
    h = hashlib.sha256()
    version = numba_version or _numba_version()
    h.update(f"mujoco {mujoco.__version__} numba {version}".encode())
    for path in sources:
        h.update(Path(path).read_bytes())
    return h.digest()


def cache_dir() -> Path:
    """Where numba caches the compiled package's functions: ``NUMBA_CACHE_DIR`` if set, else
    the package's ``__pycache__`` if writable, else the user cache."""
    env = os.environ.get("NUMBA_CACHE_DIR")
    if env:
        return Path(env)
    here = _COMPILED_DIR / "__pycache__"
    try:
        here.mkdir(exist_ok=True)
        if os.access(here, os.W_OK):
            return here
    except OSError:
        pass
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "numba"


def _marker(suffix: str) -> Path:
    return cache_dir() / f"flexbed-kernels-{stamp().hex()[:16]}.{suffix}"


def ready() -> bool:
    """True if every compiled function is in the disk cache for the current sources."""
    return _marker("ready").exists()


def mark_ready(seconds: float) -> None:
    """Record that the warm-up finished (it took ``seconds``)."""
    path = _marker("ready")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(f"{seconds:.1f}\n")


def foreground() -> bool:
    """Compile in the run's own process rather than in the background (:data:`MODE_ENV`)."""
    mode = os.environ.get(MODE_ENV, "").strip().lower()
    if mode in ("foreground", "background"):
        return mode == "foreground"
    try:
        return not sys.stderr.isatty()
    except (AttributeError, ValueError):
        return True


def announce_compile() -> None:
    """The one line before an in-process compile."""
    print(
        f"flexbed: compiling kernels, once after an install (~{COMPILE_SECONDS} s)",
        file=sys.stderr,
        flush=True,
    )


def module_command(module: str, *args: str) -> list[str]:
    """``python -m module args`` on *this* process's flexbed: ``-P`` keeps the working
    directory off the child's path (a source checkout there would otherwise be imported instead
    of the installed package, and the wrong kernel cache warmed), and this package's root goes
    first when the child would not find it by itself."""
    import flexbed

    root = str(Path(flexbed.__file__).resolve().parent.parent)
    code = (
        "import runpy, sys\n"
        f"root = {root!r}\n"
        "if root not in sys.path:\n"
        "    sys.path.insert(0, root)\n"
        f"sys.argv = [{module!r}, *{list(args)!r}]\n"
        f"runpy.run_module({module!r}, run_name='__main__', alter_sys=True)\n"
    )
    return [sys.executable, "-P", "-c", code]


def warm_up_command(*args: str) -> list[str]:
    """The command of the warm-up (:mod:`flexbed.studies.kernel_warmup`) for this flexbed."""
    return module_command("flexbed.studies.kernel_warmup", *args)


def compile_now() -> None:
    """Announce the compile, then run the warm-up in a child process and wait for it (this
    process then loads the kernels from the cache; if the warm-up fails, it compiles what it
    needs itself)."""
    announce_compile()
    subprocess.run(
        warm_up_command(),
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        check=False,
    )


def _alive(lock: Path) -> bool:
    """A warm-up holds ``lock``: its process is alive and the lock under 10 minutes old."""
    try:
        pid = int(lock.read_text().split()[0])
        if time.time() - lock.stat().st_mtime > 600:
            return False
        os.kill(pid, 0)
    except (OSError, ValueError, IndexError):
        return False
    return True


def start_warm_up() -> bool:
    """Start :mod:`flexbed.studies.kernel_warmup` in a background process (unless one is already
    running for this stamp) and say so in one line; True if one runs now."""
    lock = _marker("lock")
    try:
        lock.parent.mkdir(parents=True, exist_ok=True)
        if lock.exists() and not _alive(lock):
            lock.unlink(missing_ok=True)
        fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
    except FileExistsError:
        fd = None  # another run started it
    except OSError:
        return False
    if fd is not None:
        try:
            proc = subprocess.Popen(
                warm_up_command(str(lock)),
                stdin=subprocess.DEVNULL,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
                start_new_session=True,
            )
        except OSError:
            os.close(fd)
            lock.unlink(missing_ok=True)
            return False
        os.write(fd, f"{proc.pid}\n".encode())
        os.close(fd)
    print(
        f"flexbed: compiling kernels in the background, once after an install "
        f"(~{COMPILE_SECONDS} s); this run uses backend=python (same results), later runs "
        "the compiled kernels",
        file=sys.stderr,
        flush=True,
    )
    return True
