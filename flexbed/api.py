"""The Python API: run a scenario and get its metrics and signals as numpy arrays.

>>> import flexbed
>>> "joint.pd" in flexbed.scenarios()
True
>>> flexbed.params("joint.pd").kp
10000.0
>>> r = flexbed.run("joint.pd", {"kp": 5000}, duration=0.05)
>>> r.status, r.out
('ok', None)
>>> r.parameters["kp"], len(r.time)
(5000.0, 501)
>>> float(r["plant/sensors/link_angle"][0]), r["link_angle"] is r["plant/sensors/link_angle"]
(-1.0, True)
>>> bool(abs(r.metrics["theta_final"] - r["motor_angle"][-1]) < 1e-15)
True

A plug-in controller is given by its import path or as a module-level factory
(``flexbed.run("joint.pd", controller="my_pkg.ctl:make")``); see :mod:`flexbed.plugins`.
``out=None`` writes no files; with ``out`` the run writes the same directory as
``flexbed run --out`` (``run.json``, ``metrics.json``, ``trace.rrd``, figures).

Bad input (unknown scenario or parameter, a bad plug-in) raises a :class:`FlexbedError`
subclass. A simulation that diverges or fails part-way does not raise: the result's
``status`` is ``diverged`` or ``failed``, ``error`` says why, and the signals hold the rows up to
the failing step (as ``flexbed run`` exits 1 and keeps its trace).
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from flexbed import scenarios as _registry
from flexbed.deprecation import deprecated_alias
from flexbed.errors import FlexbedError, InvalidParameterError, OverrideError, SimulationError
from flexbed.limits import check_seed, duration_note
from flexbed.plugins import OVERRIDE_KEY, spec_of
from flexbed.runner import evaluate, resolve, run_scenario
from flexbed.scenarios import Metrics
from flexbed.traces.recording import Trajectory
from flexbed.traces.replay import _as_text
from flexbed.traces.trace import POSE_GROUP, TIME_ENTITY, read_trace

__all__ = ["Result", "params", "run", "scenarios"]


def scenarios() -> list[str]:
    """The registered scenario names, sorted (as ``flexbed list``)."""
    return _registry.names()


def params(name: str) -> Any:
    """Scenario ``name``'s default parameters (a frozen dataclass; ``flexbed params NAME``)."""
    return _registry.get(name).defaults


@dataclass(frozen=True)
class Result:
    """A finished (or stopped) run: status, metrics, resolved parameters and every recorded
    signal as a numpy array named ``group/channel`` (e.g. ``plant/sensors/link_angle``) on
    the common ``time`` grid [s]; ``result[name]`` also takes a channel name that is unique
    across groups (``result["link_angle"]``)."""

    scenario: str
    status: str
    error: str | None
    metrics: Metrics
    parameters: dict[str, Any]
    time: np.ndarray
    signals: Mapping[str, np.ndarray]
    out: Path | None = None
    controller_plugin: str | None = None
    note: str | None = None  # e.g. the duration rounded to a whole number of steps

    out_dir = deprecated_alias("out", "out_dir")

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    def __getitem__(self, name: str) -> np.ndarray:
        if name in self.signals:
            return self.signals[name]
        matches = [k for k in self.signals if k.rsplit("/", 1)[-1] == name]
        if len(matches) == 1:
            return self.signals[matches[0]]
        if matches:
            raise KeyError(f"'{name}' is ambiguous; use one of {', '.join(matches)}")
        raise KeyError(f"no signal '{name}'; signals: {', '.join(self.signals)}")

    def to_pandas(self):
        """The signals as a ``pandas.DataFrame`` indexed by ``time`` (needs pandas)."""
        try:
            import pandas as pd
        except ImportError:
            raise ImportError("Result.to_pandas needs pandas: pip install pandas") from None
        return pd.DataFrame(dict(self.signals), index=pd.Index(self.time, name="time"))


def _signals_of(traj: Trajectory) -> dict[str, np.ndarray]:
    return {
        f"{g}/{name}": traj.values[g][:, j]
        for g, names in traj.groups.items()
        if g != POSE_GROUP
        for j, name in enumerate(names)
    }


def _signals_from_trace(path: Path) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """Time and signals of a trace written by a run that stopped part-way."""
    _, groups = read_trace(path)
    if TIME_ENTITY not in groups:
        return np.zeros(0), {}
    time = groups[TIME_ENTITY][3][:, 0]
    signals = {
        f"{g}/{name}": values[:, j]
        for g, (names, _, _, values) in groups.items()
        if g not in (POSE_GROUP, TIME_ENTITY)
        for j, name in enumerate(names)
    }
    return time, signals


def _overrides(
    overrides: Mapping[str, Any] | None, controller: str | Callable[..., Any] | None
) -> dict[str, str]:
    if overrides is not None and not isinstance(overrides, Mapping):
        hint = f" (e.g. {{'{overrides.split('=')[0]}': ...}})" if isinstance(overrides, str) else ""
        raise OverrideError(
            f"overrides must be a mapping of parameter names to values{hint}, got "
            f"{type(overrides).__name__} {overrides!r:.60}"
        )
    for key in overrides or {}:
        if not isinstance(key, str):
            raise OverrideError(f"override keys are parameter names (str), got {key!r}")
    out = {k: v if isinstance(v, str) else _as_text(v) for k, v in (overrides or {}).items()}
    if controller is not None:
        out[OVERRIDE_KEY] = controller if isinstance(controller, str) else spec_of(controller)
    return out


def run(
    scenario: str,
    overrides: Mapping[str, Any] | None = None,
    controller: str | Callable[..., Any] | None = None,
    duration: float | None = None,
    seed: int = 0,
    out: str | Path | None = None,
) -> Result:
    """Run ``scenario`` as ``flexbed run`` would, with ``overrides`` (values as Python objects
    or as the text ``--set`` takes) and an optional plug-in ``controller``."""
    ovr = _overrides(overrides, controller)
    seed = check_seed(seed)
    if duration is not None and not (
        isinstance(duration, (int, float)) and not isinstance(duration, bool)
        and math.isfinite(duration) and duration > 0
    ):  # fmt: skip
        raise InvalidParameterError(f"need a duration > 0 [s], got {duration!r}")
    plugin = ovr.get(OVERRIDE_KEY)
    if out is None:
        ev = evaluate(scenario, ovr, seed=seed, duration=duration)
        traj = ev.trajectory
        assert traj is not None
        dt = ev.parameters.get("dt")
        steps = len(traj) - 1 if len(traj) else 0
        note = duration_note(duration, steps, dt) if dt and ev.status == "ok" else None
        return Result(
            scenario, ev.status, ev.error, ev.metrics, ev.parameters, traj.time,
            _signals_of(traj), None, plugin, note,
        )  # fmt: skip
    out_dir = Path(out)
    parameters = dataclasses.asdict(resolve(scenario, ovr, duration)[1])  # bad input raises here
    try:
        rr = run_scenario(scenario, ovr, seed=seed, out=out_dir, duration=duration)
    except (FlexbedError, InvalidParameterError) as exc:
        if not isinstance(exc, SimulationError):  # diverged, or a MuJoCo warning
            raise  # bad input: nothing ran
        failure: BaseException = exc
    except Exception as exc:  # a failure inside the loop: run.json and the trace say where
        failure = exc
    else:
        return Result(
            scenario, rr.status, rr.error, dict(rr.metrics or {}), parameters,
            rr.trajectory.time, _signals_of(rr.trajectory), out_dir, plugin, rr.note,
        )  # fmt: skip
    if not (out_dir / "run.json").is_file():
        raise failure
    info = json.loads((out_dir / "run.json").read_text())
    time, signals = _signals_from_trace(out_dir / "trace.rrd")
    return Result(
        scenario, info["status"], info.get("error"), {}, parameters, time, signals, out_dir, plugin
    )
