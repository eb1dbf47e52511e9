"""Compiled backends: the shared kernels under numba, wired to libmujoco.

* :mod:`.jit` — ``njit(cache=True)`` of the kernel modules' own functions;
* :mod:`.programs` — the plant's and controller's parameters as flat programs (from the
  dataclass fields), or :class:`UnsupportedBackendError` for a part without a kernel;
* :mod:`.wiring` — program interpreters that call the kernels (no maths);
* :mod:`.callbacks` — the compiled ``mjcb_passive``/``mjcb_act_bias`` and their installation;
* :mod:`.loop` — the compiled and the hybrid loops.

Choose a backend with :func:`flexbed.sim.backends.select_loop`. Importing this package loads
neither numba nor the compiled code: :func:`kernel_backend` decides from the programs alone,
:func:`compile_loop` and :func:`hybrid_loop` load the compiled loops.
"""

from __future__ import annotations

from flexbed.sim.kernel_support import UnsupportedBackendError, declared_without_kernel

__all__ = [
    "CompiledLoop",
    "HybridLoop",
    "UnsupportedBackendError",
    "check_compiled",
    "check_hybrid",
    "compile_loop",
    "hybrid_loop",
    "kernel_backend",
]


def __getattr__(name: str):
    if name in ("CompiledLoop", "HybridLoop"):
        from flexbed.sim.compiled import loop

        return getattr(loop, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def check_compiled(loop) -> None:
    """Raise :class:`UnsupportedBackendError` unless every part of ``loop`` has a kernel."""
    from flexbed.sim.compiled.programs import controller_program, plant_program

    declared_without_kernel(loop, "loop")
    layer = getattr(loop, "sensing", None)
    if layer is not None and not layer.ideal:  # the layer is Python code of the loop
        raise UnsupportedBackendError(
            "backend=compiled has no kernel for a non-ideal sensing/actuation layer; "
            "use backend=python"
        )
    plant_program(loop.plant)
    controller_program(loop.controller)


def kernel_backend(loop) -> str:
    """What ``backend=auto`` runs ``loop`` on, decided without loading numba: ``compiled``
    if every part has a kernel, else ``hybrid`` if the plant's parts have, else ``python``."""
    try:
        check_compiled(loop)
        return "compiled"
    except UnsupportedBackendError:
        pass
    try:
        check_hybrid(loop)
        return "hybrid"
    except UnsupportedBackendError:
        return "python"


def check_hybrid(loop) -> None:
    """Raise :class:`UnsupportedBackendError` unless every part of ``loop``'s plant has a
    kernel."""
    from flexbed.sim.compiled.programs import plant_program

    plant_program(loop.plant)


def compile_loop(loop):
    """The compiled form of ``loop``; raises :class:`UnsupportedBackendError` if impossible."""
    check_compiled(loop)
    from flexbed.sim.compiled.loop import CompiledLoop

    return CompiledLoop(loop)


def hybrid_loop(loop):
    """``loop`` with its plant compiled; raises :class:`UnsupportedBackendError` if the plant
    has a part without a kernel."""
    from flexbed.sim.compiled.loop import HybridLoop

    return HybridLoop(loop)
