"""What writing a trace costs: a fixed part per file and a part per recorded step.

A file's fixed cost (opening it, the static metadata, geometry and series styles, the
blueprint it gets when it is closed) does not grow with the run; the per-step cost (the
columns of every entity, their encoding and compression) does. Dividing the whole by the
number of steps mixes the two, so :func:`trace_write_cost` measures both: the write of a
recorded run, and the write of the same run sent ``REPEAT`` times over (later copies shifted
in time and step), whose difference is the cost of the extra steps alone.
"""

from __future__ import annotations

import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from flexbed.traces.recording import Chunk

__all__ = ["TraceCost", "trace_write_cost"]


#: The long file holds the recorded run this many times over.
REPEAT = 4


@dataclass(frozen=True)
class TraceCost:
    """``total_s`` for a run of ``steps`` steps (``steps + 1`` rows); ``per_step_s`` from
    the same run written ``REPEAT`` times over."""

    steps: int
    total_s: float
    per_step_s: float

    @property
    def fixed_s(self) -> float:
        """The part of ``total_s`` that does not grow with the run (at least 0)."""
        return max(self.total_s - self.per_step_s * (self.steps + 1), 0.0)

    @property
    def mean_s(self) -> float:
        """The whole divided by the rows written (fixed part included)."""
        return self.total_s / (self.steps + 1)


def _write(path: Path, chunks: list[Chunk], groups, metadata, model, loops) -> float:
    from flexbed.traces.writer import TraceWriter

    t0 = time.perf_counter()
    writer = TraceWriter(path, groups, metadata, model=model, loops=loops)
    for c in chunks:
        writer.send(c)
    writer.close()
    return time.perf_counter() - t0


def _repeated(chunks: list[Chunk], times: int) -> list[Chunk]:
    """``chunks`` and ``times - 1`` copies, each after the previous one in time and step."""
    rows = sum(len(c.time) for c in chunks)
    span = float(chunks[-1].time[-1] - chunks[0].time[0])
    dt = span / max(rows - 1, 1)
    return [
        Chunk(c.time + k * (span + dt), c.step + k * rows, c.values)
        for k in range(times)
        for c in chunks
    ]


def trace_write_cost(
    chunks: list[Chunk], groups: dict[str, tuple[str, ...]], metadata: dict[str, Any],
    model=None, loops=(),
) -> TraceCost:  # fmt: skip
    """Time writing ``chunks`` (a recorded run) into an ``.rrd`` file, and writing them
    :data:`REPEAT` times over into another (the same layout and number of views)."""
    rows = sum(len(c.time) for c in chunks)
    with tempfile.TemporaryDirectory() as tmp:
        total = _write(Path(tmp) / "run.rrd", chunks, groups, metadata, model, loops)
        longer = _write(Path(tmp) / "long.rrd", _repeated(chunks, REPEAT), groups, metadata,
                        model, loops)  # fmt: skip
    return TraceCost(rows - 1, total, max(longer - total, 0.0) / ((REPEAT - 1) * rows))
