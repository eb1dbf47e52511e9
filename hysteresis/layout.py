"""Parameter vectors for the kernels, derived from the parameter dataclasses' fields.

A kernel (:mod:`hysteresis.kernels`, :mod:`controllers.kernels`) reads its parameters from a flat
vector ``p``. :func:`pack` builds it from a dataclass instance by walking ``dataclasses.fields``
in declaration order:

* a number (or bool) is one entry;
* a tuple of numbers is its length, then its values;
* a nested dataclass contributes its own fields, in place;
* a string whose annotation is a ``Literal`` is the index of its value among the choices;
* any other string (a sensor or actuator name: wiring, not maths) is skipped.

:func:`flat_names` lists the entries' names in the same order (``observer.J``, ``radii[]``).
Each kernel module declares the names its kernels read, in order (``*_LAYOUT``);
``tests/test_kernels.py`` checks that every supported class's fields are exactly those, so a
field added to a class without teaching its kernel fails a test instead of being ignored.
"""

from __future__ import annotations

import dataclasses
import typing
from collections.abc import Mapping
from functools import cache
from typing import Any

__all__ = ["choices", "flat_names", "pack"]


@cache
def _hints(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def choices(cls: type, name: str) -> tuple[str, ...] | None:
    """The ``Literal`` choices of field ``name`` of ``cls`` (None if it is not a Literal)."""
    hint = _hints(cls).get(name)
    if typing.get_origin(hint) is typing.Literal:
        return tuple(typing.get_args(hint))
    return None


def _skipped(cls: type, f: dataclasses.Field) -> bool:
    hint = _hints(cls).get(f.name)
    return hint is str


def flat_names(cls: type, prefix: str = "", skip: tuple[str, ...] = ()) -> tuple[str, ...]:
    """Entry names of :func:`pack` for instances of ``cls`` (tuples as ``name[]``)."""
    out: list[str] = []
    for f in dataclasses.fields(cls):
        if _skipped(cls, f) or f.name in skip:
            continue
        hint = _hints(cls).get(f.name)
        if isinstance(hint, type) and dataclasses.is_dataclass(hint):
            out += flat_names(hint, f"{prefix}{f.name}.")
        elif typing.get_origin(hint) is tuple:
            out.append(f"{prefix}{f.name}[]")
        else:
            out.append(f"{prefix}{f.name}")
    return tuple(out)


def pack(
    obj: Any, override: Mapping[str, float] | None = None, skip: tuple[str, ...] = ()
) -> tuple[float, ...]:
    """The flat parameter vector of dataclass instance ``obj`` (see module doc).

    ``override`` replaces a top-level field's value (e.g. a defaulted slope by its effective
    value); ``skip`` leaves out fields that reach the kernel another way.
    """
    out: list[float] = []
    cls = type(obj)
    for f in dataclasses.fields(obj):
        if _skipped(cls, f) or f.name in skip:
            continue
        value = getattr(obj, f.name) if override is None else override.get(f.name, None)
        if value is None:
            value = getattr(obj, f.name)
        if dataclasses.is_dataclass(value):
            out += pack(value)
        elif isinstance(value, tuple):
            out.append(float(len(value)))
            out += [float(v) for v in value]
        elif isinstance(value, str):
            opts = choices(cls, f.name)
            if opts is None:
                raise TypeError(f"{cls.__name__}.{f.name}: a string field needs a Literal type")
            out.append(float(opts.index(value)))
        else:
            out.append(float(value))
    return tuple(out)
