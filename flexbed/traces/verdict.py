"""What a run was asked and whether it achieved it, as text for the trace's verdict panel.

:class:`Outcome` gathers what the verdict needs (status, metrics, notes, the settled line,
overrides, targets, actuator limits; the notes and the settled line are computed once, by
:func:`flexbed.analysis.diagnosis.run_outcome`, and ``run.json`` stores the same notes);
:func:`verdict_markdown` renders it: status, settled or not and why, the steady-state error of
every target, saturation, the overrides and the metrics with their units (:func:`metric_unit`).
:func:`run_markdown` renders the run's metadata (scenario, parameters, versions) as readable
text instead of JSON.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from flexbed.traces.channels import describe

__all__ = ["Outcome", "metric_unit", "run_markdown", "verdict_markdown"]

#: Metrics that describe the drawn model rather than the run (listed apart).
MODEL_VALUES = ("actual_", "H_min", "H_max")

def metric_unit(key: str) -> str:
    """The unit of metric ``key`` from the glossary (:func:`flexbed.glossary.metric`); ""
    when the glossary does not describe it. A metric named after an MJCF joint
    (``peak_abs_x_shoulder``) has the unit of its stem (``peak_abs_x``)."""
    from flexbed.glossary import metric

    parts = key.split("_")
    for n in range(len(parts), 0, -1):
        term = metric("_".join(parts[:n]))
        if term is not None:
            return term.unit
    return ""


@dataclass(frozen=True)
class Outcome:
    """A finished run as the verdict panel tells it.

    ``targets[(group, name)]``: what that channel should follow, per row of ``trajectory``;
    ``limits[actuator] = (lo, hi)`` where its command is clamped, in the command's units;
    ``torque_per_command[actuator]``: the torque at the gear output per unit of command (a
    robot's gear · gain; absent: the command is that torque); ``delivered_torque[actuator]``:
    the ``(group, name)`` recording that torque (its limit is drawn there); ``overrides``: the
    parameters that differ from the scenario's defaults, ``{key: (value, default)}``;
    ``settled``: the settled line (:func:`flexbed.analysis.diagnosis.settled_line`).
    """

    scenario: str
    status: str
    error: str | None = None
    metrics: Mapping[str, Any] | None = None
    notes: tuple[str, ...] = ()
    overrides: Mapping[str, tuple[Any, Any]] = field(default_factory=dict)
    targets: Mapping[tuple[str, str], np.ndarray] = field(default_factory=dict)
    limits: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    open_loop: bool = False
    duration: float | None = None
    settled: str | None = None
    torque_per_command: Mapping[str, float] = field(default_factory=dict)
    delivered_torque: Mapping[str, tuple[str, str]] = field(default_factory=dict)


def _num(v: Any) -> str:
    if isinstance(v, bool) or v is None:
        return "—" if v is None else str(v)
    if isinstance(v, float):
        return f"{v:.4g}" if math.isfinite(v) else str(v)
    return str(v)


def _steady_state(outcome: Outcome, traj) -> list[str]:
    lines = []
    for (group, name), ref in outcome.targets.items():
        try:
            y = traj.channel(group, name)
        except KeyError:
            continue
        if not len(y):
            continue
        ch = describe(group, name)
        err = float(y[-1] - ref[len(y) - 1])
        unit = f" {ch.unit}" if ch.unit else ""
        lines.append(
            f"- {ch.label} − target = **{err:.4g}{unit}** at t = {traj.time[-1]:.4g} s "
            f"(target {float(ref[len(y) - 1]):.4g}{unit})"
        )
    return lines


def _limit(actuator: str, lo: float, hi: float, per: float | None) -> str:
    if per is None or per == 1:
        return f"{actuator} ∈ [{lo:.4g}, {hi:.4g}] N·m"
    return (
        f"{actuator}: ctrl ∈ [{lo:.4g}, {hi:.4g}] = [{lo * per:.4g}, {hi * per:.4g}] N·m at "
        f"the gear output (gear · gain = {per:.4g})"
    )


def verdict_markdown(outcome: Outcome, traj=None) -> str:
    """The verdict panel's markdown (``traj``: the recorded run, for the final errors)."""
    status = outcome.status
    unsettled = any("did not settle" in n for n in outcome.notes)
    mark = "✘" if status != "ok" else ("⚠" if outcome.notes or unsettled else "✔")
    lines = [f"# {mark} {outcome.scenario}: {status}", ""]
    if outcome.error:
        lines += [f"**error**: {outcome.error}", ""]
    if outcome.duration is not None:
        lines += [f"**simulated**: {outcome.duration:.4g} s", ""]
    settled = outcome.settled or "no settling criterion for this scenario"
    lines += [f"**settled**: {settled}", ""]
    if traj is not None and outcome.targets:
        lines += ["**steady-state error**:", *_steady_state(outcome, traj), ""]
    others = [n for n in outcome.notes if "did not settle" not in n]
    for note in others:
        lines += [f"**note**: {note}", ""]
    if outcome.limits:
        per = outcome.torque_per_command
        lim = [_limit(a, lo, hi, per.get(a)) for a, (lo, hi) in outcome.limits.items()]
        if len(lim) > 1 and per:
            lines += ["**actuator limits**:", *(f"- {x}" for x in lim), ""]
        else:
            lines += [f"**actuator limits**: {', '.join(lim)}", ""]
    else:
        lines += ["**actuator limits**: none (unlimited commands)", ""]
    if outcome.overrides:
        lines += ["**overrides** (value, default):", ""]
        for k, (v, d) in outcome.overrides.items():
            lines.append(f"- `{k}` = {_num(v)} (default {_num(d)})")
        lines.append("")
    else:
        lines += ["**overrides**: none (the scenario's defaults)", ""]
    metrics = dict(outcome.metrics or {})
    if metrics:
        main = {k: v for k, v in metrics.items() if not k.startswith(MODEL_VALUES)}
        model = {k: v for k, v in metrics.items() if k not in main}
        lines += ["## metrics", "", "| metric | value | unit |", "| --- | ---: | --- |"]
        lines += [f"| `{k}` | {_num(v)} | {metric_unit(k)} |" for k, v in main.items()]
        if model:
            values = ", ".join(f"`{k}` = {_num(v)}" for k, v in model.items())
            lines += ["", f"model values: {values}"]
    elif status != "ok":
        lines.append("no metrics: the run stopped before it could be scored")
    return "\n".join(lines) + "\n"


def run_markdown(info: Mapping[str, Any]) -> str:
    """The run's metadata (``run.json``'s fields) as readable markdown."""
    lines = [f"# {info.get('scenario', 'run')}", ""]
    if info.get("description"):
        lines += [str(info["description"]), ""]
    rows = [
        ("controller", info.get("controller")),
        ("controller plug-in", (info.get("controller_plugin") or {}).get("spec")),
        ("seed", info.get("seed")),
        ("backend", info.get("backend")),
        ("steps", info.get("steps")),
        ("dt [s]", info.get("dt")),
        ("simulated [s]", info.get("simulated_duration")),
    ]
    lines += ["| | |", "| --- | --- |"]
    lines += [f"| {k} | {_num(v)} |" for k, v in rows if v is not None]
    lines.append("")
    for i, law in enumerate(info.get("laws") or [], start=1):
        lines.append(f"**joint law {i}**: " + ", ".join(f"{k} = {_num(v)}" for k, v in law.items()))
        lines.append("")
    params = info.get("parameters") or {}
    if params:
        lines += ["## parameters", "", "| parameter | value |", "| --- | --- |"]
        lines += [f"| `{k}` | {_num(v)} |" for k, v in params.items()]
        lines.append("")
    versions = info.get("versions") or {}
    if versions:
        lines.append("**versions**: " + ", ".join(f"{k} {v}" for k, v in versions.items()))
    return "\n".join(lines) + "\n"
