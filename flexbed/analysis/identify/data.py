"""Measured input/output series for identification, from a flexbed trace or a lab file.

Channels are named as in ``docs/trace-format.md``: in a ``.rrd`` trace ``entity/channel``
(``plant/sensors/torsion``, ``plant/joint_torque/torsion``, ``controller/command/actuator``); in a
CSV (header row) or NPZ file, by column/array name. Time comes from ``plant/time`` in a trace and
from a column ``t`` or ``time`` in a file (sample index otherwise).

**Row alignment.** A trace's row k holds the plant at ``t_k`` and the command computed there,
which is applied over the following step, so a plant channel first responds to command row k at
row k + 1. :func:`align` pairs output row k with input row ``k − delay`` (the first ``delay``
inputs are the rest value before the record, ``initial_input``); the default delay is 1 when the
input is a ``controller/command`` channel and the output a plant channel, else 0.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from flexbed.errors import FlexbedError
from flexbed.traces.channels import COMMAND_GROUP

__all__ = [
    "IdentifyInputError",
    "Series",
    "align",
    "default_delay",
    "load_table",
    "pick",
    "turning_points",
]

COMMAND_ENTITY = COMMAND_GROUP
TIME_NAMES = ("t", "time")


class IdentifyInputError(FlexbedError):
    """Data that cannot be identified from: unknown channel, too few samples, unidentifiable."""


@dataclass(frozen=True)
class Series:
    """Aligned samples: time ``t`` [s], input ``u``, output ``y``, optional input rate ``udot``."""

    t: np.ndarray
    u: np.ndarray
    y: np.ndarray
    udot: np.ndarray | None
    input: str
    output: str
    velocity: str | None
    delay: int

    def __len__(self) -> int:
        return len(self.u)

    def part(self, index: slice | np.ndarray) -> Series:
        ud = None if self.udot is None else self.udot[index]
        return Series(
            self.t[index], self.u[index], self.y[index], ud, self.input, self.output,
            self.velocity, self.delay,
        )  # fmt: skip


def _columns_from_trace(path: Path) -> tuple[dict[str, tuple[np.ndarray, np.ndarray]], np.ndarray]:
    """``{entity/channel: (step, values)}`` and the ``(step, t)`` time table of a trace."""
    from flexbed.traces.trace import TIME_ENTITY, read_trace

    _, groups = read_trace(path)  # corrupt metadata: TraceReadError naming the file
    if not groups:
        raise IdentifyInputError(f"{path} holds no recorded channels")
    out: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    for entity, (names, _, step, values) in groups.items():
        if entity == TIME_ENTITY:
            continue
        for j, name in enumerate(names):
            out[f"{entity}/{name}"] = (step, values[:, j])
    if TIME_ENTITY in groups:
        _, _, step, values = groups[TIME_ENTITY]
        time = np.column_stack([step, values[:, 0]])
    else:
        first = next(iter(groups.values()))
        time = np.column_stack([first[2], first[1] * 1e-9])
    return out, time


def _numeric_or_raw(values: np.ndarray) -> np.ndarray:
    """A column as floats, or as stored if it does not hold numbers (refused by :func:`pick`
    if it is chosen, naming it)."""
    try:
        return np.asarray(values, dtype=float).ravel()
    except (TypeError, ValueError):
        return np.asarray(values).ravel()


def _columns_from_file(path: Path) -> dict[str, np.ndarray]:
    if path.suffix.lower() == ".npz":
        try:
            with np.load(path) as data:
                return {k: _numeric_or_raw(data[k]) for k in data.files}
        except (OSError, ValueError, EOFError) as exc:  # not an .npz, or pickled objects
            raise IdentifyInputError(f"{path}: not a readable .npz file ({exc})") from None
    with path.open(newline="") as fh:
        rows = list(csv.reader(line for line in fh if not line.lstrip().startswith("#")))
    if len(rows) < 2:
        raise IdentifyInputError(f"{path}: need a header row of column names and data rows")
    header = [h.strip() for h in rows[0]]
    try:
        values = np.array([[float(x) for x in r] for r in rows[1:] if r], dtype=float)
    except ValueError as exc:
        raise IdentifyInputError(f"{path}: non-numeric data ({exc})") from None
    if values.ndim != 2 or values.shape[1] != len(header):
        raise IdentifyInputError(f"{path}: every row needs {len(header)} values (the header's)")
    return {name: values[:, j] for j, name in enumerate(header)}


def default_delay(input_channel: str, output_channel: str) -> int:
    """1 for a command input and a plant output (see the module doc), else 0."""
    is_cmd = input_channel.startswith(COMMAND_ENTITY + "/")
    return 1 if is_cmd and not output_channel.startswith(COMMAND_ENTITY + "/") else 0


def load_table(path: str | Path) -> tuple[np.ndarray | None, dict[str, np.ndarray]]:
    """``(t, {channel: values})`` from a ``.rrd`` trace (rows common to every channel, by step)
    or a CSV/NPZ file with named columns (``t`` is ``None`` if it has no time column)."""
    path = Path(path)
    if not path.is_file():
        raise IdentifyInputError(f"no such data file: {path}")
    suffix = path.suffix.lower()
    if suffix == ".rrd":
        cols, time = _columns_from_trace(path)
        steps = time[:, 0].astype(np.int64)
        for step, _ in cols.values():
            steps = np.intersect1d(steps, step)
        table = {name: v[np.searchsorted(step, steps)] for name, (step, v) in cols.items()}
        t = time[np.searchsorted(time[:, 0].astype(np.int64), steps), 1]
        return t, table
    if suffix not in (".csv", ".npz", ".txt"):
        raise IdentifyInputError(
            f"{path}: unknown data format '{path.suffix}'; give a flexbed .rrd, a .csv or a .npz"
        )
    table = _columns_from_file(path)
    lengths = {len(v) for v in table.values()}
    if len(lengths) != 1:
        raise IdentifyInputError(f"{path}: the columns have different lengths {sorted(lengths)}")
    tname = next((n for n in TIME_NAMES if n in table), None)
    return (pick(table, "time", tname) if tname else None), table


def pick(table: dict[str, np.ndarray], kind: str, name: str) -> np.ndarray:
    """Channel ``name`` of ``table`` (finite), or an error listing the available ones."""
    if name not in table:
        raise IdentifyInputError(
            f"unknown {kind} channel '{name}'; available: {', '.join(sorted(table))}"
        )
    try:
        values = np.asarray(table[name], dtype=float)
    except (TypeError, ValueError):
        raise IdentifyInputError(
            f"the {kind} channel '{name}' holds values that are not numbers; give a numeric column"
        ) from None
    if not np.all(np.isfinite(values)):
        raise IdentifyInputError(f"the {kind} channel '{name}' has non-finite samples")
    scale = float(np.max(np.abs(values), initial=0.0))
    if scale and not (MIN_SCALE <= scale <= MAX_SCALE):
        raise IdentifyInputError(
            f"the {kind} channel '{name}' has magnitude {scale:.3g}: the fit works in float64 on "
            f"values between {MIN_SCALE:g} and {MAX_SCALE:g} in size; rescale the data (e.g. "
            "to SI units)"
        )
    return values


#: The magnitudes of data a fit accepts: squares and products of the values (residuals, the
#: Jacobian's columns) stay far from float64's under- and overflow (1e-308 … 1e308).
MIN_SCALE, MAX_SCALE = 1e-100, 1e100


def align(
    t: np.ndarray,
    u: np.ndarray,
    y: np.ndarray,
    udot: np.ndarray | None,
    names: tuple[str, str, str | None],
    delay: int,
    initial_input: float = 0.0,
) -> Series:
    """Pair output row k with input row ``k − delay``; rows before the record see
    ``initial_input`` (the input at rest, from which the memory starts virgin)."""
    if delay < 0:
        raise IdentifyInputError(f"need --delay >= 0, got {delay}")
    if delay >= len(u):
        raise IdentifyInputError(
            f"--delay {delay} is not shorter than the record ({len(u)} rows): no output row "
            "would be paired with a recorded input; give a delay in rows below that"
        )
    if not np.isfinite(initial_input):
        raise IdentifyInputError(f"need a finite --initial-input, got {initial_input}")
    if delay:
        pad = np.full(min(delay, len(u)), float(initial_input))
        u = np.concatenate([pad, u[: len(u) - delay]])
        if udot is not None:
            udot = np.concatenate([np.zeros(len(pad)), udot[: len(udot) - delay]])
    return Series(t, u, y, udot, names[0], names[1], names[2], delay)


def turning_points(u: np.ndarray) -> np.ndarray:
    """Indices where the input reverses (local extrema, plateaus counted once), plus the ends."""
    du = np.sign(np.diff(u))
    nz = np.flatnonzero(du)
    if nz.size == 0:
        return np.array([0, len(u) - 1]) if len(u) > 1 else np.array([0])
    change = nz[1:][du[nz[1:]] != du[nz[:-1]]]
    return np.unique(np.concatenate([[0, len(u) - 1], change]))
