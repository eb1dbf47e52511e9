"""``flexbed run NAME --viewer``: watch the closed loop in MuJoCo's own interactive viewer.

The viewer (:func:`mujoco.viewer.launch_passive`) shows the plant's own ``mjData`` while the
run advances it: the loop is not changed, only paced. Every ``frame`` of wall time the run
pauses, syncs the viewer and sleeps until the simulated time has caught up with
``slowdown × wall time`` (``slowdown = 1``: real time; a run whose steps cost more than real
time just runs as fast as it can and says so at the end). The compiled and hybrid backends
advance in recorded chunks and report progress once per chunk, so the run records in chunks
of one frame (:meth:`LiveViewer.chunk_rows`): every backend updates the picture every frame.

The run starts once the window shows the initial state (synced, then
:data:`READY_FRAMES` frames of the viewer's refresh rate), a floor is drawn under the model
(:func:`floor_height`; the model itself is not changed), and at the end the window stays open
until it is closed (``keep_open = inf``; ``--viewer-exit`` closes it at once).

A mouse perturbation in the viewer (double-click a body, Ctrl + right/left drag) is applied by
``sync`` as an external force ``mjData.xfrc_applied`` on that body, which the next physics
steps integrate like any other force, and it stays constant until the next sync. The trace
records it under ``plant/external_force/<body>`` (force [N] and torque [N·m] at the body's
centre of mass) at the step it took effect and whenever it changes, so that a replay knows
the run was pushed.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["FORCE_NAMES", "READY_FRAMES", "LiveViewer", "ViewerUnavailable", "floor_height"]

#: Frames the viewer draws the synced initial state before the run starts.
READY_FRAMES = 3
#: The floor: grey, a grid of 0.1 m, this far below the lowest geom [m].
FLOOR_RGBA = (0.35, 0.35, 0.38, 1.0)
FLOOR_GAP = 0.02


def floor_height(model, data) -> float:
    """z [m] of a floor just under the model at its current pose: the lowest point of every
    geom's bounding sphere, minus :data:`FLOOR_GAP` (a model's own plane is the floor)."""
    import mujoco

    planes = [
        float(data.geom_xpos[g, 2])
        for g in range(model.ngeom)
        if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_PLANE
    ]
    if planes:
        return min(planes)
    solid = [g for g in range(model.ngeom) if model.geom_type[g] != mujoco.mjtGeom.mjGEOM_PLANE]
    if not solid:
        return 0.0
    low = min(float(data.geom_xpos[g, 2] - model.geom_rbound[g]) for g in solid)
    return low - FLOOR_GAP

#: Channel names of one body's external force.
FORCE_NAMES = ("force x", "force y", "force z", "torque x", "torque y", "torque z")


class ViewerUnavailable(RuntimeError):
    """No window can be opened (no display, or no OpenGL)."""


@dataclass
class LiveViewer:
    """Options of ``--viewer``: ``slowdown`` (simulated time runs ``1/slowdown`` as fast as
    wall time), ``frame`` [s] of wall time between viewer syncs, ``keep_open`` [s] the window
    stays after the run (``inf``: until it is closed; 0: closes at once)."""

    slowdown: float = 1.0
    frame: float = 1.0 / 60.0
    keep_open: float = math.inf
    #: set after a session: the wall-clock factor achieved (sim time / wall time)
    achieved: float | None = None
    #: set after a session: how many changes of an external force were recorded
    pushes: int = 0
    #: set when no viewer could be opened (the run then carried on headless)
    error: str | None = None

    def __post_init__(self) -> None:
        if not (self.slowdown > 0 and np.isfinite(self.slowdown)):
            raise ValueError(f"need a slow-motion factor > 0, got {self.slowdown}")

    def chunk_rows(self, dt: float) -> int:
        """Physics steps per frame of wall time at this pace: the recorder's chunk size for
        a run watched live (a chunked backend reports progress once per chunk)."""
        return max(1, round(self.frame / self.slowdown / dt))

    def _status(self, t: float) -> str:
        pace = "real time" if self.slowdown == 1 else f"{self.slowdown:g}x slower than real time"
        return f"{t:.3f} s\n{pace}\nCtrl + right-drag a body ({self.pushes} recorded)"

    @staticmethod
    def _open(plant):
        from flexbed.traces.trace import has_display

        if not has_display():
            raise ViewerUnavailable("no display (DISPLAY/WAYLAND_DISPLAY unset)")
        import mujoco.viewer

        m = plant.model
        try:  # the panels stay hidden (Tab / Shift+Tab show them): the bodies get the window
            handle = mujoco.viewer.launch_passive(
                m, plant.data, show_left_ui=False, show_right_ui=False
            )
        except Exception as exc:  # GLFW/OpenGL missing
            raise ViewerUnavailable(str(exc).splitlines()[0] if str(exc) else repr(exc)) from None
        with handle.lock():  # framed on the model, seen from the front (the joints turn about y)
            handle.cam.lookat[:] = m.stat.center
            handle.cam.distance = 1.6 * float(m.stat.extent)
            handle.cam.azimuth, handle.cam.elevation = 90.0, -15.0
            _add_floor(handle.user_scn, floor_height(m, plant.data), float(m.stat.extent))
            handle.sync()  # the initial state, not "LOADING…", is what the window first shows
        sim = handle._get_sim()
        rate = float(getattr(sim, "refresh_rate", 0) or 60)
        time.sleep(READY_FRAMES / rate)  # drawn before the run starts
        return handle

    @contextmanager
    def session(
        self, loop: Any, writer: Any, tick: Callable[[int], None] | None, plant: Any = None
    ) -> Iterator[Callable[[int], None]]:
        """Open the viewer on ``plant`` (default ``loop.plant``; ``loop`` is the Python or the
        compiled loop that runs) and yield the progress callback that paces the
        run, syncs the viewer and records its perturbations in ``writer``; the viewer closes
        on exit. When no window can be opened it sets :attr:`error` and yields ``tick``: the
        run carries on headless."""
        plant = plant if plant is not None else loop.plant
        try:
            handle = self._open(plant)
        except ViewerUnavailable as exc:
            self.error = f"{exc}; running headless"
            yield tick or (lambda k: None)
            return
        import mujoco

        model, data = plant.model, plant.data
        dt = model.opt.timestep
        bodies = [
            mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b) or f"body{b}"
            for b in range(model.nbody)
        ]
        steps_per_frame = self.chunk_rows(dt)
        old_every = getattr(loop, "progress_every", None)
        if old_every is not None:
            loop.progress_every = steps_per_frame
        last = np.zeros_like(data.xfrc_applied)
        t0_wall, t0_sim = time.perf_counter(), float(data.time)
        shown = [-1.0]  # wall time of the last status text

        def record(step: int) -> None:
            xfrc = data.xfrc_applied
            changed = np.flatnonzero(np.any(xfrc != last, axis=1))
            for b in changed:
                writer.log_series(
                    f"plant/external_force/{bodies[b]}",
                    FORCE_NAMES,
                    float(data.time),
                    step,
                    xfrc[b].copy(),
                )
                self.pushes += 1
            last[:] = xfrc

        def on_tick(k: int) -> None:
            step = round(data.time / dt)
            if handle.is_running():
                now = time.perf_counter()
                if now >= shown[0] + 0.25:  # set_texts waits for the viewer's lock: 4 Hz
                    handle.set_texts((None, None, "t\npace\npush", self._status(data.time)))
                    shown[0] = now
                with handle.lock():
                    handle.sync()  # applies the mouse perturbation to xfrc_applied
                record(step)
                ahead = (data.time - t0_sim) * self.slowdown - (time.perf_counter() - t0_wall)
                if ahead > 0:
                    time.sleep(ahead)
            if tick is not None:
                tick(k)

        try:
            yield on_tick
        finally:
            wall = time.perf_counter() - t0_wall
            self.achieved = (float(data.time) - t0_sim) / wall if wall > 0 else None
            if old_every is not None:
                loop.progress_every = old_every
            if self.keep_open > 0 and handle.is_running():
                with handle.lock():
                    handle.sync()
                if math.isinf(self.keep_open):
                    print("viewer: the run has ended; close the window to exit "
                          "(--viewer-exit closes it at once)", file=sys.stderr)  # fmt: skip
                end = time.perf_counter() + self.keep_open
                while handle.is_running() and time.perf_counter() < end:
                    time.sleep(0.05)
            handle.close()
            end = time.perf_counter() + 5.0  # let the render thread finish before going on
            while handle.is_running() and time.perf_counter() < end:
                time.sleep(0.02)


def _add_floor(scn, z: float, extent: float) -> None:
    """A grey plane at height ``z`` in the viewer's own scene ``scn`` (``user_scn``), a grid
    of 0.1 m, wide enough for the model (``extent`` [m])."""
    import mujoco

    if scn.ngeom >= scn.maxgeom:
        return
    half = max(1.0, 3.0 * extent)
    mujoco.mjv_initGeom(
        scn.geoms[scn.ngeom],
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=np.array([half, half, 0.1]),
        pos=np.array([0.0, 0.0, z]),
        mat=np.eye(3).ravel(),
        rgba=np.array(FLOOR_RGBA, dtype=np.float32),
    )
    scn.ngeom += 1
