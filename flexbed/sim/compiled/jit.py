"""jit-compile the shared kernels: the same functions the Python classes call, under numba.

:func:`jit_module` takes a kernel module (:mod:`hysteresis.kernels`, :mod:`controllers.kernels`,
or the wiring in :mod:`flexbed.sim.compiled.programs`) and returns a namespace in which each of its
functions is ``numba.njit(cache=True)`` applied to a copy of that very function whose globals
resolve the other kernels to their compiled forms. No source is rewritten: the bytecode is the
module's own.

Every function is inlined into its compiled callers (numba's ``inline="always"``): a plant
callback then runs as one function instead of a chain of calls that pass arrays as structures,
which made up a third of the compiled loop's own cost. The per-kind fan-outs in
:data:`NOT_INLINED` stay calls: inlined, each call site would get a copy of every operator or
controller, and the first compilation would take three times as long.

Compiled code is cached on disk. numba keys a cache entry on its own source file only, so a
kernel compiled into a caller from another file would go stale when that file changes, and so
would a module-level constant numba froze into the code. The cache entries of these functions
are therefore stamped with a hash of every source whose functions or constants the compiled
code holds (:data:`SOURCES`: the kernel modules, :mod:`hysteresis.layout` whose offsets they
freeze, :mod:`flexbed.sim.plant_kernels` and this package), and of the MuJoCo and numba versions
(the wiring passes MuJoCo's constants at run time; the versions guard what remains: the layout
of ``mjData`` the compiled code reads). ``tests/test_compiled_cache.py`` checks that every
constant a compiled module imports comes from a stamped source and that an edited frozen
constant is a cache miss.

The stamp works through numba's cache-locator list (``numba.core.caching.CacheImpl.
_locator_classes``, private): with a numba that lacks it, importing this module raises
:class:`~flexbed.sim.kernel_support.UnsupportedBackendError` (one line; ``backend=auto`` then
runs python with a note).
"""

from __future__ import annotations

import hashlib
import math
import os
import types
from pathlib import Path

import mujoco
import numba
import numpy as np
from numba import njit
from numba.core import caching

import controllers.kernels
import controllers.zoo_kernels
import flexbed.sim.plant_kernels
import hysteresis.kernels
import hysteresis.layout
from flexbed.sim.kernel_support import UnsupportedBackendError

__all__ = ["NOT_INLINED", "SOURCES", "TESTED_NUMBA", "jit_module"]

#: Dispatchers over every operator / controller kind: compiled once each, called.
NOT_INLINED = frozenset({"operator_output", "operator_advance", "control"})
#: The numba versions the stamped cache is tested with (pyproject.toml pins the same range).
TESTED_NUMBA = ">=0.60,<0.69"

#: Every source the compiled code holds functions or frozen constants of (module doc).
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
                )
            ),
            *(os.path.abspath(p) for p in Path(__file__).parent.glob("*.py")),
        }
    )
)


def stamp(sources: tuple[str, ...] = SOURCES) -> bytes:
    """The hash every cache entry of the compiled functions is stamped with: the sources'
    bytes, and the MuJoCo and numba versions."""
    h = hashlib.sha256()
    h.update(f"mujoco {mujoco.__version__} numba {numba.__version__}".encode())
    for path in sources:
        h.update(Path(path).read_bytes())
    return h.digest()


_STAMP = stamp()

_LOCATORS = getattr(getattr(caching, "CacheImpl", None), "_locator_classes", None)
_BASES = ("UserProvidedCacheLocator", "InTreeCacheLocator", "UserWideCacheLocator")
if not isinstance(_LOCATORS, list) or not all(hasattr(caching, b) for b in _BASES):
    raise UnsupportedBackendError(
        f"numba {numba.__version__} moved numba.core.caching.CacheImpl._locator_classes, "
        f"through which the compiled backends stamp their cache (tested: numba{TESTED_NUMBA}); "
        f"install numba{TESTED_NUMBA} or use backend=python"
    )


class _Stamped:
    """Cache locator mixin: only for :data:`SOURCES`, stamped with all of them."""

    @classmethod
    def from_function(cls, py_func, py_file):
        if os.path.abspath(py_file) not in SOURCES:
            return None
        return super().from_function(py_func, py_file)

    def get_source_stamp(self):
        return _STAMP


class _UserProvided(_Stamped, caching.UserProvidedCacheLocator):
    pass


class _InTree(_Stamped, caching.InTreeCacheLocator):
    pass


class _UserWide(_Stamped, caching.UserWideCacheLocator):
    pass


if not any(isinstance(c, type) and issubclass(c, _Stamped) for c in _LOCATORS):
    _LOCATORS[0:0] = [_UserProvided, _InTree, _UserWide]


@njit(cache=True)
def _cbrt(x):
    return np.cbrt(x)


#: Library functions numba lacks, by their nopython equivalent (same libm routine, same bits:
#: the differential tests compare both backends bit for bit).
_COMPILED: dict[object, object] = {math.cbrt: _cbrt}  # Python function -> its compiled form


def jit_module(module: types.ModuleType) -> dict[str, object]:
    """``{name: compiled function}`` for every function defined in ``module`` (and the
    already-compiled kernels it imports), plus its other globals unchanged.

    Every function is inlined into its compiled callers except the fan-outs of
    :data:`NOT_INLINED` (module doc); the functions named in the module's ``INLINE`` always are:
    a kernel that takes a function argument must be, or numba embeds that function's address in
    its callers, which then cannot be cached on disk."""
    ns = dict(vars(module))
    own = []
    for name, obj in vars(module).items():
        if isinstance(obj, types.FunctionType | types.BuiltinFunctionType) and obj in _COMPILED:
            ns[name] = _COMPILED[obj]
        elif isinstance(obj, types.FunctionType) and obj.__module__ == module.__name__:
            own.append((name, obj))
    for name, fn in own:
        copy = types.FunctionType(fn.__code__, ns, name, fn.__defaults__, fn.__closure__)
        copy.__qualname__ = fn.__qualname__
        copy.__module__ = fn.__module__
        copy.__doc__ = fn.__doc__
        # a module's INLINE (kernels that take a function argument) must be inlined even if
        # it were a fan-out: numba would embed the function's address and stop caching
        keep_call = name in NOT_INLINED and name not in getattr(module, "INLINE", ())
        inline = "never" if keep_call else "always"
        compiled = njit(cache=True, inline=inline)(copy)
        ns[name] = compiled
        _COMPILED[fn] = compiled
    return ns
