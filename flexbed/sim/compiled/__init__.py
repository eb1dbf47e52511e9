"""Compiled backends: the shared kernels under numba, wired to libmujoco.

* :mod:`.jit` — ``njit(cache=True)`` of the kernel modules' own functions;
* :mod:`.programs` — the plant's and controller's parameters as flat programs (from the
  dataclass fields), or :class:`UnsupportedBackendError` for a part without a kernel;
* :mod:`.wiring` — program interpreters that call the kernels (no maths);
* :mod:`.callbacks` — the compiled ``mjcb_passive``/``mjcb_act_bias`` and their installation;
* :mod:`.loop` — the compiled and the hybrid loops.

Choose a backend with :func:`flexbed.sim.backends.select_loop`.
"""

from __future__ import annotations

from flexbed.sim.compiled.loop import CompiledLoop, HybridLoop
from flexbed.sim.kernel_support import UnsupportedBackendError, declared_without_kernel

__all__ = ["CompiledLoop", "HybridLoop", "UnsupportedBackendError", "compile_loop", "hybrid_loop"]


def compile_loop(loop) -> CompiledLoop:
    """The compiled form of ``loop``; raises :class:`UnsupportedBackendError` if impossible."""
    declared_without_kernel(loop, "loop")
    layer = getattr(loop, "sensing", None)
    if layer is not None and not layer.ideal:  # the layer is Python code of the loop
        raise UnsupportedBackendError(
            "backend=compiled has no kernel for a non-ideal sensing/actuation layer; "
            "use backend=python"
        )
    return CompiledLoop(loop)


def hybrid_loop(loop) -> HybridLoop:
    """``loop`` with its plant compiled; raises :class:`UnsupportedBackendError` if the plant
    has a part without a kernel."""
    return HybridLoop(loop)
