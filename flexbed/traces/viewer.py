"""Live sinks besides the ``.rrd`` file: a spawned viewer, a viewer at a URL, a gRPC server.

A live stream shares the file's recording id but is a stream of its own (:class:`LiveTee`),
so that an unreachable viewer is reported in one line and never affects the file.
"""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from flexbed.traces.rrd import APPLICATION_ID, rr

__all__ = ["LiveTee", "Viewer", "has_display", "open_streams", "viewer_binary"]


@dataclass(frozen=True)
class Viewer:
    """Extra live sinks besides the ``.rrd`` file, as Rerun users know them.

    spawn: start a local viewer and stream to it; connect: stream to a viewer/server at this
    URL (``rerun+http://host:port/proxy``); serve: host a gRPC server a viewer can connect to.
    """

    spawn: bool = False
    connect: str | None = None
    serve: bool = False


def has_display() -> bool:
    """Whether a window can be opened (always assumed outside Linux)."""
    if not sys.platform.startswith("linux"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def viewer_binary() -> str | None:
    """The viewer executable shipped with the installed rerun-sdk (found without PATH)."""
    try:
        import rerun_cli
    except ImportError:
        return None
    exe = Path(rerun_cli.__file__).parent / "rerun"
    return str(exe) if exe.is_file() else None


class LiveTee:
    """The file stream, plus an optional live stream whose failures never touch the file."""

    def __init__(self, primary: rr.RecordingStream, live: rr.RecordingStream | None) -> None:
        self.primary = primary
        self.live = live
        self.live_errors: list[str] = []

    def _live(self, method: str, *args, **kwargs) -> None:
        if self.live is None:
            return
        try:
            getattr(self.live, method)(*args, **kwargs)
        except Exception as exc:  # an unreachable viewer must not fail the run
            self.live_errors.append(str(exc).splitlines()[0])
            self.live = None

    def log(self, *args, **kwargs) -> None:
        self.primary.log(*args, **kwargs)
        self._live("log", *args, **kwargs)

    def send_columns(self, *args, **kwargs) -> None:
        self.primary.send_columns(*args, **kwargs)
        self._live("send_columns", *args, **kwargs)

    def send_chunks(self, chunks) -> None:
        self.primary.send_chunks(chunks)
        self._live("send_chunks", chunks)

    def send_blueprint(self, blueprint) -> None:
        self.primary.send_blueprint(blueprint)
        self._live("send_blueprint", blueprint)

    def close(self) -> None:
        self.primary.flush()
        self.primary.disconnect()
        self._live("flush", timeout_sec=5.0)
        self._live("disconnect")


def open_streams(
    primary: rr.RecordingStream, path: str | Path | None, viewer: Viewer | None, blueprint
) -> LiveTee:
    """The file stream ``primary`` (saved to ``path`` when given) and the live sinks of
    ``viewer``, the live ones with ``blueprint`` as their layout (the file gets its own when
    it is closed)."""
    if path is not None:
        primary.save(Path(path))
    viewer = viewer or Viewer()
    live, live_error = None, None
    if viewer.spawn or viewer.connect or viewer.serve:
        try:  # a viewer that cannot be reached or set up never affects the file
            live = rr.RecordingStream(
                APPLICATION_ID, recording_id=primary.get_recording_id(), send_properties=False
            )
            sinks: list[Any] = []
            if viewer.spawn and not has_display():
                live_error = (
                    "no display (DISPLAY/WAYLAND_DISPLAY unset): no viewer spawned, the run "
                    f"carries on headless; look at it later with: rerun {path}"
                )
            elif viewer.spawn:
                rr.spawn(connect=False, executable_path=viewer_binary(), recording=live)
                sinks.append(rr.GrpcSink())
            if viewer.connect:
                sinks.append(rr.GrpcSink(viewer.connect))
            if viewer.serve:
                sinks.append(rr.GrpcServerSink())
            if sinks:
                # the blueprint is sent, not given to set_sinks: with a viewer that cannot be
                # reached, set_sinks(default_blueprint=...) of a large layout never returns
                live.set_sinks(*sinks)
                if blueprint is not None:
                    live.send_blueprint(blueprint)
            else:
                live = None
        except Exception as exc:
            live, live_error = None, str(exc).splitlines()[0]
    tee = LiveTee(primary, live)
    if live_error:
        tee.live_errors.append(live_error)
    return tee
