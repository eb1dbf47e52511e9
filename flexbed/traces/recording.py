"""In-memory record of a run: named channel groups sampled on the physics step grid.

A group is an entity path (``plant/sensors``, ``controller/command``, …) with channel names and
a ``(n_steps, n_channels)`` float64 array. Rows are written into preallocated chunks; each full
chunk is handed to the optional ``sink`` (the Rerun writer) as soon as it is complete, so a run
that stops part-way has already streamed everything before the failing chunk.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = ["Chunk", "Loop2D", "Recorder", "Trajectory"]


@dataclass(frozen=True)
class Loop2D:
    """A loop or phase portrait: channel ``y`` against channel ``x``, each ``(group, name)``,
    drawn from row ``start`` (1 for a state whose row 0 precedes the first command, e.g. an
    actuator's virgin memory at (0, 0) before the first command moves it)."""

    name: str
    x: tuple[str, str]
    y: tuple[str, str]
    start: int = 0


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


Derivation = tuple[tuple[str, ...], Callable[[Mapping[str, np.ndarray]], np.ndarray]]


@dataclass
class Recorder:
    """Row-by-row recorder with chunked hand-off to ``sink``.

    ``derived`` maps a group name to ``(names, fn)``: at each flush ``fn(chunk values)`` gives
    that group's ``(rows, len(names))`` values, computed once per chunk instead of per step
    (e.g. the hysteresis segment from the recorded memory).

    With ``spill_dir`` set, completed chunks are appended to one raw float64 file per group
    there instead of being kept in memory, and :meth:`trajectory` memory-maps those files: a
    long run's resident memory stays bounded by the chunk size.
    """

    groups: dict[str, tuple[str, ...]]
    chunk_size: int = 10_000
    sink: Callable[[Chunk], None] | None = None
    derived: dict[str, Derivation] = field(default_factory=dict)
    spill_dir: Path | None = None
    _spilled: int = field(init=False, default=0)
    _time: np.ndarray = field(init=False, repr=False)
    _step: np.ndarray = field(init=False, repr=False)
    _buf: dict[str, np.ndarray] = field(init=False, repr=False)
    _fill: int = field(init=False, default=0)
    _done: list[Chunk] = field(init=False, default_factory=list)
    _last_step: int | None = field(init=False, default=None)

    def __post_init__(self) -> None:
        self.groups = {g: tuple(n) for g, n in self.groups.items()}
        self._new_buffers()

    @property
    def all_groups(self) -> dict[str, tuple[str, ...]]:
        """Recorded and derived groups with their channel names."""
        return {**self.groups, **{g: names for g, (names, _) in self.derived.items()}}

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
        """Commit the row filled at :meth:`row`. A row of the step committed just before is
        not recorded again (a run continuing a previous one starts on its last row)."""
        if step == self._last_step:
            return
        self._last_step = step
        i = self._fill
        self._time[i] = time
        self._step[i] = step
        self._fill = i + 1
        if self._fill == self.chunk_size:
            self.flush()

    def extend(self, time: np.ndarray, step: np.ndarray, values: Mapping[str, np.ndarray]) -> None:
        """Append a block of rows (``values[g]`` of shape ``(rows, channels)``) at once; a
        first row of the step committed just before is dropped, as in :meth:`commit_row`."""
        n, done = len(time), 0
        if n and self._last_step is not None and int(step[0]) == self._last_step:
            done = 1
        if n:
            self._last_step = int(step[-1])
        while done < n:
            i = self._fill
            take = min(n - done, self.chunk_size - i)
            self._time[i : i + take] = time[done : done + take]
            self._step[i : i + take] = step[done : done + take]
            for g, v in values.items():
                self._buf[g][i : i + take] = v[done : done + take]
            self._fill = i + take
            done += take
            if self._fill == self.chunk_size:
                self.flush()

    def flush(self) -> None:
        """Hand the filled part of the current chunk to the sink and start a new chunk."""
        n = self._fill
        if n == 0:
            return
        values = {g: b[:n].copy() for g, b in self._buf.items()}
        for g, (names, fn) in self.derived.items():
            values[g] = np.asarray(fn(values), dtype=float).reshape(n, len(names))
        chunk = Chunk(self._time[:n].copy(), self._step[:n].copy(), values)
        # Reset first: if the sink raises (e.g. Ctrl-C inside Rerun), a later flush must not
        # record or send these rows again.
        self._new_buffers()
        if self.spill_dir is None:
            self._done.append(chunk)
        else:
            self._spill(chunk)
        if self.sink is not None:
            self.sink(chunk)

    def _spill_files(self) -> dict[str, Path]:
        assert self.spill_dir is not None
        keys = ["time", "step", *self.all_groups]
        return {k: self.spill_dir / (k.replace("/", "__") + ".bin") for k in keys}

    def _spill(self, chunk: Chunk) -> None:
        self.spill_dir.mkdir(parents=True, exist_ok=True)
        files = self._spill_files()
        arrays = {"time": chunk.time, "step": chunk.step, **chunk.values}
        for key, path in files.items():
            with path.open("ab") as fh:
                fh.write(np.ascontiguousarray(arrays[key]).tobytes())
        self._spilled += len(chunk.time)

    def trajectory(self) -> Trajectory:
        """Everything recorded so far (flushes the current chunk)."""
        self.flush()
        groups = self.all_groups
        if self.spill_dir is not None and self._spilled:
            n, files = self._spilled, self._spill_files()

            def mapped(key: str, dtype, width: int | None) -> np.ndarray:
                shape = (n,) if width is None else (n, width)
                return np.memmap(files[key], dtype=dtype, mode="r", shape=shape)

            return Trajectory(
                mapped("time", np.float64, None),
                mapped("step", np.int64, None),
                groups,
                {g: mapped(g, np.float64, len(names)) for g, names in groups.items()},
            )
        if not self._done:
            empty = {g: np.empty((0, len(n))) for g, n in groups.items()}
            return Trajectory(np.empty(0), np.empty(0, dtype=np.int64), groups, empty)
        return Trajectory(
            np.concatenate([c.time for c in self._done]),
            np.concatenate([c.step for c in self._done]),
            groups,
            {g: np.concatenate([c.values[g] for c in self._done]) for g in groups},
        )
