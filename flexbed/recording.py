"""In-memory record of a run: named channel groups sampled on the physics step grid.

A group is an entity path (``plant/sensors``, ``controller/command``, …) with channel names and
a ``(n_steps, n_channels)`` float64 array. Rows are written into preallocated chunks; each full
chunk is handed to the optional ``sink`` (the Rerun writer) as soon as it is complete, so a run
that stops part-way has already streamed everything before the failing chunk.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

__all__ = ["Chunk", "Recorder", "Trajectory"]


@dataclass(frozen=True)
class Chunk:
    """Consecutive samples: ``time`` [s], ``step`` index, and each group's values."""

    time: np.ndarray
    step: np.ndarray
    values: Mapping[str, np.ndarray]


@dataclass
class Trajectory:
    """The whole recorded run (concatenated chunks) with channel lookup by name."""

    time: np.ndarray
    step: np.ndarray
    groups: dict[str, tuple[str, ...]]
    values: dict[str, np.ndarray]

    def channel(self, group: str, name: str) -> np.ndarray:
        names = self.groups[group]
        if name not in names:
            raise KeyError(f"no channel '{name}' in {group}; channels: {', '.join(names)}")
        return self.values[group][:, names.index(name)]

    def __len__(self) -> int:
        return len(self.time)


@dataclass
class Recorder:
    """Row-by-row recorder with chunked hand-off to ``sink``."""

    groups: dict[str, tuple[str, ...]]
    chunk_size: int = 10_000
    sink: Callable[[Chunk], None] | None = None
    _time: np.ndarray = field(init=False, repr=False)
    _step: np.ndarray = field(init=False, repr=False)
    _buf: dict[str, np.ndarray] = field(init=False, repr=False)
    _fill: int = field(init=False, default=0)
    _done: list[Chunk] = field(init=False, default_factory=list)

    def __post_init__(self) -> None:
        self.groups = {g: tuple(n) for g, n in self.groups.items()}
        self._new_buffers()

    def _new_buffers(self) -> None:
        n = self.chunk_size
        self._time = np.empty(n)
        self._step = np.empty(n, dtype=np.int64)
        self._buf = {g: np.empty((n, len(names))) for g, names in self.groups.items()}
        self._fill = 0

    def row(self) -> int:
        """Index of the next row in the current buffers (call :meth:`commit_row` after filling)."""
        return self._fill

    def buffer(self, group: str) -> np.ndarray:
        return self._buf[group]

    def commit_row(self, time: float, step: int) -> None:
        i = self._fill
        self._time[i] = time
        self._step[i] = step
        self._fill = i + 1
        if self._fill == self.chunk_size:
            self.flush()

    def write(self, time: float, step: int, values: Mapping[str, Sequence[float]]) -> None:
        """Write one row given as a mapping group → values (convenience path)."""
        i = self._fill
        for g, v in values.items():
            self._buf[g][i] = v
        self.commit_row(time, step)

    def flush(self) -> None:
        """Hand the filled part of the current chunk to the sink and start a new chunk."""
        n = self._fill
        if n == 0:
            return
        chunk = Chunk(
            self._time[:n].copy(),
            self._step[:n].copy(),
            {g: b[:n].copy() for g, b in self._buf.items()},
        )
        self._done.append(chunk)
        if self.sink is not None:
            self.sink(chunk)
        self._new_buffers()

    def trajectory(self) -> Trajectory:
        """Everything recorded so far (flushes the current chunk)."""
        self.flush()
        if not self._done:
            empty = {g: np.empty((0, len(n))) for g, n in self.groups.items()}
            return Trajectory(np.empty(0), np.empty(0, dtype=np.int64), dict(self.groups), empty)
        return Trajectory(
            np.concatenate([c.time for c in self._done]),
            np.concatenate([c.step for c in self._done]),
            dict(self.groups),
            {g: np.concatenate([c.values[g] for c in self._done]) for g in self.groups},
        )
