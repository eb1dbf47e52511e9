"""Which loop runs a scenario: ``backend=auto|python|hybrid|compiled``.

* ``python``: :class:`~flexbed.sim.simulation.ClosedLoop` as written — Python callback, Python
  controller.
* ``hybrid``: the same Python loop and controller, with the plant's callbacks and memory commit
  compiled (:mod:`flexbed.sim.compiled`). Needs a kernel for every plant part.
* ``compiled``: the whole loop in one compiled function. Needs a kernel for every plant part and
  for the controller.
* ``auto`` (the default): compiled if possible, else hybrid, else python — except that a run
  of fewer than :data:`AUTO_MIN_STEPS` steps in a process that has not loaded the compiled
  backends yet runs python: loading numba and the cached kernels takes longer (≈ 0.45 s) than
  the Python loop needs for those steps (30–45 µs a step, ``flexbed bench``).

All four give bit-identical trajectories (``tests/test_differential.py``).

A part has a kernel when it is one of the exact types :mod:`flexbed.sim.compiled.programs` knows.
Any other part — a subclass, a plug-in controller, a sensing or actuation stage — either simply
is not one of those types, or says so explicitly: a class attribute ``has_kernel = False`` on
the plant, the controller or the loop, or an :class:`UnsupportedBackendError` raised while its
program is built. ``auto`` then falls back; an explicit ``compiled``/``hybrid`` is refused with
that error before anything runs.

This module imports neither numba nor the kernels' compiled forms until they are needed.
When they are needed and not on disk yet (:func:`flexbed.sim.kernel_cache.ready`), the first
compile is announced on stderr in one line; ``auto`` for one run of known length instead runs
that run on ``python`` (bit-identical) while a background process compiles them
(:func:`flexbed.sim.kernel_cache.start_warm_up`), and the next run finds them compiled.
"""

from __future__ import annotations

import sys
import warnings
from typing import Any, Literal

from flexbed.sim.kernel_support import UnsupportedBackendError, declared_without_kernel

__all__ = [
    "AUTO_MIN_STEPS",
    "BACKENDS",
    "Backend",
    "UnsupportedBackendError",
    "declared_without_kernel",
    "select_loop",
]

Backend = Literal["auto", "python", "hybrid", "compiled"]
BACKENDS: tuple[str, ...] = ("auto", "python", "hybrid", "compiled")
DEFAULT_BACKEND: Backend = "auto"
#: Below this many steps ``auto`` does not load the compiled backends for a run (module doc).
AUTO_MIN_STEPS = 15_000


def select_loop(
    loop: Any, backend: str = DEFAULT_BACKEND, steps: int | None = None
) -> tuple[Any, str]:
    """``(runnable loop, backend that will actually run)`` for ``loop`` under ``backend``.

    ``steps``: the length of the one run this is for (None: unknown or many runs, as a campaign
    worker's), which lets ``auto`` skip loading the compiled backends for a short run.
    The runnable loop has the :class:`~flexbed.sim.simulation.ClosedLoop` interface
    (``callback_installed``, ``start``, ``run``, ``snapshot``, ``restore``). Raises
    :class:`UnsupportedBackendError` if an explicitly requested backend cannot run ``loop``.
    """
    if backend not in BACKENDS:
        raise UnsupportedBackendError(
            f"unknown backend {backend!r}; choose one of {', '.join(BACKENDS)}"
        )
    short = steps is not None and steps < AUTO_MIN_STEPS
    if backend == "python" or (
        backend == "auto" and short and not _kernels_loaded()
    ):
        return loop, "python"
    from flexbed.sim import compiled

    if backend == "auto":
        wanted = compiled.kernel_backend(loop)
        if wanted == "python":
            return loop, "python"
    elif backend == "compiled":  # refused before anything compiles
        wanted = backend
        compiled.check_compiled(loop)
    else:
        wanted = backend
        compiled.check_hybrid(loop)
    try:
        if not _kernels_loaded():
            from flexbed.sim import kernel_cache

            if not kernel_cache.ready():
                if backend == "auto" and steps is not None and not kernel_cache.foreground():
                    # one run: it goes on in Python while a background process compiles
                    if kernel_cache.start_warm_up():
                        return loop, "python"
                kernel_cache.compile_now()
        runnable = compiled.compile_loop(loop) if wanted == "compiled" else None
    except UnsupportedBackendError as e:  # numba cannot serve flexbed's stamped cache
        if backend != "auto":
            raise
        warnings.warn(f"{e}; running backend=python", RuntimeWarning, stacklevel=2)
        return loop, "python"
    if runnable is not None:
        return runnable, "compiled"
    return compiled.hybrid_loop(loop), "hybrid"


def _kernels_loaded() -> bool:
    """The compiled loops are loaded in this process (their code compiled or read from disk)."""
    return "flexbed.sim.compiled.loop" in sys.modules
