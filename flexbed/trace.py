"""The Rerun layer: the only module of flexbed that talks to rerun-sdk (pinned to 0.41).

Entity paths are named after what is measured (see ``docs/trace-format.md``):

* ``run/metadata`` – static JSON text: scenario, resolved parameters, seed, versions;
* ``<group>`` – one entity per channel group of :class:`~flexbed.recording.Recorder`
  (``plant/sensors``, ``plant/qpos``, ``plant/qvel``, ``plant/joint_torque``,
  ``hysteresis/memory``, ``controller/command``, ``controller/internals``), each a
  ``Scalars`` column of all its channels with static ``SeriesLines`` names.

Every chunk is sent with ``send_columns`` on two timelines: ``sim_time`` (exact integer
nanoseconds, rounded from the float time) and ``step`` (the physics step index).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr

from .recording import Chunk

__all__ = ["TraceWriter", "sim_time_ns"]

APPLICATION_ID = "flexbed"


def sim_time_ns(time_s: np.ndarray) -> np.ndarray:
    """Exact nanosecond durations of float seconds (``TimeColumn(duration=float)`` truncates)."""
    return np.round(np.asarray(time_s) * 1e9).astype(np.int64).astype("timedelta64[ns]")


class TraceWriter:
    """Streams a run's chunks into an ``.rrd`` file (or another Rerun sink)."""

    def __init__(
        self,
        path: str | Path | None,
        groups: dict[str, tuple[str, ...]],
        metadata: dict[str, Any],
        recording: rr.RecordingStream | None = None,
    ) -> None:
        self.rec = recording or rr.RecordingStream(APPLICATION_ID, send_properties=False)
        if path is not None:
            self.rec.save(Path(path))
        self.groups = groups
        self.rec.log(
            "run/metadata",
            rr.TextDocument(
                json.dumps(metadata, indent=2, sort_keys=True, default=str), media_type="text/plain"
            ),
            static=True,
        )
        for entity, names in groups.items():
            self.rec.log(entity, rr.SeriesLines(names=list(names)), static=True)
        self._closed = False

    def send(self, chunk: Chunk) -> None:
        indexes = [
            rr.TimeColumn("sim_time", duration=sim_time_ns(chunk.time)),
            rr.TimeColumn("step", sequence=chunk.step),
        ]
        for entity, values in chunk.values.items():
            if values.shape[1] == 0:
                continue
            self.rec.send_columns(
                entity, indexes=indexes, columns=rr.Scalars.columns(scalars=values)
            )

    def log_static(self, entity: str, text: str) -> None:
        self.rec.log(entity, rr.TextDocument(text, media_type="text/plain"), static=True)

    def log_image(self, entity: str, png: Path) -> None:
        """Embed a static PNG figure."""
        self.rec.log(entity, rr.EncodedImage(path=png), static=True)

    def close(self) -> None:
        """Flush and finalise the file; safe to call twice."""
        if not self._closed:
            self._closed = True
            self.rec.flush()
            self.rec.disconnect()


class TraceReadError(Exception):
    """The file is not a readable flexbed recording."""


def read_trace(
    path: str | Path,
) -> tuple[dict[str, Any], dict[str, tuple[tuple[str, ...], np.ndarray, np.ndarray, np.ndarray]]]:
    """Read a flexbed ``.rrd`` back with the installed rerun-sdk.

    Returns ``(metadata, groups)`` where ``groups[entity] = (names, time_ns, step, values)``,
    rows sorted by step (Rerun does not guarantee chunk order).
    """
    import pyarrow as pa
    from rerun.chunk import RrdReader

    path = Path(path)
    if not path.is_file():
        raise TraceReadError(f"no such trace file: {path}")
    try:
        chunks = RrdReader(path).stream().to_chunks()
    except Exception as exc:  # the reader raises several exception types on bad input
        raise TraceReadError(f"{path} is not a readable Rerun recording ({exc})") from None
    metadata: dict[str, Any] | None = None
    names: dict[str, tuple[str, ...]] = {}
    parts: dict[str, list[tuple[np.ndarray, np.ndarray, np.ndarray]]] = {}
    for chunk in chunks:
        entity = chunk.entity_path.lstrip("/")
        rb = chunk.to_record_batch()
        cols = rb.schema.names
        if entity == "run/metadata" and "TextDocument:text" in cols:
            text = rb.column("TextDocument:text")[0].as_py()
            metadata = json.loads(text[0] if isinstance(text, list) else text)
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
    groups = {}
    for entity, pieces in parts.items():
        t = np.concatenate([p[0] for p in pieces])
        step = np.concatenate([p[1] for p in pieces])
        values = np.concatenate([p[2] for p in pieces])
        order = np.argsort(step, kind="stable")
        groups[entity] = (names.get(entity, ()), t[order], step[order], values[order])
    return metadata, groups
