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
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr

from .errors import FlexbedError
from .recording import Chunk, Loop2D

__all__ = ["Loop2D", "TraceReadError", "TraceWriter", "Viewer", "read_trace", "sim_time_ns"]

APPLICATION_ID = "flexbed"


def sim_time_ns(time_s: np.ndarray) -> np.ndarray:
    """Exact nanosecond durations of float seconds (``TimeColumn(duration=float)`` truncates)."""
    return np.round(np.asarray(time_s) * 1e9).astype(np.int64).astype("timedelta64[ns]")


@dataclass(frozen=True)
class Viewer:
    """Extra live sinks besides the ``.rrd`` file, as Rerun users know them.

    spawn: start a local viewer and stream to it; connect: stream to a viewer/server at this
    URL (``rerun+http://host:port/proxy``); serve: host a gRPC server a viewer can connect to.
    """

    spawn: bool = False
    connect: str | None = None
    serve: bool = False


POSE_GROUP = "plant/body_pose"
TIME_ENTITY = "plant/time"


def _geom_archetype(model, g: int):
    """A Rerun shape for MuJoCo geom ``g`` in its body frame, or None for unsupported types."""
    import mujoco

    size, rgba = model.geom_size[g], model.geom_rgba[g]
    kind = model.geom_type[g]
    color = [np.clip(rgba, 0, 1).tolist()]
    if kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
        return rr.Capsules3D(
            lengths=[2 * size[1]], radii=[size[0]], translations=[[0, 0, -size[1]]], colors=color
        )
    if kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
        return rr.Cylinders3D(lengths=[2 * size[1]], radii=[size[0]], colors=color)
    if kind == mujoco.mjtGeom.mjGEOM_BOX:
        return rr.Boxes3D(half_sizes=[size], colors=color)
    if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
        return rr.Ellipsoids3D(half_sizes=[[size[0]] * 3], colors=color)
    return None


def _xyzw(wxyz: np.ndarray) -> np.ndarray:
    return np.asarray(wxyz)[..., [1, 2, 3, 0]]


class _Tee:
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

    def close(self) -> None:
        self.primary.flush()
        self.primary.disconnect()
        self._live("flush", timeout_sec=5.0)
        self._live("disconnect")


class TraceWriter:
    """Streams a run's chunks into an ``.rrd`` file (and optional live viewers).

    Live viewers (``--spawn``, ``--connect``, ``--serve``) get their own recording stream with
    the same recording id, so an unreachable viewer is reported in :attr:`live_errors` and
    never affects the file.
    """

    def __init__(
        self,
        path: str | Path | None,
        groups: dict[str, tuple[str, ...]],
        metadata: dict[str, Any],
        recording: rr.RecordingStream | None = None,
        model: Any = None,
        loops: tuple[Loop2D, ...] = (),
        viewer: Viewer | None = None,
    ) -> None:
        primary = recording or rr.RecordingStream(APPLICATION_ID, send_properties=False)
        self.groups = groups
        self.loops = loops
        blueprint = self.blueprint()
        if path is not None:
            primary.save(Path(path), default_blueprint=blueprint)
        viewer = viewer or Viewer()
        live, live_error = None, None
        if viewer.spawn or viewer.connect or viewer.serve:
            try:  # a viewer that cannot be reached or set up never affects the file
                live = rr.RecordingStream(
                    APPLICATION_ID, recording_id=primary.get_recording_id(), send_properties=False
                )
                sinks: list[Any] = []
                if viewer.spawn:
                    live.spawn(connect=False)
                    sinks.append(rr.GrpcSink())
                if viewer.connect:
                    sinks.append(rr.GrpcSink(viewer.connect))
                if viewer.serve:
                    sinks.append(rr.GrpcServerSink())
                live.set_sinks(*sinks, default_blueprint=blueprint)
            except Exception as exc:
                live, live_error = None, str(exc).splitlines()[0]
        self.rec = _Tee(primary, live)
        if live_error:
            self.rec.live_errors.append(live_error)
        self.rec.log(
            "run/metadata",
            rr.TextDocument(
                json.dumps(metadata, indent=2, sort_keys=True, default=str),
                media_type="text/plain",
            ),
            static=True,
        )
        self.rec.log(TIME_ENTITY, rr.SeriesLines(names=["t"]), static=True)
        for entity, names in groups.items():
            if entity != POSE_GROUP:
                self.rec.log(entity, rr.SeriesLines(names=list(names)), static=True)
        self._bodies: tuple[str, ...] = ()
        if model is not None and POSE_GROUP in groups:
            self._log_geometry(model)
        self._closed = False

    def blueprint(self):
        import rerun.blueprint as rrb

        series = [
            rrb.TimeSeriesView(origin=f"/{g}", name=g)
            for g in self.groups
            if g not in (POSE_GROUP,)
        ]
        loops = [rrb.Spatial2DView(origin=f"/loops/{lp.name}", name=lp.name) for lp in self.loops]
        left = [rrb.Spatial3DView(origin="/world", name="bodies")]
        if loops:
            left.append(rrb.Tabs(*loops))
        return rrb.Blueprint(
            rrb.Horizontal(rrb.Vertical(*left), rrb.Grid(*series), column_shares=[2, 3]),
            collapse_panels=True,
        )

    def _log_geometry(self, model) -> None:
        import mujoco

        self._bodies = tuple(
            mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b) or f"body{b}"
            for b in range(1, model.nbody)
        )
        self.rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        for g in range(model.ngeom):
            shape = _geom_archetype(model, g)
            if shape is None:
                continue
            b = int(model.geom_bodyid[g])
            body = "world" if b == 0 else f"world/{self._bodies[b - 1]}"
            name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or f"geom{g}"
            entity = f"{body}/{name}"
            self.rec.log(
                entity,
                rr.Transform3D(translation=model.geom_pos[g], quaternion=_xyzw(model.geom_quat[g])),
                static=True,
            )
            self.rec.log(entity, shape, static=True)

    def send(self, chunk: Chunk) -> None:
        indexes = [
            rr.TimeColumn("sim_time", duration=sim_time_ns(chunk.time)),
            rr.TimeColumn("step", sequence=chunk.step),
        ]
        # The float time itself, so that replay feeds controllers the exact t_k.
        self.rec.send_columns(
            TIME_ENTITY, indexes=indexes, columns=rr.Scalars.columns(scalars=chunk.time)
        )
        for entity, values in chunk.values.items():
            if values.shape[1] == 0:
                continue
            if entity == POSE_GROUP:
                for i, body in enumerate(self._bodies):
                    pose = values[:, 7 * i : 7 * i + 7]
                    self.rec.send_columns(
                        f"world/{body}",
                        indexes=indexes,
                        columns=rr.Transform3D.columns(
                            translation=pose[:, :3], quaternion=_xyzw(pose[:, 3:])
                        ),
                    )
                continue
            self.rec.send_columns(
                entity, indexes=indexes, columns=rr.Scalars.columns(scalars=values)
            )

    def log_loops(self, traj) -> None:
        """Each :class:`Loop2D` as a static strip, axes scaled to ±1 (Rerun's 2D y points
        down, so y is negated); the scales are in the entity's text ``scale``."""
        for lp in self.loops:
            if len(traj) < 2:
                continue
            stride = max(1, len(traj) // 20_000)  # enough points for a loop on screen
            x = np.asarray(traj.channel(*lp.x)[::stride])
            y = np.asarray(traj.channel(*lp.y)[::stride])
            sx = float(np.max(np.abs(x))) or 1.0
            sy = float(np.max(np.abs(y))) or 1.0
            strip = np.column_stack([x / sx, -y / sy])
            entity = f"loops/{lp.name}"
            self.rec.log(entity, rr.LineStrips2D([strip], radii=[0.003]), static=True)
            self.rec.log(
                f"{entity}/scale",
                rr.TextDocument(
                    f"x = {lp.x[1]} / {sx:.6g}, y = {lp.y[1]} / {sy:.6g}", media_type="text/plain"
                ),
                static=True,
            )

    def log_static(self, entity: str, text: str) -> None:
        self.rec.log(entity, rr.TextDocument(text, media_type="text/plain"), static=True)

    def log_image(self, entity: str, png: Path) -> None:
        """Embed a static PNG figure."""
        self.rec.log(entity, rr.EncodedImage(path=png), static=True)

    @property
    def live_errors(self) -> list[str]:
        return self.rec.live_errors

    def close(self) -> None:
        """Flush and finalise the file; safe to call twice."""
        if not self._closed:
            self._closed = True
            self.rec.close()


class TraceReadError(FlexbedError):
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
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # "no footer" on truncated files: we raise below
            chunks = RrdReader(path).stream().to_chunks()
    except Exception as exc:  # the reader raises several exception types on bad input
        reason = str(exc).split(": ")[-1]
        raise TraceReadError(f"{path} is truncated or not a Rerun recording ({reason})") from None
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
