"""The pinned rerun-sdk (0.41) import and the fixed names of a flexbed ``.rrd`` file.

Every module of :mod:`flexbed.traces` that talks to Rerun imports ``rr`` from here, so that
Rerun's own stderr logging is off (flexbed reports an unreachable viewer in one line of its
own; a ``RUST_LOG`` set by the user wins).
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from functools import lru_cache

import numpy as np
import pyarrow as pa

os.environ.setdefault("RUST_LOG", "off")
import rerun as rr

__all__ = [
    "APPLICATION_ID",
    "BLUEPRINT_ENTITY",
    "CHANNELS_ENTITY",
    "DISPLAY_ONLY",
    "ERROR_GROUP",
    "MEASURED_GROUP",
    "METADATA_ENTITY",
    "POSE_GROUP",
    "STATUS_ENTITY",
    "SUMMARY_ENTITY",
    "TIME_ENTITY",
    "VERDICT_ENTITY",
    "ColumnBatch",
    "rr",
    "sim_time_ns",
    "time_indexes",
]

APPLICATION_ID = "flexbed"
POSE_GROUP = "plant/body_pose"
TIME_ENTITY = "plant/time"
METADATA_ENTITY = "run/metadata"
STATUS_ENTITY = "run/status"
VERDICT_ENTITY = "run/verdict"  # markdown: what was asked and whether it was achieved
SUMMARY_ENTITY = "run/summary"  # markdown: the run's metadata as text
CHANNELS_ENTITY = "run/channels"
BLUEPRINT_ENTITY = "run/blueprint"  # the layout as JSON (blueprint_spec), for tools and tests
MEASURED_GROUP = "controller/measured"  # what the controller saw through the sensing layer
ERROR_GROUP = "sensing/error"  # measured − true, computed for display only
#: Entities drawn for the viewer only (not recorded channels): read_trace leaves them out.
DISPLAY_ONLY = (f"{ERROR_GROUP}/", "targets/", "limits/")


def sim_time_ns(time_s: np.ndarray) -> np.ndarray:
    """Exact nanosecond durations of float seconds (``TimeColumn(duration=float)`` truncates)."""
    return np.round(np.asarray(time_s) * 1e9).astype(np.int64).astype("timedelta64[ns]")


def time_indexes(time_s: np.ndarray, step: np.ndarray) -> list:
    """The two timelines of every chunk: ``sim_time`` (exact ns) and ``step``."""
    return [
        rr.TimeColumn("sim_time", duration=sim_time_ns(time_s)),
        rr.TimeColumn("step", sequence=np.asarray(step, dtype=np.int64)),
    ]


#: The timelines of every recorded chunk, in the order :func:`time_indexes` gives them.
TIMELINES = ("sim_time", "step")


@lru_cache(maxsize=64)
def _row_offsets(rows: int, width: int) -> pa.Array:
    """List offsets that cut ``rows * width`` values into rows of ``width`` (cached: every
    chunk of a run has the same shape)."""
    return pa.array(np.arange(0, rows * width + 1, width, dtype=np.int32))


def _field(entity: str, descriptor, dtype: pa.DataType) -> pa.Field:
    """An Arrow field that Rerun reads as component ``descriptor`` of ``entity``."""
    meta = {
        b"rerun:kind": b"data",
        b"rerun:entity_path": f"/{entity}".encode(),
        b"rerun:archetype": str(descriptor.archetype).encode(),
        b"rerun:component": str(descriptor.component).encode(),
        b"rerun:component_type": str(descriptor.component_type).encode(),
    }
    return pa.field(f"/{entity}:{descriptor.component}", dtype, metadata=meta)


_SCALARS = rr.Scalars.descriptor_scalars()
_SCALAR_LIST = pa.list_(pa.float64())


class ColumnBatch:
    """The columns of several entities on the two timelines of one chunk, sent to Rerun as
    one Arrow record batch, which Rerun splits into one chunk per entity.

    The chunks are the same as one ``send_columns`` per entity would give (same components,
    types and timelines; :func:`flexbed.traces.reader.read_trace` cannot tell them apart),
    for one call into Rerun per recorded chunk instead of one per entity, and without
    Rerun's per-call Python conversions: a ``(rows, k)`` float64 block becomes a
    ``list<float64>`` column over its own memory.
    """

    def __init__(self, time_s: np.ndarray, step: np.ndarray) -> None:
        self.rows = len(time_s)
        ns = np.round(np.asarray(time_s) * 1e9).astype(np.int64)
        self._fields = [
            pa.field(TIMELINES[0], pa.duration("ns")),
            pa.field(TIMELINES[1], pa.int64()),
        ]
        self._arrays = [
            pa.array(ns, pa.duration("ns")),
            pa.array(np.asarray(step, dtype=np.int64), pa.int64()),
        ]

    def scalars(self, entity: str, values: np.ndarray) -> None:
        """``Scalars`` of ``entity``: one row per step, one series per column."""
        v = np.ascontiguousarray(values, dtype=np.float64)
        rows, width = v.shape
        if rows != self.rows:
            raise ValueError(f"{entity}: {rows} rows in a batch of {self.rows}")
        self._fields.append(_field(entity, _SCALARS, _SCALAR_LIST))
        self._arrays.append(pa.ListArray.from_arrays(_row_offsets(rows, width), v.reshape(-1)))

    def columns(self, entity: str, columns: Iterable) -> None:
        """Rerun ``ComponentColumn`` s of ``entity`` (e.g. ``rr.Transform3D.columns(...)``)."""
        for col in columns:
            array = col.as_arrow_array()
            self._fields.append(_field(entity, col.component_descriptor(), array.type))
            self._arrays.append(array)

    def send(self, rec) -> None:
        """Everything added, in one call (``rec``: a ``RecordingStream`` or ``LiveTee``)."""
        from rerun.chunk import Chunk

        if self.rows == 0 or len(self._arrays) == len(TIMELINES):
            return
        batch = pa.RecordBatch.from_arrays(self._arrays, schema=pa.schema(self._fields))
        rec.send_chunks(Chunk.from_record_batch(batch, index=list(TIMELINES)))
