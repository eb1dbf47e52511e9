"""Work limits and derived-quantity checks a run must pass before anything is simulated or
written (see docs/errors.md).

* A run of ``duration / dt`` steps is refused above :data:`MAX_STEPS` steps.
* A trace whose size *bound* :func:`trace_bytes_bound` exceeds :data:`MAX_TRACE_BYTES` is
  refused. The bound is ``TRACE_FIXED_BYTES + (steps + 1) · channels · TRACE_BYTES_PER_VALUE``:
  measured Rerun 0.41 files of every scenario hold 0.55–1.1 MB of static content (geometry,
  blueprint, metadata, embedded figures) and 10.6–17.3 bytes per recorded value (the float
  plus its share of the two timelines and of the chunk framing), so the bound holds with
  margin. Both limits are overridable (``--max-steps``, ``--max-trace-mb``).
* A requested duration that is not a whole number of steps is rounded to the nearest whole
  number of steps (at least one); :func:`duration_note` says so in one line.
* Derived quantities: a control delay longer than the run (its buffer is ``delay ×
  actuators`` numbers; a delay beyond the run's steps never delivers a command) and a mass
  matrix whose inertias differ by more than :data:`MAX_INERTIA_RATIO` (MuJoCo factorises it
  in float64: a ratio near 1/eps loses the small inertia entirely, and the run "succeeds"
  with a joint that never moves).
"""

from __future__ import annotations

import math
import numbers
from typing import Any

from flexbed.errors import InvalidParameterError, ModelCompileError, WorkLimitError

__all__ = [
    "MAX_INERTIA_RATIO",
    "MAX_STEPS",
    "MAX_TRACE_BYTES",
    "TRACE_BYTES_PER_VALUE",
    "TRACE_FIXED_BYTES",
    "check_derived",
    "check_inertia",
    "check_seed",
    "check_work",
    "duration_note",
    "trace_bytes_bound",
]

#: 2000 s at the default 10 kHz physics rate.
MAX_STEPS = 20_000_000
#: 2 GiB of trace.
MAX_TRACE_BYTES = 2 * 2**30
#: Upper bound of a trace's static content (measured at most 1.1 MB, see module doc).
TRACE_FIXED_BYTES = 2 * 2**20
#: Upper bound of the file bytes per recorded value (measured 10.6–17.3, see module doc).
TRACE_BYTES_PER_VALUE = 24
#: Largest ratio of the mass matrix's eigenvalues a run accepts: float64 keeps 1e-4 of the
#: smallest inertia's relative precision at 1e12 (eps = 2.2e-16).
MAX_INERTIA_RATIO = 1e12


def trace_bytes_bound(steps: int, channels: int) -> int:
    """An upper bound of the ``.rrd`` size of ``steps`` steps of ``channels`` channels."""
    return TRACE_FIXED_BYTES + (steps + 1) * channels * TRACE_BYTES_PER_VALUE


def check_seed(seed: Any) -> int:
    """``seed`` as a numpy seed: an integer >= 0 (:class:`InvalidParameterError` otherwise)."""
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral):
        raise InvalidParameterError(
            f"need an integer seed >= 0 (a numpy seed), got {seed!r} of type {type(seed).__name__}"
        )
    if seed < 0:
        raise InvalidParameterError(f"need --seed >= 0 (a numpy seed), got {seed}")
    return int(seed)


def check_work(
    duration: float,
    dt: float,
    channels: int | None = None,
    *,
    max_steps: int | None = MAX_STEPS,
    max_trace_bytes: float | None = MAX_TRACE_BYTES,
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
        size = trace_bytes_bound(n, channels)
        if size > max_trace_bytes:
            raise WorkLimitError(
                f"the trace could reach {size / 2**20:.6g} MiB ({n} steps × {channels} "
                f"channels, bound of flexbed.limits.trace_bytes_bound), more than the limit of "
                f"{max_trace_bytes / 2**20:.6g} MiB: shorten --duration, raise dt, or pass "
                "--max-trace-mb N"
            )
    return n


def duration_note(duration: float | None, steps: int, dt: float) -> str | None:
    """One line if ``duration`` is not ``steps`` whole steps of ``dt`` (None if it is)."""
    if duration is None:
        return None
    simulated = steps * dt
    if abs(simulated - duration) <= 1e-9 * max(abs(duration), dt):
        return None
    return (
        f"note: --duration {duration:g} s is not a whole number of dt = {dt:g} s steps; "
        f"simulated {steps} step{'s' if steps != 1 else ''} = {simulated:.6g} s"
    )


def check_derived(params: Any) -> None:
    """Quantities derived from several parameters that make a run meaningless or unbounded in
    memory, refused before anything is built (:class:`InvalidParameterError`)."""
    delay = getattr(params, "delay", None)
    if isinstance(delay, numbers.Integral) and delay > 0:
        steps = max(1, round(float(params.duration) / float(params.dt)))
        if delay > steps:
            raise InvalidParameterError(
                f"need delay <= the run's {steps} steps (a delay of {delay} control periods "
                "never delivers a command within the run, and its buffer would hold "
                f"{delay:.3g} commands): lower delay or lengthen --duration"
            )


def check_inertia(model: Any, scenario: str, given: str) -> None:
    """Refuse (:class:`ModelCompileError`) a model whose mass matrix at the initial state is
    not finite or whose inertias MuJoCo cannot resolve (ratio above MAX_INERTIA_RATIO)."""
    import mujoco
    import numpy as np

    if model.nv == 0:
        return
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)  # MuJoCo 4: (m, d, dst)
    if not np.all(np.isfinite(full)):
        raise ModelCompileError(
            f"{scenario} with {given}: the mass matrix is not finite (an inertia or mass "
            "overflows float64); choose values of a physical magnitude (see flexbed params)"
        )
    with np.errstate(all="ignore"):
        eig = np.linalg.eigvalsh(full)
    low, high = float(eig.min()), float(eig.max())
    if not (low > 0 and high / low <= MAX_INERTIA_RATIO):
        ratio = math.inf if low <= 0 else high / low
        raise ModelCompileError(
            f"{scenario} with {given}: the inertias differ by a factor {ratio:.3g} (mass "
            f"matrix eigenvalues {low:.3g} … {high:.3g} kg·m²), more than the "
            f"{MAX_INERTIA_RATIO:.0e} MuJoCo resolves in float64: the small one would not "
            "move; choose inertias of comparable magnitude"
        )
