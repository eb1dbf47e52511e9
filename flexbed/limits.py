"""Work limits a run must respect, checked before anything is simulated or written.

A run of ``duration / dt`` steps is refused above :data:`MAX_STEPS` steps, and a trace whose
estimated size ``(steps + 1) · channels · 8`` bytes (a Rerun file of float64 columns is about
its raw size) exceeds :data:`MAX_TRACE_BYTES`. Both are overridable (``--max-steps``,
``--max-trace-mb``).
"""

from __future__ import annotations

import math

from flexbed.errors import WorkLimitError

__all__ = ["MAX_STEPS", "MAX_TRACE_BYTES", "check_work"]

#: 2000 s at the default 10 kHz physics rate.
MAX_STEPS = 20_000_000
#: 2 GiB of trace.
MAX_TRACE_BYTES = 2 * 2**30


def check_work(
    duration: float,
    dt: float,
    channels: int | None = None,
    *,
    max_steps: int | None = MAX_STEPS,
    max_trace_bytes: int | None = MAX_TRACE_BYTES,
) -> int:
    """The run's step count ``max(1, round(duration / dt))``, or :class:`WorkLimitError`."""
    steps = duration / dt if dt > 0 else math.inf
    limit = math.inf if max_steps is None else max_steps
    if not (math.isfinite(steps) and steps <= limit):
        raise WorkLimitError(
            f"the run would take {steps:.3g} steps (duration {duration:g} s / dt {dt:g} s), "
            f"more than the limit of {limit:.6g}: shorten --duration, raise dt, or pass "
            "--max-steps N"
        )
    n = max(1, round(steps))
    if channels is not None and max_trace_bytes is not None:
        size = (n + 1) * channels * 8
        if size > max_trace_bytes:
            raise WorkLimitError(
                f"the trace would be about {size / 2**20:.6g} MiB ({n} steps × {channels} "
                f"channels), more than the limit of {max_trace_bytes / 2**20:.6g} MiB: shorten "
                "--duration, raise dt, or pass --max-trace-mb N"
            )
    return n
