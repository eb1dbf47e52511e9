"""Run a registered scenario headless and write its run directory.

A run directory holds:

* ``run.json`` – scenario, resolved parameters, seed, versions, status (``ok``, ``diverged``,
  ``interrupted``, ``failed``) and, if it stopped early, where (``stopped_at_time``);
* ``metrics.json`` – a flat JSON object of named numbers (``null`` where undefined),
  written for a completed run;
* ``trace.rrd`` – every recorded signal (see :mod:`flexbed.trace`); always a valid, closed
  recording, also when the run stops part-way.
"""

from __future__ import annotations

import dataclasses
import json
import math
import platform
import shutil
import subprocess
import time
from collections.abc import Callable, Mapping
from contextlib import nullcontext
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from . import __version__, scenarios
from .backends import BACKENDS, DEFAULT_BACKEND, select_loop
from .errors import DivergenceError, FlexbedError, OverrideError
from .overrides import apply_overrides
from .plugins import split_plugin, with_plugin
from .recording import Trajectory
from .scenarios import Metrics
from .sensing import check_backend

__all__ = ["Evaluation", "RunResult", "evaluate", "resolve", "run_scenario", "versions"]


class OutputDirError(FlexbedError, OSError):
    """The output directory cannot be created or written."""


@dataclass(frozen=True)
class RunResult:
    out_dir: Path
    status: str
    metrics: Metrics | None
    trajectory: Trajectory
    error: str | None = None
    viewer_error: str | None = None


def versions() -> dict[str, str]:
    import rerun

    out = {
        "flexbed": __version__,
        "mujoco": mujoco.__version__,
        "rerun-sdk": rerun.__version__,
        "numpy": np.__version__,
        "python": platform.python_version(),
    }
    try:
        rev = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"],
            cwd=Path(__file__).resolve().parent,
            capture_output=True,
            text=True,
            timeout=5,
            check=False,
        )
        if rev.returncode == 0:
            out["git"] = rev.stdout.strip()
    except (OSError, subprocess.SubprocessError):
        pass
    return out


def split_backend(overrides: Mapping[str, str] | None) -> tuple[str, dict[str, str]]:
    """``backend=auto|python|hybrid|compiled`` is a run option, not a scenario parameter
    (:mod:`flexbed.backends`)."""
    rest = dict(overrides or {})
    backend = rest.pop("backend", DEFAULT_BACKEND)
    if backend not in BACKENDS:
        raise OverrideError(f"bad value backend={backend!r}; choose one of {', '.join(BACKENDS)}")
    return backend, rest


def active_loop(loop, backend: str):
    """The loop to run under ``backend`` (see :func:`flexbed.backends.select_loop`)."""
    return select_loop(loop, backend)[0]


def resolve(name: str, overrides: Mapping[str, str] | None = None, duration: float | None = None):
    """The scenario and its validated parameters after overrides (and ``--duration``)."""
    scenario = scenarios.get(name)
    _, overrides = split_backend(overrides)
    _, overrides = split_plugin(overrides)
    params = apply_overrides(scenario.defaults, dict(overrides or {}))
    if duration is not None:
        params = dataclasses.replace(params, duration=duration)
    return scenario, params


def prepare_out_dir(out_dir: Path) -> None:
    """Create ``out_dir`` and check it is writable (:class:`OutputDirError` otherwise)."""
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        probe = out_dir / ".write-test"
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        raise OutputDirError(
            f"cannot write to output directory {out_dir}: {exc.strerror or exc}; "
            "choose another --out"
        ) from None


def _json_number(v: Any) -> Any:
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def run_scenario(
    name: str,
    overrides: Mapping[str, str] | None = None,
    *,
    seed: int = 0,
    out_dir: str | Path | None = None,
    duration: float | None = None,
    progress: Callable[[float, float], None] | None = None,
    recording: Any = None,
    chunk_size: int = 10_000,
    viewer: Any = None,
    spill_bytes: int = 256 * 2**20,
    live: Any = None,
) -> RunResult:
    """Run ``name`` with ``overrides``; write ``out_dir`` (default ``runs/<name>-<time>``).

    ``live`` (a :class:`flexbed.live_viewer.LiveViewer`) shows the run in MuJoCo's viewer,
    paced to real time, and records the viewer's pushes in the trace.

    A run whose record would exceed ``spill_bytes`` keeps it in memory-mapped files under
    ``out_dir/.trajectory`` (removed at the end) instead of in memory.

    Raises :class:`FlexbedError` subclasses for bad input before anything runs. A run that
    fails part-way (divergence, Ctrl-C, an exception from a callback) still closes a valid
    trace, records its status in ``run.json``, and re-raises.
    """
    from .trace import TraceWriter

    backend, _ = split_backend(overrides)
    scenario, params = resolve(name, overrides, duration)
    out = (
        Path(out_dir)
        if out_dir is not None
        else Path("runs") / f"{name}-{time.strftime('%Y%m%d-%H%M%S')}"
    )
    scenario, plugin = with_plugin(scenario, split_plugin(overrides)[0])
    setup = scenario.build(params, seed)
    loop = setup.loop
    plant = setup.plant
    backend = check_backend(loop, backend)
    active, backend = select_loop(loop, backend)  # an unsupported part is bad input: no files
    prepare_out_dir(out)
    dt = plant.model.opt.timestep
    n_steps = max(1, round(setup.duration / dt))
    info: dict[str, Any] = {
        "scenario": name,
        "description": scenario.description,
        "parameters": dataclasses.asdict(params),
        "laws": [cj.law.describe() for cj in plant.joints],
        "controller": type(loop.controller).__name__,
        **({"controller_plugin": plugin.describe()} if plugin else {}),
        "seed": seed,
        "backend": backend,
        "steps": n_steps,
        "dt": dt,
        "simulated_duration": n_steps * dt,  # the duration rounded to whole steps
        "versions": versions(),
    }
    width = sum(len(v) for v in loop.channel_groups().values()) + 2
    spill = out / ".trajectory" if (n_steps + 1) * width * 8 > spill_bytes else None
    recorder = loop.new_recorder(chunk_size=chunk_size, spill_dir=spill)
    writer = TraceWriter(
        out / "trace.rrd" if recording is None else None,
        recorder.all_groups,
        info,
        recording=recording,
        model=plant.model,
        loops=setup.loops,
        viewer=viewer,
    )
    recorder.sink = writer.send
    status, error = "ok", None
    tick = None if progress is None else (lambda k: progress(k * dt, n_steps * dt))

    def finish(traj: Trajectory) -> None:
        writer.log_loops(traj)
        info["status"] = status
        if error is not None:
            info["error"] = error
            info["stopped_at_time"] = float(traj.time[-1]) if len(traj) else 0.0
            info["stopped_at_step"] = int(traj.step[-1]) if len(traj) else 0
        writer.log_static("run/status", json.dumps({"status": status, "error": error}))
        writer.close()
        if writer.live_errors:
            info["viewer_error"] = writer.live_errors[0]
        (out / "run.json").write_text(json.dumps(info, indent=2, default=str) + "\n")
        if spill is not None:  # the mapped arrays stay readable until released
            shutil.rmtree(spill, ignore_errors=True)

    session = nullcontext(tick) if live is None else live.session(active, writer, tick, plant)
    try:
        with active.callback_installed(), session as paced:
            active.start()
            active.run(n_steps, recorder, paced)
        traj = recorder.trajectory()
        metrics = {k: _json_number(v) for k, v in setup.metrics(traj).items()}
        figures = setup.figures(traj, out) if setup.figures is not None else []
        for path in figures:
            writer.log_image(f"figures/{Path(path).stem}", Path(path))
        (out / "metrics.json").write_text(json.dumps(metrics, indent=2) + "\n")
    except BaseException as exc:
        if isinstance(exc, DivergenceError):
            status, error = "diverged", str(exc)
        elif isinstance(exc, KeyboardInterrupt):
            status, error = "interrupted", "interrupted by the user (Ctrl-C)"
        else:
            status, error = "failed", f"{type(exc).__name__}: {exc}"
        finish(recorder.trajectory())
        raise
    finish(traj)
    return RunResult(out, status, metrics, traj, error, info.get("viewer_error"))


@dataclass(frozen=True)
class Evaluation:
    """Outcome of a run without files: ``status`` is ``ok``, ``diverged`` or ``failed``."""

    status: str
    metrics: Metrics
    error: str | None
    parameters: dict[str, Any]
    trajectory: Trajectory | None = None


def evaluate(
    name: str,
    overrides: Mapping[str, str] | None = None,
    *,
    seed: int = 0,
    duration: float | None = None,
) -> Evaluation:
    """Run ``name`` in memory (no trace, no files) and score it; for campaigns.

    Bad input raises as in :func:`run_scenario`; a simulation that diverges or raises inside
    the loop is reported in the result instead, with the metrics of the part that ran.
    """
    backend, _ = split_backend(overrides)
    scenario, params = resolve(name, overrides, duration)
    scenario, _ = with_plugin(scenario, split_plugin(overrides)[0])
    setup = scenario.build(params, seed)
    loop, plant = setup.loop, setup.plant
    backend = check_backend(loop, backend)
    active, backend = select_loop(loop, backend)  # an unsupported part is bad input, raised
    n_steps = max(1, round(setup.duration / plant.model.opt.timestep))
    recorder = loop.new_recorder()
    status, error = "ok", None
    try:
        with active.callback_installed():
            active.start()
            active.run(n_steps, recorder)
    except DivergenceError as exc:
        status, error = "diverged", str(exc)
    except Exception as exc:
        status, error = "failed", f"{type(exc).__name__}: {exc}"
    traj = recorder.trajectory()
    try:
        metrics = {k: _json_number(v) for k, v in setup.metrics(traj).items()} if len(traj) else {}
    except Exception as exc:  # metrics of a partial run may be undefined
        metrics = {}
        error = error or f"metrics failed: {type(exc).__name__}: {exc}"
    return Evaluation(status, metrics, error, dataclasses.asdict(params), traj)
