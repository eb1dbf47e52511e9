"""Reading a flexbed ``.rrd`` back with the installed rerun-sdk (no viewer)."""

from __future__ import annotations

import json
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from flexbed.errors import FlexbedError, one_line
from flexbed.traces.rrd import CHANNELS_ENTITY, DISPLAY_ONLY, METADATA_ENTITY

__all__ = ["TraceReadError", "read_trace"]


class TraceReadError(FlexbedError):
    """The file is not a readable flexbed recording."""


def read_trace(
    path: str | Path,
) -> tuple[dict[str, Any], dict[str, tuple[tuple[str, ...], np.ndarray, np.ndarray, np.ndarray]]]:
    """Read a flexbed ``.rrd`` back with the installed rerun-sdk.

    Returns ``(metadata, groups)`` where ``groups[entity] = (names, time_ns, step, values)``,
    rows sorted by step (Rerun does not guarantee chunk order).
    """
    try:
        return _read(Path(path))
    except FlexbedError:
        raise
    except (ValueError, AttributeError, TypeError, KeyError, IndexError) as exc:
        raise TraceReadError(
            f"{path} has corrupt flexbed metadata ({type(exc).__name__}: {one_line(exc)}); "
            "re-record it with flexbed run"
        ) from None


def _read(path: Path):
    """:func:`read_trace` without the refusal of corrupt metadata."""
    import pyarrow as pa
    from rerun.chunk import RrdReader

    if not path.is_file():
        raise TraceReadError(f"no such trace file: {path}")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # "no footer" on truncated files: we raise below
            chunks = RrdReader(path).stream().to_chunks()
    except Exception as exc:  # the reader raises several exception types on bad input
        reason = str(exc).split(": ")[-1]
        raise TraceReadError(f"{path} is truncated or not a Rerun recording ({reason})") from None
    metadata: dict[str, Any] | None = None
    layout: dict[str, Any] | None = None
    names: dict[str, tuple[str, ...]] = {}
    parts: dict[str, list[tuple[np.ndarray, np.ndarray, np.ndarray]]] = {}
    for chunk in chunks:
        entity = chunk.entity_path.lstrip("/")
        if entity.startswith(DISPLAY_ONLY):  # targets, limits, errors: drawn, not recorded
            continue
        rb = chunk.to_record_batch()
        cols = rb.schema.names
        if entity == METADATA_ENTITY and "TextDocument:text" in cols:
            text = rb.column("TextDocument:text")[0].as_py()
            metadata = json.loads(text[0] if isinstance(text, list) else text)
        elif entity == CHANNELS_ENTITY and "TextDocument:text" in cols:
            text = rb.column("TextDocument:text")[0].as_py()
            layout = json.loads(text[0] if isinstance(text, list) else text)
        elif "SeriesLines:names" in cols:
            names[entity] = tuple(rb.column("SeriesLines:names")[0].as_py())
        elif "Scalars:scalars" in cols and "sim_time" in cols:
            t = rb.column("sim_time").cast(pa.int64()).to_numpy()
            step = rb.column("step").to_numpy()
            flat = rb.column("Scalars:scalars").flatten().to_numpy()
            parts.setdefault(entity, []).append((t, step, flat.reshape(len(t), -1)))
    if metadata is None:
        raise TraceReadError(
            f"{path} is a Rerun recording but not a flexbed trace (no run/metadata)"
        )
    if not isinstance(metadata, dict):
        raise TraceReadError(
            f"{path} has corrupt flexbed metadata (run/metadata is a {type(metadata).__name__}, "
            "not an object); re-record it with flexbed run"
        )
    series = {}
    for entity, pieces in parts.items():
        t = np.concatenate([p[0] for p in pieces])
        step = np.concatenate([p[1] for p in pieces])
        values = np.concatenate([p[2] for p in pieces])
        order = np.argsort(step, kind="stable")
        series[entity] = (names.get(entity, ()), t[order], step[order], values[order])
    if layout is None:  # a trace with one entity per group
        return metadata, series
    return metadata, _regroup(series, layout)


def _regroup(series: dict, layout: dict[str, Any]) -> dict:
    """The recorded groups from the display entities listed in ``run/channels``."""
    groups = {e: s for e, s in series.items() if e not in layout["entities"]}
    members: dict[str, list[tuple[list[str], tuple]]] = {}
    for entity, info in layout["entities"].items():
        if entity in series:
            members.setdefault(info["group"], []).append((info["names"], series[entity]))
    for group, parts in members.items():
        order = tuple(layout["groups"][group])
        t, step = parts[0][1][1], parts[0][1][2]
        n = min(len(p[1][1]) for p in parts)  # a run cut part-way may end one chunk apart
        values = np.full((n, len(order)), np.nan)
        for chan, (_, _, _, v) in parts:
            for k, name in enumerate(chan):
                values[:, order.index(name)] = v[:n, k]
        groups[group] = (order, t[:n], step[:n], values)
    return groups
