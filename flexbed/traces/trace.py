"""The Rerun layer of flexbed (rerun-sdk pinned to 0.41), by job:

* :mod:`flexbed.traces.rrd` – the pinned import and the file's fixed entity names;
* :mod:`flexbed.traces.writer` – :class:`TraceWriter`, a run into an ``.rrd`` file;
* :mod:`flexbed.traces.blueprint` – the layout the viewer opens with;
* :mod:`flexbed.traces.loops` – loops drawn with real axes in 2D views;
* :mod:`flexbed.traces.geometry` – the MuJoCo bodies in 3D;
* :mod:`flexbed.traces.reader` – :func:`read_trace`, the file back as arrays;
* :mod:`flexbed.traces.viewer` – live sinks (spawned viewer, URL, gRPC server).

This module keeps the names other code imports from one place.
"""

from __future__ import annotations

from flexbed.traces.loops import LoopFrame, nice_ticks
from flexbed.traces.reader import TraceReadError, read_trace
from flexbed.traces.recording import Loop2D
from flexbed.traces.rrd import (
    APPLICATION_ID,
    BLUEPRINT_ENTITY,
    CHANNELS_ENTITY,
    POSE_GROUP,
    TIME_ENTITY,
    sim_time_ns,
)
from flexbed.traces.viewer import Viewer, has_display, viewer_binary
from flexbed.traces.writer import TraceWriter

__all__ = [
    "APPLICATION_ID",
    "BLUEPRINT_ENTITY",
    "CHANNELS_ENTITY",
    "POSE_GROUP",
    "TIME_ENTITY",
    "Loop2D",
    "LoopFrame",
    "TraceReadError",
    "TraceWriter",
    "Viewer",
    "has_display",
    "nice_ticks",
    "read_trace",
    "sim_time_ns",
    "viewer_binary",
]
