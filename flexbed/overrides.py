"""Typed ``key=value`` overrides of a frozen parameter dataclass.

Each value is parsed by the field's annotated type (float, int, bool, str, ``Literal``
choices); an unknown key or an unparsable value raises :class:`OverrideError` naming the valid
keys or values, and the dataclass's own validation then runs on the result. ``control_period``
and ``record_period`` [s] set the step counts ``control_every`` and ``record_every``
(:mod:`flexbed.sim.timing`, after ``dt`` is applied).
"""

from __future__ import annotations

import dataclasses
import functools
import keyword
import math
import typing
from collections.abc import Iterable, Mapping
from typing import Any, Literal, TypeVar

from flexbed.errors import OverrideError
from flexbed.sim.timing import PERIOD_KEYS, periods_to_steps

__all__ = ["apply_overrides", "parse_assignments"]

T = TypeVar("T")
_TRUE = {"true", "1", "yes", "on"}
_FALSE = {"false", "0", "no", "off"}


def parse_assignments(items: Iterable[str]) -> dict[str, str]:
    """``["a=1", "b=x"]`` → ``{"a": "1", "b": "x"}``; a malformed item raises OverrideError."""
    out: dict[str, str] = {}
    for item in items:
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise OverrideError(f"malformed override '{item}': write key=value, e.g. --set H=0.5")
        out[key] = value.strip()
    return out


def _parse(name: str, text: str, kind: Any) -> Any:
    origin = typing.get_origin(kind)
    if origin is Literal:
        choices = typing.get_args(kind)
        for choice in choices:
            if text == str(choice).lower() or text == str(choice):
                return choice
        raise OverrideError(
            f"bad value {name}={text!r}; choose one of {', '.join(map(str, choices))}"
        )
    if kind is bool:
        low = text.lower()
        if low in _TRUE:
            return True
        if low in _FALSE:
            return False
        raise OverrideError(f"bad value {name}={text!r}; expected true or false")
    if kind is int:
        try:
            return int(text)
        except ValueError:
            raise OverrideError(f"bad value {name}={text!r}; expected an integer") from None
    if kind is float:
        try:
            value = float(text)
        except ValueError:
            raise OverrideError(f"bad value {name}={text!r}; expected a number") from None
        if not math.isfinite(value):
            raise OverrideError(f"bad value {name}={text!r}; expected a finite number")
        return value
    if kind is str:
        return text
    raise OverrideError(f"parameter {name} cannot be set from the command line")


def field_types(params_type: type) -> dict[str, Any]:
    """``{field: annotation}`` of a parameter dataclass's init fields (a fresh dict)."""
    return dict(_field_types(params_type))


@functools.cache
def _field_types(params_type: type) -> dict[str, Any]:  # resolving hints: 1 ms a call
    hints = typing.get_type_hints(params_type)
    return {f.name: hints[f.name] for f in dataclasses.fields(params_type) if f.init}


def apply_overrides(params: T, overrides: Mapping[str, str]) -> T:
    """A copy of ``params`` with ``overrides`` parsed and applied (validation included)."""
    types = field_types(type(params))
    changes = {}
    periods: dict[str, float] = {}
    for key, text in overrides.items():
        if key in PERIOD_KEYS and key not in types:  # a clock given in seconds (timing.py)
            periods[key] = _parse(key, text, float)
            continue
        if key not in types and keyword.iskeyword(key) and f"{key}_" in types:
            key = f"{key}_"  # a Python keyword (e.g. lambda) is spelled lambda_ in the dataclass
        if key not in types:
            raise OverrideError(
                f"unknown parameter '{key}'; valid keys: {', '.join(sorted(valid_keys(types)))}"
            )
        changes[key] = _parse(key, text, types[key])
    changes.update(periods_to_steps(params, periods, changes))
    return dataclasses.replace(params, **changes)


def valid_keys(types: Mapping[str, Any]) -> list[str]:
    """The override keys of a parameter type: its fields and the period spellings of its step
    counts (:data:`~flexbed.sim.timing.PERIOD_KEYS`)."""
    return [*types, *(p for p, f in PERIOD_KEYS.items() if f in types and p not in types)]
