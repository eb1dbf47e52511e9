"""The zoo's parameter vectors, built by name from the layouts their kernels read.

Each zoo kernel declares the entries it reads (``TORSION_PD_LAYOUT``, … in
:mod:`controllers.zoo_kernels`) and reads them through offsets derived from those tuples
(:func:`hysteresis.layout.offsets`, :func:`~hysteresis.layout.block`). The classes build their
vectors from the same tuples with :func:`values`, so a layout is the one definition of where
each field lives: a field moved or inserted consistently in a class and its layout moves
what the kernel reads with it (``tests/test_zoo_layout.py``).

An entry name is a path into the instance: ``kp`` (a number, or the index of a ``Literal``
string among its choices), ``inverse.k`` (a field of a nested dataclass), ``K[2]`` (an element
of a fixed-length tuple). A trailing observer (or inner controller) block is appended after
the layout by the class; it is not part of the layout.
"""

from __future__ import annotations

import dataclasses
import re

from hysteresis.layout import choices

__all__ = ["check_fields", "values"]

_ITEM = re.compile(r"^(\w+)\[(\d+)\]$")


def _value(obj: object, path: str) -> float:
    head, _, rest = path.partition(".")
    item = _ITEM.match(head)
    if item:
        return float(getattr(obj, item.group(1))[int(item.group(2))])
    value = getattr(obj, head)
    if rest:
        return _value(value, rest)
    if isinstance(value, str):
        opts = choices(type(obj), head)
        if opts is None:
            raise TypeError(f"{type(obj).__name__}.{head}: a string field needs a Literal type")
        return float(opts.index(value))
    return float(value)


def values(obj: object, layout: tuple[str, ...]) -> list[float]:
    """The entries of ``layout`` read from ``obj`` by name (module doc)."""
    return [_value(obj, name) for name in layout]


def _root(name: str) -> str:
    head = name.partition(".")[0]
    item = _ITEM.match(head)
    return item.group(1) if item else head


def check_fields(cls: type, layout: tuple[str, ...], blocks: tuple[str, ...] = ()) -> None:
    """``ValueError`` unless the numeric fields of ``cls`` (those not typed ``str`` and not
    in ``blocks``, the fields packed as trailing blocks) are exactly the roots of ``layout``,
    in order: a field added to the class without its layout fails instead of being ignored."""
    hints = {f.name: f.type for f in dataclasses.fields(cls)}
    have = tuple(n for n, t in hints.items() if t not in (str, "str") and n not in blocks)
    want = tuple(dict.fromkeys(_root(n) for n in layout))
    if have != want:
        raise ValueError(
            f"{cls.__name__}'s fields {have} are not its kernel's layout {want}; teach the "
            "kernel the new field (controllers/zoo_kernels.py)"
        )
