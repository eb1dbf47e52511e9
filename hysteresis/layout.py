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

__all__ = ["block", "choices", "flat_names", "offset", "offsets", "pack", "record"]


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


def offsets(layout: tuple[str, ...], *names: str, start: int = 0) -> tuple[int, ...]:
    """The positions in ``p`` of the entries ``names`` of ``layout`` (a kernel's
    ``*_LAYOUT``), the layout starting at ``p[start]``.

    The kernels read every parameter through a module-level int computed by this function, so
    a field moved in a class and its layout together moves what the kernel reads with it.
    Only the entries before a layout's first tuple (whose length is known at run time) have a
    fixed position; a later name is refused (``ValueError``).
    """
    out = []
    for name in names:
        if name not in layout:
            raise ValueError(f"{name!r} is not an entry of the layout {layout}")
        i = layout.index(name)
        tuples = [n for n in layout[:i] if n.endswith("[]")]
        if tuples:
            raise ValueError(f"{name!r} follows the tuple {tuples[0]!r}: no fixed position")
        out.append(start + i)
    return tuple(out)


def offset(layout: tuple[str, ...], name: str, start: int = 0) -> int:
    """:func:`offsets` of one entry."""
    return offsets(layout, name, start=start)[0]


def block(layout: tuple[str, ...], prefix: str, inner: tuple[str, ...]) -> int:
    """The position in ``p`` of the nested layout ``inner`` that ``layout`` holds under
    ``prefix`` (``observer.J, observer.L, …``): its entries must be there, whole and in order."""
    names = tuple(f"{prefix}.{n}" for n in inner)
    at = offset(layout, names[0])
    if layout[at : at + len(names)] != names:
        raise ValueError(f"the layout {layout} does not hold {names} in one block")
    return at


def record(layout: tuple[str, ...], **values: float) -> list[float]:
    """The entries of a flat record laid out as ``layout`` says, from its values by name."""
    if set(values) != set(layout):
        raise ValueError(f"a {layout} record needs exactly those values, got {sorted(values)}")
    return [float(values[n]) for n in layout]
