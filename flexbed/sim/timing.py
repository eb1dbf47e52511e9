"""The three clocks of a run: the physics step dt, the control period and the record period.

A scenario's parameters store the two slower clocks as whole step counts of dt
(:class:`LoopTiming`): the controller samples and holds every ``control_every`` steps
(control period T = control_every · dt) and the loop keeps every ``record_every``-th row
(record period T_r = record_every · dt: 1, every step, or a whole multiple of T) plus the final
row. A user may
give either clock as a period instead (``--set control_period=1e-4``, ``record_period=1e-3``):
:func:`periods_to_steps` is the one place that turns a period into a step count, refusing a
period that is not a whole multiple of dt (relative tolerance :data:`MULTIPLE_RTOL`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from flexbed.errors import InvalidParameterError, OverrideError

__all__ = [
    "MULTIPLE_RTOL",
    "PERIOD_KEYS",
    "LoopTiming",
    "check_timing",
    "periods_to_steps",
    "steps_of",
    "timing_info",
]

#: How close period/dt must be to a whole number (relative): a period typed in decimal,
#: e.g. 1e-4 over dt = 1e-6, is 99.99999999999999 steps in binary floating point.
MULTIPLE_RTOL = 1e-9

#: The period spelling of each step-count field: ``{period key: step-count field}``.
PERIOD_KEYS = {"control_period": "control_every", "record_period": "record_every"}


@dataclass(frozen=True)
class LoopTiming:
    """control_every: the control period in physics steps (T = control_every·dt);
    record_every: the record period in physics steps, 1 (every step) or a whole multiple of
    control_every. Also settable as periods in seconds: control_period, record_period."""

    control_every: int = 1
    record_every: int = 1


def steps_of(period: float, dt: float, key: str) -> int:
    """``period / dt`` as a whole number ≥ 1, or :class:`OverrideError` naming both values."""
    ratio = period / dt if dt > 0 else math.nan
    n = round(ratio) if math.isfinite(ratio) else 0
    if n < 1 or abs(ratio - n) > MULTIPLE_RTOL * max(ratio, 1.0):
        lo = math.floor(ratio) if math.isfinite(ratio) else 0
        near = f"e.g. {key}={lo * dt:g} or {(lo + 1) * dt:g}" if lo >= 1 else f"≥ dt={dt:g} s"
        raise OverrideError(
            f"{key}={period:g} s is not a whole multiple of dt={dt:g} s (ratio {ratio:.6g}); "
            f"choose a whole multiple ({near}) or change dt"
        )
    return n


def check_timing(control_every: int, record_every: int) -> None:
    """Raise :class:`InvalidParameterError` unless both are ≥ 1 and record_every is 1 (every
    step, the default) or a whole multiple of control_every."""
    for key, value in (("control_every", control_every), ("record_every", record_every)):
        if not (isinstance(value, int) and value >= 1):
            raise InvalidParameterError(f"need {key} >= 1 (physics steps), got {key}={value}")
    if record_every > 1 and record_every % control_every:
        raise InvalidParameterError(
            f"record_every={record_every} is not a whole multiple of control_every="
            f"{control_every}: the record period must be a whole number of control periods; "
            f"e.g. record_every={control_every * max(1, record_every // control_every)}"
        )


def periods_to_steps(
    params: Any, periods: Mapping[str, float], changes: Mapping[str, Any]
) -> dict[str, int]:
    """The step-count fields for the given ``periods`` (keys of :data:`PERIOD_KEYS`), with
    ``dt`` taken from ``changes`` if it is set there, else from ``params``.

    A step count set in ``changes`` as well must agree with its period; the record period
    must be a whole number of control periods (both refused with one line)."""
    if not periods:
        return {}
    if not hasattr(params, "dt") or not hasattr(params, "control_every"):
        key = next(iter(periods))
        raise OverrideError(f"{key} needs a scenario with dt and control_every; this one has none")
    dt = float(changes.get("dt", params.dt))
    out: dict[str, int] = {}
    for key, period in periods.items():
        field = PERIOD_KEYS[key]
        n = steps_of(period, dt, key)
        if field in changes and changes[field] != n:
            raise OverrideError(
                f"{key}={period:g} s is {n} steps of dt={dt:g} s but {field}={changes[field]} "
                f"is also given; set only one of them"
            )
        out[field] = n
    every = out.get("control_every", changes.get("control_every", params.control_every))
    record = out.get("record_every")
    if record is not None and record > 1 and record % every:
        raise OverrideError(
            f"record_period={periods['record_period']:g} s is not a whole multiple of the "
            f"control period {every * dt:g} s ({every} steps of dt={dt:g} s); choose e.g. "
            f"record_period={every * max(1, round(record / every)) * dt:g}"
        )
    return out


def timing_info(params: Any, dt: float) -> dict[str, float | int]:
    """The run's clocks for ``run.json`` and the trace metadata: dt, both periods in seconds
    and in steps."""
    every = int(getattr(params, "control_every", 1))
    record = int(getattr(params, "record_every", 1))
    return {
        "control_every": every,
        "control_period": every * dt,
        "record_every": record,
        "record_period": record * dt,
    }
