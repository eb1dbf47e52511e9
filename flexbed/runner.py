"""Run a registered scenario headless and write its run directory.

A run directory holds:

* ``run.json`` – scenario, resolved parameters, seed, versions, status (``ok``, ``diverged``,
  ``interrupted``, ``failed``), the run's ``notes`` (did not settle, saturated: the lines
  ``flexbed run`` prints and the verdict panel shows) and, if it stopped early, where
  (``stopped_at_time``);
* ``metrics.json`` – a flat JSON object of named numbers (``null`` where undefined),
  written for a completed run;
* ``trace.rrd`` – every recorded signal (see :mod:`flexbed.traces.trace`); always a valid, closed
  recording, also when the run stops part-way.

Failure paths (see docs/errors.md): the work is bounded before anything runs
(:mod:`flexbed.limits`), the directory is locked and never reused silently
(:mod:`flexbed.traces.rundir`), MuJoCo warnings fail the run (:mod:`flexbed.sim.mjwarnings`), numpy
``RuntimeWarning`` inside the loop or the metrics is an error, and a signal is turned into
``status: interrupted`` with the real step count.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import math
import platform
import shutil
import subprocess
import time
import warnings
from collections.abc import Callable, Mapping
from contextlib import nullcontext
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from flexbed import __version__, signals
from flexbed.deprecation import deprecated_alias, renamed
from flexbed.errors import (
    DivergenceError,
    Interrupted,
    ModelCompileError,
    SimulationError,
    exit_request,
    one_line,
)
from flexbed.limits import (
    MAX_STEPS,
    MAX_TRACE_BYTES,
    check_derived,
    check_inertia,
    check_seed,
    check_work,
    duration_note,
)
from flexbed.plugins import with_plugin
from flexbed.resolve import resolve, split_backend, split_plugin
from flexbed.scenarios import Metrics
from flexbed.sim.backends import select_loop
from flexbed.sim.mjwarnings import raise_on_warnings
from flexbed.sim.sensing import check_backend
from flexbed.sim.timing import timing_info
from flexbed.traces.recording import Trajectory
from flexbed.traces.rundir import (
    claim_run_dir,
    make_dir,
    refuse_used,
    remove_if_empty,
    write_atomic,
    write_json_atomic,
)

__all__ = ["Evaluation", "RunResult", "evaluate", "resolve", "run_scenario", "versions"]


@dataclass(frozen=True)
class RunResult:
    out: Path
    status: str
    metrics: Metrics | None
    trajectory: Trajectory
    error: str | None = None
    viewer_error: str | None = None
    note: str | None = None  # e.g. the duration rounded to whole steps

    out_dir = deprecated_alias("out", "out_dir")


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


def active_loop(loop, backend: str):
    """The loop to run under ``backend`` (see :func:`flexbed.sim.backends.select_loop`)."""
    return select_loop(loop, backend)[0]


def prepare_out_dir(out_dir: Path) -> None:
    """Create ``out_dir`` and check it is writable (:class:`OutputDirError` otherwise)."""
    make_dir(out_dir)


def build(
    scenario,
    params,
    seed: int,
    overrides: Mapping[str, str] | None = None,
    max_steps: int | None = MAX_STEPS,
):
    """``scenario.build(params, seed)``, with its failures as one-line bad input
    (:class:`ModelCompileError`): MuJoCo's compile errors and warnings, and arithmetic errors
    or numpy warnings while deriving the model and controller from the parameters."""
    check_seed(seed)
    if hasattr(params, "duration") and hasattr(params, "dt"):  # building may tabulate the run
        check_work(float(params.duration), float(params.dt), max_steps=max_steps)
        check_derived(params)
    given = ", ".join(f"{k}={v}" for k, v in (overrides or {}).items()) or "the defaults"
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error", RuntimeWarning)  # numpy overflow while deriving
            warnings.simplefilter("error", UserWarning)  # MuJoCo's compile-time warnings
            setup = scenario.build(params, seed)
        setup.loop.record_every = getattr(params, "record_every", 1)  # flexbed.sim.timing
        check_inertia(setup.plant.model, scenario.name, given)
        return setup
    except ValueError as exc:
        text = str(exc)
        if not text.startswith("Error"):
            raise
        reason = one_line(text).removeprefix("Error: ")
        raise ModelCompileError(
            f"MuJoCo cannot compile {scenario.name} with {given} ({reason}); "
            "check the --set values (see flexbed params)"
        ) from None
    except (ArithmeticError, RuntimeWarning, UserWarning) as exc:
        raise ModelCompileError(
            f"{scenario.name} cannot be built with {given} ({type(exc).__name__}: "
            f"{one_line(exc)}); choose values of a physical magnitude (see flexbed params)"
        ) from None


def _default_out(name: str) -> Path:
    """``runs/<name>-<time>``, with ``-2``, ``-3``, ... if that is taken (same second)."""
    base = Path("runs") / f"{name}-{time.strftime('%Y%m%d-%H%M%S')}"
    out, n = base, 1
    while out.exists():
        n += 1
        out = base.with_name(f"{base.name}-{n}")
    return out


def _checked_tick(plant, progress, n_steps: int):
    """The loops' progress hook: check MuJoCo's warning counters, then report progress."""
    dt = plant.model.opt.timestep

    def tick(k: int) -> None:
        signals.check()
        raise_on_warnings(plant.model, plant.data, plant.warnings)
        if progress is not None:
            progress(k * dt, n_steps * dt)

    return tick


def require_finite(traj: Trajectory) -> None:
    """Raise :class:`DivergenceError` at the first recorded row holding NaN or Inf in any
    channel (a controller's or observer's internals can blow up while its command stays
    finite)."""
    first, where = None, ""
    for group, values in traj.values.items():
        bad = ~np.isfinite(values)
        if bad.any():
            row = int(np.argmax(bad.any(axis=1)))
            if first is None or row < first:
                col = int(np.argmax(bad[row]))
                first, where = row, f"{group}/{traj.groups[group][col]}"
    if first is not None:
        t, k = float(traj.time[first]), int(traj.step[first])
        raise DivergenceError(
            f"non-finite value in {where} at t={t:.6g} s (step {k}): reduce dt or the gains, "
            "or check the parameters",
            time=t,
            step=k,
        )


def _stopped(exc: BaseException) -> tuple[str, str]:
    """``(status, error)`` for an exception that ended a run."""
    exc = signals.interrupt_in(exc) or exc
    if isinstance(exc, KeyboardInterrupt):
        signals.acknowledge()
    if isinstance(exc, SimulationError):
        return exc.status, str(exc)
    if isinstance(exc, KeyboardInterrupt):
        name = exc.signame if isinstance(exc, Interrupted) else "SIGINT"
        return "interrupted", f"interrupted by {name}"
    if isinstance(exc, SystemExit):
        return "failed", exit_request(exc)
    if isinstance(exc, OSError) and exc.filename:
        return "failed", f"cannot write {exc.filename}: {exc.strerror or exc}"
    if isinstance(exc, (RuntimeWarning, ArithmeticError)):
        return "failed", (
            f"numerical error in the simulation ({type(exc).__name__}: {one_line(exc)}): "
            "reduce the gains or parameters, or dt"
        )
    text = f"{type(exc).__name__}: {one_line(exc)}"
    if isinstance(exc, TypeError) and "NoneType" in str(exc):
        text += " (does a controller's step return None? it must return ControlStep(u, state, "
        text += "internals))"
    return "failed", text


def _json_number(v: Any) -> Any:
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


@renamed(name="scenario", out_dir="out")
def run_scenario(
    scenario: str,
    overrides: Mapping[str, str] | None = None,
    *,
    seed: int = 0,
    out: str | Path | None = None,
    duration: float | None = None,
    progress: Callable[[float, float], None] | None = None,
    recording: Any = None,
    chunk_size: int = 10_000,
    viewer: Any = None,
    spill_bytes: int = 256 * 2**20,
    overwrite: bool = False,
    max_steps: int | None = MAX_STEPS,
    max_trace_bytes: int | None = MAX_TRACE_BYTES,
    live: Any = None,
) -> RunResult:
    """Run ``scenario`` with ``overrides``; write the directory ``out`` (default
    ``runs/<scenario>-<time>``; ``name=`` and ``out_dir=`` are deprecated aliases).

    ``live`` (a :class:`flexbed.live_viewer.LiveViewer`) shows the run in MuJoCo's viewer,
    paced to real time, and records the viewer's pushes in the trace.

    A run whose record would exceed ``spill_bytes`` keeps it in memory-mapped files under
    ``out_dir/.trajectory`` (removed at the end) instead of in memory.

    Raises :class:`FlexbedError` subclasses for bad input before anything runs: also a run
    over ``max_steps`` steps or ``max_trace_bytes`` of trace (None: no limit), and an
    ``out_dir`` that another process holds or that already holds files (unless
    ``overwrite``: then the earlier run's files are removed first). A run that fails
    part-way (divergence, a MuJoCo warning, a signal, an exception from a callback) still
    closes a valid trace, records its status and step in ``run.json``, and re-raises; the
    exception's ``saved`` attribute says what was kept.
    """

    signals.check()
    name, out_dir = scenario, out
    backend, _ = split_backend(overrides)
    scenario, params = resolve(name, overrides, duration)
    out = Path(out_dir) if out_dir is not None else _default_out(name)
    scenario, plugin = with_plugin(scenario, split_plugin(overrides)[0])
    setup = build(scenario, params, seed, split_plugin(split_backend(overrides)[1])[1], max_steps)
    loop = setup.loop
    plant = setup.plant
    backend = check_backend(loop, backend)
    dt = plant.model.opt.timestep
    width = sum(len(v) for v in loop.channel_groups().values()) + 2
    keep = loop.record_every
    n_steps = check_work(
        setup.duration, dt, width if keep == 1 else None, max_steps=max_steps,
        max_trace_bytes=max_trace_bytes,
    )  # fmt: skip
    if keep > 1:  # a trace with a record period: its rows, not its steps, bound the file
        check_work(setup.duration, dt * keep, width, max_steps=None,
                   max_trace_bytes=max_trace_bytes)  # fmt: skip
    # An unwritable or used --out fails here, before a first compile (minutes) could: the
    # directory is made (and removed again on any error before the run), nothing in it is
    # touched yet (--overwrite replaces the earlier run only once the run is sure to start).
    refuse_used(out, overwrite, "run")
    made = make_dir(out)
    release = None
    try:
        active, backend = select_loop(loop, backend, steps=n_steps)  # unsupported: bad input
        release = signals.hold()  # a signal from here on is raised once the trace can be closed
        held, created = claim_run_dir(out, overwrite)
        created = created or made
    except BaseException:
        if release is not None:
            release()
        if made:
            remove_if_empty(out)
        raise
    try:
        result = _run_in(release, out, name, scenario, plugin, params, seed, setup, active,
                         backend, n_steps, width, progress, recording, chunk_size, viewer,
                         spill_bytes, live)  # fmt: skip
        signals.note_saved(f"the run had finished: {out} holds it complete (run.json ok)")
        return result
    except BaseException as exc:
        if not (out / "run.json").exists():
            if created:
                remove_if_empty(out)
            exc.saved = getattr(exc, "saved", None) or "nothing was written yet"
        raise
    finally:
        held.release()
        release()


def _run_in(release, out, name, scenario, plugin, params, seed, setup, active, backend, n_steps,
            width, progress, recording, chunk_size, viewer, spill_bytes,
            live) -> RunResult:  # fmt: skip
    """The body of :func:`run_scenario` once ``out`` is locked and empty."""
    from flexbed.analysis.diagnosis import run_outcome
    from flexbed.traces.trace import TraceWriter

    loop, plant = setup.loop, setup.plant
    dt = plant.model.opt.timestep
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
        **timing_info(params, dt),  # the control and record periods, in s and in steps
        "simulated_duration": n_steps * dt,  # the duration rounded to whole steps
        "versions": versions(),
    }
    rows = n_steps // loop.record_every + 2  # at most: the kept rows and the final one
    spill = out / ".trajectory" if rows * width * 8 > spill_bytes else None
    if live is not None:  # watched live: a chunk per frame, so every backend updates it
        chunk_size = min(chunk_size, live.chunk_rows(dt * loop.record_every))  # kept rows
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
    tick = _checked_tick(plant, progress, n_steps)
    files: list[str] = ["trace.rrd", "run.json"]

    def finish(traj: Trajectory) -> str | None:
        """Close the trace and write ``run.json`` (atomically); returns why the run failed
        while doing so (a plot of the trace, a full disk), recorded in ``run.json`` too."""
        nonlocal status, error
        late = None
        try:
            writer.log_loops(traj)
        except Exception as exc:
            why = f"{type(exc).__name__}: {one_line(exc)}"
            late = f"drawing the loops into trace.rrd failed ({why})"
        if late is not None and status == "ok":
            status, error = "failed", late
        info["status"] = status
        info["steps_done"] = int(traj.step[-1] - traj.step[0]) if len(traj) else 0
        if error is not None:
            info["error"] = error
            info["stopped_at_time"] = float(traj.time[-1]) if len(traj) else 0.0
            info["stopped_at_step"] = int(traj.step[-1]) if len(traj) else 0

        def failed_while(what: str, exc: Exception) -> None:
            nonlocal status, error, late
            why = f"{what} {out / 'trace.rrd'} failed ({type(exc).__name__}: {one_line(exc)})"
            late = late or why
            info["trace_error"] = why  # also when the run had failed before
            if status == "ok":
                status, error = "failed", why
                info.update(status=status, error=error, stopped_at_time=float(traj.time[-1])
                            if len(traj) else 0.0,
                            stopped_at_step=int(traj.step[-1]) if len(traj) else 0)  # fmt: skip

        try:  # the verdict of a failed run shows no metrics (metrics.json is removed too)
            shown = metrics if status == "ok" else None
            outcome = run_outcome(scenario, params, setup, traj, info, shown)
            info["notes"] = list(outcome.notes)  # computed once: the verdict's, the console's
            writer.log_outcome(outcome, traj, info)  # verdict, targets, limits, status
        except Exception as exc:
            failed_while("writing the verdict panel into", exc)
        try:  # closed whatever happened above: the trace keeps its footer
            writer.close()
        except Exception as exc:
            failed_while("closing", exc)
        if status != "ok":
            (out / "metrics.json").unlink(missing_ok=True)  # a failed run has no metrics
            files[:] = [f for f in files if f != "metrics.json"]
        info["files"] = files
        if writer.live_errors:
            info["viewer_error"] = writer.live_errors[0]
        try:
            _write_run_json(out, info)
        finally:
            if spill is not None:  # the mapped arrays stay readable until released
                shutil.rmtree(spill, ignore_errors=True)
        return late

    session = nullcontext(tick) if live is None else live.session(active, writer, tick, plant)
    metrics: Metrics | None = None
    try:
        release()  # signals were held since the directory was claimed: one raises here
        with warnings.catch_warnings():
            warnings.simplefilter("error", RuntimeWarning)  # numpy overflow/invalid: a failure
            with active.callback_installed(), session as paced:
                active.start()
                active.run(n_steps, recorder, paced)
                raise_on_warnings(plant.model, plant.data, plant.warnings)
            traj = recorder.trajectory()
            require_finite(traj)
            metrics = {k: _json_number(v) for k, v in setup.metrics(traj).items()}
        figures = setup.figures(traj, out) if setup.figures is not None else []
        for path in figures:
            files.append(Path(path).name)
            writer.log_image(f"figures/{Path(path).stem}", Path(path))
        files.append("metrics.json")
        write_atomic(out / "metrics.json", (json.dumps(metrics, indent=2) + "\n").encode())
    except BaseException as exc:
        status, error = _stopped(exc)
        (out / "metrics.json").unlink(missing_ok=True)  # a failed run has no metrics
        files[:] = [f for f in files if f != "metrics.json"]
        with signals.deferred():
            traj = recorder.trajectory()
            finish(traj)
        exc.summary = error
        exc.saved = _saved(info, status, out)
        if isinstance(exc, (SystemExit, OSError)):  # a plug-in's exit, a full disk: the run
            # failed (exit 1, run.json says where); flexbed, not a plug-in, chooses the status
            failure = SimulationError(error, info["stopped_at_time"], info["stopped_at_step"])
            failure.saved = exc.saved
            raise failure from exc
        raise
    with signals.deferred():
        late = finish(traj)
    if late is not None:
        failure = SimulationError(error or late, info["stopped_at_time"], info["stopped_at_step"])
        failure.saved = _saved(info, status, out)
        raise failure
    note = duration_note(info["parameters"].get("duration"), n_steps, dt)
    return RunResult(out, status, metrics, traj, error, info.get("viewer_error"), note)


def _saved(info: dict[str, Any], status: str, out: Path) -> str:
    return (
        f"stopped at step {info['stopped_at_step']}, t={info['stopped_at_time']:.6g} s; "
        f"trace.rrd and run.json ({status}) saved in {out}"
    )


def _write_run_json(out: Path, info: dict[str, Any]) -> None:
    """``run.json``, atomically; if even that fails (a full disk) a short one saying so is
    tried, and the ``OSError`` naming the file is raised."""
    try:
        write_json_atomic(out / "run.json", info, default=str)
    except OSError as exc:
        short = {
            "scenario": info.get("scenario"),
            "status": "failed",
            "error": f"cannot write {exc.filename}: {exc.strerror or exc}",
            "stopped_at_step": info.get("stopped_at_step", 0),
            "stopped_at_time": info.get("stopped_at_time", 0.0),
            "steps_done": info.get("steps_done", 0),
            "dt": info.get("dt"),
        }
        with contextlib.suppress(OSError):
            write_json_atomic(out / "run.json", short, default=str)
        (out / "metrics.json").unlink(missing_ok=True)
        raise SimulationError(
            f"cannot write {exc.filename}: {exc.strerror or exc}; the run directory {out} is "
            "incomplete (no metrics.json): free space or choose another --out",
            float(info.get("stopped_at_time", 0.0)),
            int(info.get("stopped_at_step", 0)),
        ) from None


@dataclass(frozen=True)
class Evaluation:
    """Outcome of a run without files: ``status`` is ``ok``, ``diverged`` or ``failed``."""

    status: str
    metrics: Metrics
    error: str | None
    parameters: dict[str, Any]
    trajectory: Trajectory | None = None


@renamed(name="scenario")
def evaluate(
    scenario: str,
    overrides: Mapping[str, str] | None = None,
    *,
    seed: int = 0,
    duration: float | None = None,
    max_steps: int | None = MAX_STEPS,
) -> Evaluation:
    """Run ``scenario`` in memory (no trace, no files) and score it; for campaigns
    (``name=`` is a deprecated alias).

    Bad input raises as in :func:`run_scenario`; a simulation that diverges or raises inside
    the loop is reported in the result instead, with the metrics of the part that ran.
    """
    name = scenario
    backend, _ = split_backend(overrides)
    scenario, params = resolve(name, overrides, duration)
    scenario, _ = with_plugin(scenario, split_plugin(overrides)[0])
    setup = build(scenario, params, seed, split_plugin(split_backend(overrides)[1])[1], max_steps)
    loop, plant = setup.loop, setup.plant
    backend = check_backend(loop, backend)
    n_steps = check_work(setup.duration, plant.model.opt.timestep, max_steps=max_steps)
    active, backend = select_loop(loop, backend)  # an unsupported part is bad input, raised
    recorder = loop.new_recorder()
    status, error = "ok", None
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)  # numpy overflow/invalid: a failure
        try:
            with active.callback_installed():
                active.start()
                active.run(n_steps, recorder, _checked_tick(plant, None, n_steps))
                raise_on_warnings(plant.model, plant.data, plant.warnings)
            require_finite(recorder.trajectory())
        except (Exception, SystemExit) as exc:  # a plug-in's sys.exit fails the run too
            status, error = _stopped(exc)
        traj = recorder.trajectory()
        try:
            metrics = (
                {k: _json_number(v) for k, v in setup.metrics(traj).items()} if len(traj) else {}
            )
        except Exception as exc:  # metrics of a partial run may be undefined
            metrics = {}
            if status == "ok":
                status = "failed"
            error = error or f"metrics failed: {type(exc).__name__}: {exc}"
    return Evaluation(status, metrics, error, dataclasses.asdict(params), traj)
