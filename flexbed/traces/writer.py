"""The trace writer: a run's chunks, loops, figures and texts into an ``.rrd`` file.

Entity paths are named after what is measured (see ``docs/trace-format.md``):

* ``run/metadata`` – static text: scenario, resolved parameters, seed, versions;
* ``<group>/<quantity>`` – the channels of each group of :class:`~flexbed.traces.recording.Recorder`
  (``plant/sensors``, ``plant/qpos``, ``plant/joint_torque``, ``controller/command``, …),
  split by physical quantity (:func:`flexbed.traces.channels.plan`: ``plant/sensors/angles``,
  ``plant/sensors/torques``, …), each a ``Scalars`` column with static ``SeriesLines`` named
  for what the channels are (``link angle q``);
* ``run/channels`` – static JSON: which channels of which group each such entity holds, so
  that :func:`flexbed.traces.reader.read_trace` returns the groups by their channel names.

Every chunk is sent with ``send_columns`` on two timelines: ``sim_time`` (exact integer
nanoseconds, rounded from the float time) and ``step`` (the physics step index).
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Any

import numpy as np

from flexbed.traces.blueprint import (
    BlueprintInputs,
    blueprint_spec,
    build_blueprint,
    transient_end,
)
from flexbed.traces.channels import COMMAND_GROUP, Layout, describe, plan
from flexbed.traces.colors import LIMIT_COLOR, TARGET_COLOR, series_colors
from flexbed.traces.geometry import camera, log_geometry, xyzw
from flexbed.traces.loops import log_loops
from flexbed.traces.recording import Chunk, Loop2D
from flexbed.traces.rrd import (
    APPLICATION_ID,
    BLUEPRINT_ENTITY,
    CHANNELS_ENTITY,
    ERROR_GROUP,
    MEASURED_GROUP,
    METADATA_ENTITY,
    POSE_GROUP,
    STATUS_ENTITY,
    SUMMARY_ENTITY,
    TIME_ENTITY,
    VERDICT_ENTITY,
    ColumnBatch,
    rr,
    time_indexes,
)
from flexbed.traces.verdict import Outcome, run_markdown, verdict_markdown
from flexbed.traces.viewer import Viewer, open_streams

__all__ = ["TraceWriter", "entity_leaf"]

#: A target curve is logged with at most about this many points (it is smooth).
TARGET_POINTS = 2000


#: Zoomed out, a plot pixel covers many samples: draw their min and max (true peaks), not
#: their average (Rerun's default, which understates a short peak).
AGGREGATION = "MinMax"
SENSOR_GROUP = "plant/sensors"


def _with_errors(layout: Layout, errors: Layout) -> Layout:
    """``layout`` plus the measured − true plots of ``errors`` (titled so)."""
    plots = tuple(
        dataclasses.replace(p, key=f"error_{p.key}", title=f"measured − true: {p.title}")
        for p in errors.plots
    )
    return Layout({**layout.entities, **errors.entities}, layout.plots + plots)


def entity_leaf(name: str) -> str:
    """A channel name as one entity path part (``end_effector[0]`` → ``end_effector_0``)."""
    return name.replace("[", "_").replace("]", "")


def _thinned(ref: np.ndarray) -> np.ndarray:
    """Rows of a target to log: both ends for a constant, else about TARGET_POINTS."""
    n = len(ref)
    if n < 3 or np.all(ref == ref[0]):
        return np.unique([0, n - 1])
    return np.unique(np.append(np.arange(0, n, max(1, n // TARGET_POINTS)), n - 1))


def pose_columns(bodies: tuple[str, ...], pose: np.ndarray):
    """``(world/<body>, Transform3D columns)`` of each body (7 columns per body in ``pose``:
    position, wxyz quaternion)."""
    for i, body in enumerate(bodies):
        p = pose[:, 7 * i : 7 * i + 7]
        yield (
            f"world/{body}",
            rr.Transform3D.columns(translation=p[:, :3], quaternion=xyzw(p[:, 3:])),
        )


class TraceWriter:
    """Streams a run's chunks into an ``.rrd`` file (and optional live viewers).

    Every channel group is displayed through the entities of :func:`flexbed.traces.channels.plan`
    (one per group and physical quantity, named series); ``run/channels`` records that layout
    so that :func:`~flexbed.traces.reader.read_trace` gives back the groups. The embedded
    blueprint (:meth:`blueprint_spec`) opens on ``sim_time`` with every plot spanning the run.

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
        # measured − true of every sensor the controller sees through a sensing layer
        seen, true = groups.get(MEASURED_GROUP, ()), groups.get(SENSOR_GROUP, ())
        both = tuple(n for n in seen if n in true)
        self._error_cols = (
            np.array([seen.index(n) for n in both], dtype=np.intp),
            np.array([true.index(n) for n in both], dtype=np.intp),
        )
        if both:
            self.layout = _with_errors(self.layout, plan({ERROR_GROUP: both}))
        self.figures: list[str] = []
        self.extra_series: dict[str, tuple[str, ...]] = {}  # entity -> names (log_series)
        self._loops_logged: list[str] = []
        self.overlays: dict[str, list[str]] = {}  # display entity -> target/limit entities
        self._verdict = False
        self._t_end: float | None = metadata.get("simulated_duration")
        self._camera = camera(model) if model is not None else None
        columns_of = {**groups, ERROR_GROUP: both}
        self._columns = {  # display entity -> (group, its columns, whether all in order)
            path: (g, cols, cols.tolist() == list(range(len(columns_of[g]))))
            for path, (g, names, _) in self.layout.entities.items()
            for cols in [np.array([columns_of[g].index(n) for n in names], dtype=np.intp)]
        }
        self._has_bodies = model is not None and POSE_GROUP in groups
        # The file gets its blueprint once, when it is closed (building and encoding one costs
        # as much as writing thousands of steps); a live viewer also gets it now.
        watched = viewer is not None and bool(viewer.spawn or viewer.connect or viewer.serve)
        self.rec = open_streams(primary, path, viewer, self.blueprint() if watched else None)
        self.rec.log(
            METADATA_ENTITY,
            rr.TextDocument(
                json.dumps(metadata, indent=2, sort_keys=True, default=str, ensure_ascii=False),
                media_type="text/plain",
            ),
            static=True,
        )
        channels = {
            path: {"group": g, "names": list(names)}
            for path, (g, names, _) in self.layout.entities.items()
            if g != ERROR_GROUP
        }
        self.rec.log(
            CHANNELS_ENTITY,
            rr.TextDocument(
                json.dumps({"entities": channels, "groups": groups}, indent=1, ensure_ascii=False)
            ),
            static=True,
        )
        self.rec.log(TIME_ENTITY, rr.SeriesLines(names=["t"]), static=True)
        colors = series_colors(self.layout)
        for path, (_, _, labels) in self.layout.entities.items():
            self.rec.log(
                path,
                rr.SeriesLines(
                    names=list(labels), colors=colors[path], aggregation_policy=AGGREGATION
                ),
                static=True,
            )
        self._bodies: tuple[str, ...] = ()
        if self._has_bodies:
            self._bodies = log_geometry(self.rec, model)
        self._closed = False

    # -- the blueprint ---------------------------------------------------------------------------
    def transient(self) -> float | None:
        """End of the zoomed 'transient' tab [s]: the first second, or half a shorter run."""
        return transient_end(self._t_end)

    def _inputs(self) -> BlueprintInputs:
        return BlueprintInputs(
            layout=self.layout,
            scenario=self.scenario,
            loops=tuple(lp.name for lp in self.loops),
            figures=tuple(self.figures),
            extra_series=tuple(self.extra_series),
            has_bodies=self._has_bodies,
            t_end=self._t_end,
            overlays={e: tuple(v) for e, v in self.overlays.items()},
            verdict=self._verdict,
        )

    def blueprint_spec(self) -> dict[str, Any]:
        """The layout as plain data (:func:`flexbed.traces.blueprint.blueprint_spec`)."""
        return blueprint_spec(self._inputs())

    def blueprint(self):
        return build_blueprint(self.blueprint_spec(), self._camera)

    # -- data ------------------------------------------------------------------------------------
    def send(self, chunk: Chunk) -> None:
        """One recorded chunk: every entity's columns in one record batch (one call into
        Rerun; :class:`~flexbed.traces.rrd.ColumnBatch`)."""
        batch = ColumnBatch(chunk.time, chunk.step)
        # The float time itself, so that replay feeds controllers the exact t_k.
        batch.scalars(TIME_ENTITY, np.asarray(chunk.time).reshape(-1, 1))
        if len(chunk.time):
            self._t_end = float(chunk.time[-1])
        pose = chunk.values.get(POSE_GROUP)
        if pose is not None and pose.shape[1] and self._bodies:
            for entity, columns in pose_columns(self._bodies, pose):
                batch.columns(entity, columns)
        groups = chunk.values
        seen, true = chunk.values.get(MEASURED_GROUP), chunk.values.get(SENSOR_GROUP)
        if len(self._error_cols[0]) and seen is not None and true is not None:
            im, it = self._error_cols
            groups = {**chunk.values, ERROR_GROUP: seen[:, im] - true[:, it]}
        for path, (group, cols, whole) in self._columns.items():
            values = groups.get(group)
            if values is None or values.shape[1] == 0:
                continue
            batch.scalars(path, values if whole else values[:, cols])
        batch.send(self.rec)

    def log_loops(self, traj) -> None:
        """Each :class:`Loop2D` as a static strip in a box with ticked, labelled axes (real
        units), and its current point on the timelines (the time cursor moves it)."""
        self._loops_logged += log_loops(self.rec, self.loops, traj)

    def log_outcome(self, outcome: Outcome, traj, info: dict[str, Any]) -> None:
        """The verdict panel (``run/verdict``), the run's text (``run/summary``), its status
        (``run/status``), and the targets and actuator limits of ``outcome`` as lines in the
        views of the channels they belong to."""
        self.log_static(
            STATUS_ENTITY, json.dumps({"status": outcome.status, "error": outcome.error})
        )
        self.log_markdown(VERDICT_ENTITY, verdict_markdown(outcome, traj))
        self.log_markdown(SUMMARY_ENTITY, run_markdown(info))
        self._verdict = True
        if not len(traj):
            return
        t = np.asarray(traj.time)
        step = np.asarray(traj.step)
        for (group, name), ref in outcome.targets.items():
            try:
                shown = self.layout.entity_of(group, name)
            except KeyError:
                continue
            entity = f"targets/{group}/{entity_leaf(name)}"
            ref = np.asarray(ref, dtype=float)
            rows = _thinned(ref)
            label = f"target of {describe(group, name).label}"
            self.rec.log(
                entity,
                rr.SeriesLines(
                    names=[label],
                    colors=[TARGET_COLOR],
                    widths=[1.0],
                    aggregation_policy=AGGREGATION,
                ),
                static=True,
            )
            self.rec.send_columns(
                entity,
                indexes=time_indexes(t[rows], step[rows]),
                columns=rr.Scalars.columns(scalars=ref[rows].reshape(-1, 1)),
            )
            self.overlays.setdefault(shown, []).append(entity)
        ends = np.array([0, len(t) - 1])
        for actuator, (lo, hi) in outcome.limits.items():
            try:
                shown = self.layout.entity_of(COMMAND_GROUP, actuator)
            except KeyError:
                continue
            sides = [(v, s) for v, s in ((hi, "max"), (lo, "min")) if np.isfinite(v)]
            self._log_limit_lines(
                f"limits/{entity_leaf(actuator)}", shown, f"{actuator} limit", sides,
                t[ends], step[ends],
            )  # fmt: skip
        self._log_torque_limits(outcome, t[ends], step[ends])

    def _log_limit_lines(
        self, entity: str, shown: str, label: str, sides: list, t: np.ndarray, step: np.ndarray
    ) -> None:
        """Constant limit lines ``sides`` = [(value, "max"|"min")] over ``t``, overlaid on the
        view of entity ``shown``, under one name (one legend entry): ``label ±v`` for a
        symmetric pair, ``label [lo, hi]`` otherwise, ``label (max) v`` for one side."""
        self.rec.log(
            entity,
            rr.SeriesLines(
                names=[limit_name(label, sides)] * len(sides),
                colors=[LIMIT_COLOR] * len(sides),
                widths=[1.5] * len(sides),
                aggregation_policy=AGGREGATION,
            ),
            static=True,
        )
        self.rec.send_columns(
            entity,
            indexes=time_indexes(t, step),
            columns=rr.Scalars.columns(scalars=np.tile([v for v, _ in sides], (2, 1))),
        )
        self.overlays.setdefault(shown, []).append(entity)

    def _log_torque_limits(self, outcome: Outcome, t: np.ndarray, step: np.ndarray) -> None:
        """A command limit in torque at the gear output (limit × ``torque_per_command``) in
        the view of the channel recording the delivered torque (a robot's gear)."""
        for actuator, (group, name) in outcome.delivered_torque.items():
            per = outcome.torque_per_command.get(actuator)
            if actuator not in outcome.limits or per is None:
                continue
            try:
                shown = self.layout.entity_of(group, name)
            except KeyError:
                continue
            lo, hi = outcome.limits[actuator]
            sides = [(v * per, s) for v, s in ((hi, "max"), (lo, "min")) if np.isfinite(v)]
            self._log_limit_lines(
                f"limits/{entity_leaf(actuator)}_torque", shown,
                f"{actuator} limit × gear·gain", sides, t, step,
            )  # fmt: skip

    def log_markdown(self, entity: str, text: str) -> None:
        self.rec.log(entity, rr.TextDocument(text, media_type="text/markdown"), static=True)

    def log_series(
        self, entity: str, names: tuple[str, ...], time: float, step: int, values: np.ndarray
    ) -> None:
        """One row of a series recorded outside the loop's groups (e.g. a viewer's push);
        its entity gets a plot of its own in the final blueprint."""
        if entity not in self.extra_series:
            self.extra_series[entity] = tuple(names)
            self.rec.log(
                entity,
                rr.SeriesLines(names=list(names), aggregation_policy=AGGREGATION),
                static=True,
            )
        self.rec.send_columns(
            entity,
            indexes=time_indexes(np.array([time]), np.array([step])),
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


def limit_name(label: str, sides: list[tuple[float, str]]) -> str:
    """The legend name of a limit's lines (Rerun shows one entry for lines of one name)."""
    values = dict((s, v) for v, s in sides)
    if set(values) == {"max", "min"}:
        lo, hi = values["min"], values["max"]
        return f"{label} ±{hi:.4g}" if lo == -hi else f"{label} [{lo:.4g}, {hi:.4g}]"
    (v, s), = sides
    return f"{label} ({s}) {v:.4g}"
