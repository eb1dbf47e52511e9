"""The Rerun layer: the only module of flexbed that talks to rerun-sdk (pinned to 0.41).

Entity paths are named after what is measured (see ``docs/trace-format.md``):

* ``run/metadata`` – static JSON text: scenario, resolved parameters, seed, versions;
* ``<group>/<quantity>`` – the channels of each group of :class:`~flexbed.traces.recording.Recorder`
  (``plant/sensors``, ``plant/qpos``, ``plant/joint_torque``, ``controller/command``, …),
  split by physical quantity (:func:`flexbed.traces.channels.plan`: ``plant/sensors/angles``,
  ``plant/sensors/torques``, …), each a ``Scalars`` column with static ``SeriesLines`` named
  for what the channels are (``link angle q``);
* ``run/channels`` – static JSON: which channels of which group each such entity holds, so
  that :func:`read_trace` returns the groups by their channel names.

Every chunk is sent with ``send_columns`` on two timelines: ``sim_time`` (exact integer
nanoseconds, rounded from the float time) and ``step`` (the physics step index).
"""

from __future__ import annotations

import json
import os
import sys
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

# Rerun's SDK logs its own connection errors to stderr; flexbed reports a viewer it cannot reach
# in one line of its own, and the file never depends on it. RUST_LOG set by the user wins.
os.environ.setdefault("RUST_LOG", "off")
import rerun as rr

from flexbed.errors import FlexbedError
from flexbed.traces.channels import axis_label, paper_views, plan
from flexbed.traces.recording import Chunk, Loop2D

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


POSE_GROUP = "plant/body_pose"
TIME_ENTITY = "plant/time"
CHANNELS_ENTITY = "run/channels"
BLUEPRINT_ENTITY = "run/blueprint"  # the layout as JSON (blueprint_spec), for tools and tests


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

    def send_blueprint(self, blueprint) -> None:
        self.primary.send_blueprint(blueprint)
        self._live("send_blueprint", blueprint)

    def close(self) -> None:
        self.primary.flush()
        self.primary.disconnect()
        self._live("flush", timeout_sec=5.0)
        self._live("disconnect")


# ----------------------------------------------------------------------------- loops with axes
#: A loop is drawn in a box of this size (2D view units; y grows downwards in Rerun).
LOOP_W, LOOP_H = 1.6, 1.0
#: The current point of a loop is logged at most this many times over a run.
LOOP_CURSOR_POINTS = 4000


def nice_ticks(lo: float, hi: float, n: int = 5) -> tuple[np.ndarray, int]:
    """About ``n`` (at least 3) round tick values in ``[lo, hi]`` and the decimals that print
    them (steps 1, 2, 2.5 or 5 times a power of ten)."""
    mag = 10.0 ** np.floor(np.log10((hi - lo) / max(1, n)))
    best: tuple[float, np.ndarray, float] | None = None
    for step in mag * np.array([0.5, 1.0, 2.0, 2.5, 5.0, 10.0]):
        ticks = np.arange(np.ceil(lo / step - 1e-9) * step, hi + step * 1e-9, step)
        score = abs(len(ticks) - n) + (10 if len(ticks) < 3 else 0)
        if best is None or score < best[0]:
            best = (score, ticks, step)
    assert best is not None
    _, ticks, step = best
    ticks = np.where(np.abs(ticks) < 1e-9 * step, 0.0, ticks)  # no "-0"
    decimals = max(0, int(-np.floor(np.log10(step) + 1e-9)))
    if step * 10**decimals % 1 > 1e-6:  # 2.5 × 10^k needs one more decimal
        decimals += 1
    return ticks, decimals


def _padded(v: np.ndarray) -> tuple[float, float]:
    lo, hi = float(np.min(v)), float(np.max(v))
    if not (np.isfinite(lo) and np.isfinite(hi)):
        return -1.0, 1.0
    pad = 0.05 * (hi - lo) if hi > lo else max(abs(lo) * 0.05, 1e-9)
    return lo - pad, hi + pad


@dataclass(frozen=True)
class LoopFrame:
    """Maps data ``(x, y)`` into the loop's box: x ∈ [x0, x1] → [0, LOOP_W], y ∈ [y0, y1] →
    [0, −LOOP_H] (negated: Rerun's 2D y axis points down)."""

    x0: float
    x1: float
    y0: float
    y1: float

    @classmethod
    def around(cls, x: np.ndarray, y: np.ndarray) -> LoopFrame:
        return cls(*_padded(x), *_padded(y))

    def map(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        px = (np.asarray(x) - self.x0) / (self.x1 - self.x0) * LOOP_W
        py = -(np.asarray(y) - self.y0) / (self.y1 - self.y0) * LOOP_H
        return np.column_stack([px, py])


LOOP_BOUNDS = ((-0.42, LOOP_W + 0.12), (-LOOP_H - 0.2, 0.24))


# ----------------------------------------------------------------------------- the writer
def _view_range(t_end: float | None):
    import rerun.blueprint as rrb

    end = rrb.TimeRangeBoundary.absolute(seconds=t_end) if t_end else None
    return end


class TraceWriter:
    """Streams a run's chunks into an ``.rrd`` file (and optional live viewers).

    Every channel group is displayed through the entities of :func:`flexbed.traces.channels.plan`
    (one per group and physical quantity, named series); ``run/channels`` records that layout
    so that :func:`read_trace` gives back the groups. The embedded blueprint
    (:meth:`blueprint_spec`) opens on ``sim_time`` with every plot spanning the whole run.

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
        self.scenario = str(metadata.get("scenario", ""))
        self.layout = plan({g: n for g, n in groups.items() if g != POSE_GROUP})
        self.figures: list[str] = []
        self.extra_series: dict[str, tuple[str, ...]] = {}  # entity -> names (log_series)
        self._loops_logged: list[str] = []
        self._t_end: float | None = metadata.get("simulated_duration")
        self._camera = _camera(model) if model is not None else None
        self._columns = {
            path: (g, np.array([groups[g].index(n) for n in names], dtype=np.intp))
            for path, (g, names, _) in self.layout.entities.items()
        }
        self._has_bodies = model is not None and POSE_GROUP in groups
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
                    live.set_sinks(*sinks, default_blueprint=blueprint)
                else:
                    live = None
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
        channels = {
            path: {"group": g, "names": list(names)}
            for path, (g, names, _) in self.layout.entities.items()
        }
        self.rec.log(
            CHANNELS_ENTITY,
            rr.TextDocument(json.dumps({"entities": channels, "groups": groups}, indent=1)),
            static=True,
        )
        self.rec.log(TIME_ENTITY, rr.SeriesLines(names=["t"]), static=True)
        colors = _series_colors(self.layout)
        for path, (_, _, labels) in self.layout.entities.items():
            self.rec.log(
                path, rr.SeriesLines(names=list(labels), colors=colors[path]), static=True
            )
        self._bodies: tuple[str, ...] = ()
        if self._has_bodies:
            self._log_geometry(model)
        self._closed = False

    # -- the blueprint ---------------------------------------------------------------------------
    def transient(self) -> float | None:
        """End of the zoomed 'transient' tab [s]: the first second, or half a shorter run."""
        return None if not self._t_end else min(1.0, 0.5 * self._t_end)

    def blueprint_spec(self) -> dict[str, Any]:
        """The layout as plain data: ``timeline`` and ``tabs`` = ``[(tab, [view, ...])]`` with
        each view ``{"kind", "name", "entities", "range"}``; what :meth:`blueprint` builds."""
        plots = [p for p in self.layout.plots if p.tab == "signals"]
        state = [p for p in self.layout.plots if p.tab == "state"]

        def series(title: str, entities, rng=None) -> dict[str, Any]:
            return {"kind": "timeseries", "name": title, "entities": tuple(entities), "range": rng}

        def loop(name: str, title: str | None = None) -> dict[str, Any]:
            return {
                "kind": "loop",
                "name": title or name,
                "entities": (f"loops/{name}",),
                "range": None,
            }

        whole = (0.0, self._t_end)
        tabs: list[tuple[str, list[dict[str, Any]]]] = []
        left = []
        if self._has_bodies:
            left.append({"kind": "3d", "name": "bodies", "entities": ("world",), "range": None})
        overview = left + [loop(lp.name) for lp in self.loops]
        overview += [series(p.title, p.entities, whole) for p in plots]
        overview += [
            series(f"{e.rsplit('/', 1)[-1]}: external force [N], torque [N·m]", (e,), whole)
            for e in self.extra_series
        ]
        tabs.append(("overview", overview))
        paper = []
        for fv in paper_views(self.scenario):
            if fv.loop is not None:
                if any(lp.name == fv.loop for lp in self.loops):
                    paper.append(loop(fv.loop, fv.title))
                continue
            try:
                ents = dict.fromkeys(self.layout.entity_of(g, n) for g, n in fv.channels)
            except KeyError:
                continue
            paper.append(series(fv.title, ents, whole))
        if paper:
            tabs.append(("paper figures", paper))
        t_tr = self.transient()
        if t_tr:
            tabs.append(
                (
                    f"transient (first {t_tr:g} s)",
                    [series(p.title, p.entities, (0.0, t_tr)) for p in plots],
                )
            )
        if self.loops:
            tabs.append(("loops", [loop(lp.name) for lp in self.loops]))
        if self.figures:
            tabs.append(
                (
                    "figures",
                    [
                        {"kind": "image", "name": f, "entities": (f"figures/{f}",), "range": None}
                        for f in self.figures
                    ],
                )
            )
        if state:
            tabs.append(("MuJoCo state", [series(p.title, p.entities, whole) for p in state]))
        tabs.append(
            (
                "run",
                [
                    {"kind": "text", "name": e, "entities": (e,), "range": None}
                    for e in ("run/metadata", "run/status")
                ],
            )
        )
        return {"timeline": "sim_time", "tabs": tabs}

    def blueprint(self):
        import rerun.blueprint as rrb

        spec = self.blueprint_spec()

        def view(v: dict[str, Any]):
            kind, name, ents = v["kind"], v["name"], v["entities"]
            if kind == "timeseries":
                lo, hi = v["range"]
                end = (
                    rrb.TimeRangeBoundary.absolute(seconds=hi)
                    if hi
                    else (rrb.TimeRangeBoundary.infinite())
                )
                return rrb.TimeSeriesView(
                    name=name,
                    origin="/",
                    contents=[f"+ /{e}" for e in ents],
                    time_ranges=[
                        rrb.VisibleTimeRange(
                            "sim_time",
                            start=rrb.TimeRangeBoundary.absolute(seconds=lo),
                            end=end,
                        ),
                        rrb.VisibleTimeRange(
                            "step",
                            start=rrb.TimeRangeBoundary.infinite(),
                            end=rrb.TimeRangeBoundary.infinite(),
                        ),
                    ],
                    axis_x=rrb.TimeAxis(
                        view_range=rr.TimeRange(
                            start=rrb.TimeRangeBoundary.absolute(seconds=lo), end=end
                        )
                    ),
                    plot_legend=rrb.PlotLegend(corner="RightBottom"),
                )
            if kind == "loop":
                (x, y) = LOOP_BOUNDS
                return rrb.Spatial2DView(
                    name=name,
                    origin=f"/{ents[0]}",
                    visual_bounds=rrb.VisualBounds2D(x_range=x, y_range=y),
                )
            if kind == "3d":
                return rrb.Spatial3DView(
                    name=name,
                    origin="/world",
                    eye_controls=self._camera,
                    line_grid=rrb.LineGrid3D(visible=True, spacing=0.1),
                )
            if kind == "image":
                return rrb.Spatial2DView(name=name, origin=f"/{ents[0]}")
            return rrb.TextDocumentView(name=name, origin=f"/{ents[0]}")

        tabs = []
        for title, views in spec["tabs"]:
            if title == "overview":
                side = [view(v) for v in views if v["kind"] in ("3d", "loop")]
                plots = [view(v) for v in views if v["kind"] == "timeseries"]
                lefts = [side[0]] if side and views[0]["kind"] == "3d" else []
                loops = side[len(lefts) :]
                if loops:
                    lefts.append(rrb.Tabs(*loops))
                body = rrb.Grid(*plots, grid_columns=3 if len(plots) > 4 else 2)
                tabs.append(
                    rrb.Horizontal(rrb.Vertical(*lefts), body, column_shares=[2, 5], name=title)
                    if lefts
                    else rrb.Vertical(body, name=title)
                )
            else:
                built = [view(v) for v in views]
                cols = 3 if len(built) > 4 else 2
                tabs.append(rrb.Grid(*built, grid_columns=min(cols, len(built)), name=title))
        return rrb.Blueprint(
            rrb.Tabs(*tabs, active_tab=0),
            rrb.TimePanel(state="collapsed", timeline=spec["timeline"], play_state="following"),
            rrb.BlueprintPanel(state="collapsed"),
            rrb.SelectionPanel(state="collapsed"),
        )

    # -- data ------------------------------------------------------------------------------------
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
        if len(chunk.time):
            self._t_end = float(chunk.time[-1])
        pose = chunk.values.get(POSE_GROUP)
        if pose is not None and pose.shape[1] and self._bodies:
            for i, body in enumerate(self._bodies):
                p = pose[:, 7 * i : 7 * i + 7]
                self.rec.send_columns(
                    f"world/{body}",
                    indexes=indexes,
                    columns=rr.Transform3D.columns(
                        translation=p[:, :3], quaternion=_xyzw(p[:, 3:])
                    ),
                )
        for path, (group, cols) in self._columns.items():
            values = chunk.values.get(group)
            if values is None or values.shape[1] == 0:
                continue
            self.rec.send_columns(
                path,
                indexes=indexes,
                columns=rr.Scalars.columns(scalars=np.ascontiguousarray(values[:, cols])),
            )

    def log_loops(self, traj) -> None:
        """Each :class:`Loop2D` as a static strip in a box with ticked, labelled axes (real
        units), and its current point on the timelines (the time cursor moves it)."""
        for lp in self.loops:
            if len(traj) < 2:
                continue
            stride = max(1, len(traj) // 20_000)  # enough points for a loop on screen
            x = np.asarray(traj.channel(*lp.x)[::stride])
            y = np.asarray(traj.channel(*lp.y)[::stride])
            frame = LoopFrame.around(x, y)
            entity = f"loops/{lp.name}"
            self.rec.log(
                entity,
                rr.LineStrips2D([frame.map(x, y)], radii=[0.004], colors=[[240, 190, 60]]),
                static=True,
            )
            self._log_axes(entity, frame, axis_label(*lp.x), axis_label(*lp.y))
            every = max(1, len(traj) // LOOP_CURSOR_POINTS)
            rows = np.arange(0, len(traj), every)
            cx = np.asarray(traj.channel(*lp.x))[rows]
            cy = np.asarray(traj.channel(*lp.y))[rows]
            self.rec.send_columns(
                f"{entity}/current",
                indexes=[
                    rr.TimeColumn("sim_time", duration=sim_time_ns(np.asarray(traj.time)[rows])),
                    rr.TimeColumn("step", sequence=np.asarray(traj.step)[rows]),
                ],
                columns=rr.Points2D.columns(positions=frame.map(cx, cy)),
            )
            self.rec.log(
                f"{entity}/current",
                rr.Points2D.from_fields(radii=[0.025], colors=[[230, 60, 60]]),
                static=True,
            )
            self._loops_logged.append(lp.name)

    def _log_axes(self, entity: str, frame: LoopFrame, xlabel: str, ylabel: str) -> None:
        grey, dim = [150, 150, 150], [70, 70, 70]
        box = [[0, 0], [LOOP_W, 0], [LOOP_W, -LOOP_H], [0, -LOOP_H], [0, 0]]
        self.rec.log(
            f"{entity}/axes/frame",
            rr.LineStrips2D([box], radii=[0.003], colors=[grey]),
            static=True,
        )
        xt, xd = nice_ticks(frame.x0, frame.x1)
        yt, yd = nice_ticks(frame.y0, frame.y1)
        px = frame.map(xt, np.full_like(xt, frame.y0))[:, 0]
        py = frame.map(np.full_like(yt, frame.x0), yt)[:, 1]
        grid = [[[X, 0], [X, -LOOP_H]] for X in px] + [[[0, Y], [LOOP_W, Y]] for Y in py]
        self.rec.log(
            f"{entity}/axes/grid", rr.LineStrips2D(grid, radii=[0.0015], colors=[dim]), static=True
        )
        ticks = [[[X, 0], [X, 0.025]] for X in px] + [[[0, Y], [-0.025, Y]] for Y in py]
        self.rec.log(
            f"{entity}/axes/ticks",
            rr.LineStrips2D(ticks, radii=[0.003], colors=[grey]),
            static=True,
        )
        self.rec.log(
            f"{entity}/axes/x_ticks",
            rr.Points2D(
                np.column_stack([px, np.full_like(px, 0.07)]),
                radii=[0.0],
                labels=[f"{v:.{xd}f}" for v in xt],
                show_labels=True,
                colors=[grey],
            ),
            static=True,
        )
        self.rec.log(
            f"{entity}/axes/y_ticks",
            rr.Points2D(
                np.column_stack([np.full_like(py, -0.2), py]),
                radii=[0.0],
                labels=[f"{v:.{yd}f}" for v in yt],
                show_labels=True,
                colors=[grey],
            ),
            static=True,
        )
        self.rec.log(
            f"{entity}/axes/labels",
            rr.Points2D(
                [[LOOP_W / 2, 0.16], [0.25, -LOOP_H - 0.1]],
                radii=[0.0],
                labels=[f"{xlabel} →", f"↑ {ylabel}"],
                show_labels=True,
                colors=[[220, 220, 220]],
            ),
            static=True,
        )

    def log_series(
        self, entity: str, names: tuple[str, ...], time: float, step: int, values: np.ndarray
    ) -> None:
        """One row of a series recorded outside the loop's groups (e.g. a viewer's push);
        its entity gets a plot of its own in the final blueprint."""
        if entity not in self.extra_series:
            self.extra_series[entity] = tuple(names)
            self.rec.log(entity, rr.SeriesLines(names=list(names)), static=True)
        self.rec.send_columns(
            entity,
            indexes=[
                rr.TimeColumn("sim_time", duration=sim_time_ns(np.array([time]))),
                rr.TimeColumn("step", sequence=np.array([step], dtype=np.int64)),
            ],
            columns=rr.Scalars.columns(scalars=np.asarray(values, dtype=float).reshape(1, -1)),
        )

    def log_static(self, entity: str, text: str) -> None:
        self.rec.log(entity, rr.TextDocument(text, media_type="text/plain"), static=True)

    def log_image(self, entity: str, png: Path) -> None:
        """Embed a static PNG figure (shown in the blueprint's ``figures`` tab)."""
        self.rec.log(entity, rr.EncodedImage(path=png), static=True)
        if entity.startswith("figures/"):
            self.figures.append(entity.split("/", 1)[1])

    @property
    def live_errors(self) -> list[str]:
        return self.rec.live_errors

    def close(self) -> None:
        """Send the final blueprint (figures, actual end time), flush and finalise the file;
        safe to call twice."""
        if not self._closed:
            self._closed = True
            spec = self.blueprint_spec()
            self.log_static(BLUEPRINT_ENTITY, json.dumps(spec, indent=1))
            self.rec.send_blueprint(self.blueprint())
            self.rec.close()


#: Series colours (matplotlib's tab10, distinct on the viewer's dark background).
PALETTE = (
    (31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189),
    (140, 86, 75), (227, 119, 194), (127, 127, 127), (188, 189, 34), (23, 190, 207),
)  # fmt: skip


def _series_colors(layout) -> dict[str, list[tuple[int, int, int]]]:
    """Each display entity's series colours: one running palette index over the plots, so
    that the series of one plot (at most ``MAX_SERIES`` < 10) and of neighbouring plots shown
    together in a paper figure differ."""
    out: dict[str, list[tuple[int, int, int]]] = {}
    k = 0
    for plot in layout.plots:
        for path in plot.entities:
            n = len(layout.entities[path][1])
            out[path] = [PALETTE[(k + i) % len(PALETTE)] for i in range(n)]
            k += n
    return out


def _camera(model):
    """A camera that frames the model's bodies: MuJoCo's own centre and extent of the model,
    seen from the front (−y; the joints turn about y) and a little above."""
    import rerun.blueprint as rrb

    center = np.asarray(model.stat.center, dtype=float)
    extent = float(model.stat.extent) or 1.0
    direction = np.array([0.25, -1.0, 0.35])
    eye = center + 1.1 * extent * direction / np.linalg.norm(direction)
    return rrb.EyeControls3D(position=eye, look_target=center, eye_up=[0.0, 0.0, 1.0])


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
    layout: dict[str, Any] | None = None
    names: dict[str, tuple[str, ...]] = {}
    parts: dict[str, list[tuple[np.ndarray, np.ndarray, np.ndarray]]] = {}
    for chunk in chunks:
        entity = chunk.entity_path.lstrip("/")
        rb = chunk.to_record_batch()
        cols = rb.schema.names
        if entity == "run/metadata" and "TextDocument:text" in cols:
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
