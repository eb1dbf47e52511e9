"""The pinned rerun-sdk (0.41) import and the fixed names of a flexbed ``.rrd`` file.

Every module of :mod:`flexbed.traces` that talks to Rerun imports ``rr`` from here, so that
Rerun's own stderr logging is off (flexbed reports an unreachable viewer in one line of its
own; a ``RUST_LOG`` set by the user wins).
"""

from __future__ import annotations

import os

import numpy as np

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
