"""Replay and comparison of recorded runs: the regression tool.

* :func:`replay_controller` feeds a trace's recorded sensor stream (``controller/measured``,
  what the controller saw, when the run had a non-ideal sensing layer; else ``plant/sensors``)
  through the *current* controller/observer code of its scenario and compares the new commands
  and internals with the recorded ones, row by row.
* :func:`resimulate` re-runs the whole closed loop from the recorded scenario, parameters and
  seed, and compares every recorded channel.
* :func:`compare` is the per-channel comparison of two sets of groups (``flexbed diff``).

A channel passes when ``max |a − b| ≤ atol + rtol · max |b|`` over the rows both hold.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from flexbed import scenarios
from flexbed.errors import CheckFailed, FlexbedError, one_line
from flexbed.overrides import apply_overrides
from flexbed.plugins import OVERRIDE_KEY, recorded_plugin, with_plugin
from flexbed.traces.channels import COMMAND_GROUP
from flexbed.traces.trace import POSE_GROUP, TIME_ENTITY, read_trace

__all__ = [
    "Deviation",
    "ReplayError",
    "compare",
    "format_report",
    "incomplete",
    "read_trace",
    "replay_controller",
    "require_checked",
    "resimulate",
]

Groups = dict[str, tuple[tuple[str, ...], np.ndarray, np.ndarray, np.ndarray]]


MEASURED_GROUP = "controller/measured"

#: The last bytes of a closed Rerun 0.41 ``.rrd``: its footer (the chunk manifest), written
#: when the recording is closed. A file still being written, or a copy of one, lacks it.
FOOTER_MAGIC = b"RRF2FOOT"


class ReplayError(FlexbedError):
    """A trace that cannot be replayed with the current code (e.g. from another scenario)."""


@dataclass(frozen=True)
class Deviation:
    channel: str
    max_abs: float
    rms: float
    limit: float
    rows: int

    @property
    def ok(self) -> bool:
        return self.max_abs <= self.limit



def incomplete(path: str | Path, meta: Mapping[str, Any], groups: Groups) -> str | None:
    """Why the recording at ``path`` is not a complete run (None if it is): no footer (still
    being written, or a copy of an unfinished file), no rows, or fewer steps than its run was
    asked for (it stopped early)."""
    try:
        with open(path, "rb") as f:
            f.seek(max(0, Path(path).stat().st_size - 64))
            tail = f.read()
    except OSError as exc:
        return f"{path} cannot be read ({exc.strerror or exc})"
    if FOOTER_MAGIC not in tail:
        return (
            f"{path} has no Rerun footer: it is still being written, or a copy of an unfinished "
            "file"
        )
    rows = groups.get(TIME_ENTITY)
    if rows is None or len(rows[2]) == 0:
        return f"{path} holds no recorded rows (its run stopped before the first step)"
    steps, last = meta.get("steps"), int(np.max(rows[2]))
    if isinstance(steps, int) and last < steps:
        return (
            f"{path} holds steps 0…{last} of the {steps} its run was asked for (the run "
            "stopped early)"
        )
    return None


def require_checked(deviations: list[Deviation], *problems: str | None) -> None:
    """What a ``--check`` demands besides every channel within tolerance: a complete
    recording and at least one channel compared (:class:`CheckFailed` otherwise)."""
    for problem in problems:
        if problem:
            raise CheckFailed(f"an incomplete recording cannot pass a check: {problem}")
    if not deviations:
        raise CheckFailed(
            "no channel was compared (0 channels): an empty comparison cannot pass a check"
        )


def _deviation(channel: str, a: np.ndarray, b: np.ndarray, atol: float, rtol: float) -> Deviation:
    diff = a - b
    both_nan = np.isnan(a) & np.isnan(b)
    diff = np.where(both_nan, 0.0, diff)
    finite = np.abs(diff[np.isfinite(diff)])
    max_abs = math.inf if len(finite) < len(diff) else float(finite.max(initial=0.0))
    rms = float(np.sqrt(np.mean(diff**2))) if len(diff) and math.isfinite(max_abs) else max_abs
    scale = float(np.nanmax(np.abs(b), initial=0.0)) if len(b) else 0.0
    return Deviation(channel, max_abs, rms, atol + rtol * scale, len(diff))


def require_comparable(path_a: str, meta_a: Mapping[str, Any], path_b: str,
                       meta_b: Mapping[str, Any]) -> None:  # fmt: skip
    """Refuse (:class:`ReplayError`) two recordings of different scenarios or time grids."""
    for key, what in (("scenario", "scenarios"), ("dt", "time steps")):
        va, vb = meta_a.get(key), meta_b.get(key)
        if va != vb:
            raise ReplayError(
                f"{path_a} and {path_b} are recordings of different {what} ({key}={va!r} and "
                f"{vb!r}); diff compares two runs of one scenario on one time grid"
            )


def compare(
    a: Groups, b: Groups, atol: float = 1e-9, rtol: float = 1e-9, groups: list[str] | None = None
) -> tuple[list[Deviation], list[str]]:
    """Per-channel deviations of ``a`` from ``b`` on the steps both hold.

    Returns ``(deviations, unmatched)`` where ``unmatched`` names channels present in only one
    and groups whose step sets differ (a shorter recording never passes a check).
    """
    out: list[Deviation] = []
    unmatched: list[str] = []
    names = sorted(set(a) | set(b)) if groups is None else groups
    for g in names:
        if g not in a or g not in b:
            unmatched.append(f"{g}/* (only in {'first' if g in a else 'second'})")
            continue
        na, _, sa, va = a[g]
        nb, _, sb, vb = b[g]
        common, ia, ib = np.intersect1d(sa, sb, return_indices=True)
        if len(common) != len(sa) or len(common) != len(sb):
            unmatched.append(
                f"{g}: the recordings hold different steps ({len(sa)} and {len(sb)} rows, "
                f"{len(common)} in common)"
            )
        for j, name in enumerate(na):
            if name not in nb:
                unmatched.append(f"{g}/{name} (only in first)")
                continue
            k = nb.index(name)
            out.append(_deviation(f"{g}/{name}", va[ia, j], vb[ib, k], atol, rtol))
        unmatched += [f"{g}/{n} (only in second)" for n in nb if n not in na]
        if len(common) == 0:
            unmatched.append(f"{g}/* (no common steps)")
    return out, unmatched


def _params_from_metadata(meta: Mapping[str, Any], overrides: Mapping[str, str]) -> tuple:
    name = meta.get("scenario")
    if not isinstance(name, str):
        raise ReplayError(
            f"the trace's metadata is corrupt (scenario {name!r} is not a scenario name); "
            "re-record it with flexbed run"
        )
    try:
        scenario = scenarios.get(name)
    except FlexbedError:
        raise ReplayError(
            f"the trace is from scenario '{name}', which this version of flexbed does not have"
        ) from None
    recorded = meta.get("parameters", {})
    if not isinstance(recorded, dict):
        raise ReplayError(
            f"the trace's metadata is corrupt (parameters is a {type(recorded).__name__}, not an "
            "object); re-record the trace with flexbed run"
        )
    recorded = dict(recorded)
    fields = {f.name for f in dataclasses.fields(scenario.defaults)}
    unknown = sorted(set(recorded) - fields)
    if unknown:
        raise ReplayError(
            f"the trace's parameters {', '.join(unknown)} do not exist in scenario '{name}' any "
            "more; re-record the trace with this version"
        )
    try:
        params = dataclasses.replace(scenario.defaults, **recorded)
    except (TypeError, ValueError, FlexbedError) as exc:
        raise ReplayError(
            f"the trace's recorded parameters are not valid for '{name}' ({one_line(exc)}); "
            "re-record the trace with this version"
        ) from None
    return scenario, apply_overrides(params, dict(overrides))


def replay_controller(
    path: str | Path,
    overrides: Mapping[str, str] | None = None,
    atol: float = 1e-9,
    rtol: float = 1e-9,
) -> tuple[list[Deviation], dict[str, Any]]:
    """Recorded sensors → current controller → deviation of commands and internals.

    The metadata gains ``"incomplete"``: why the recording is not a complete run (None if it
    is; see :func:`incomplete`)."""
    meta, groups = read_trace(path)
    meta = {**meta, "incomplete": incomplete(path, meta, groups)}
    scenario, params = _params_from_metadata(meta, overrides or {})
    keep, every = getattr(params, "record_every", 1), getattr(params, "control_every", 1)
    if keep > every:
        raise ReplayError(
            f"{path} keeps one row every {keep} steps but the controller updates every {every}: "
            "a replay needs every update; re-record with record_period = the control period"
        )
    scenario, _ = with_plugin(scenario, recorded_plugin(meta))
    setup = scenario.build(params, _seed(meta))
    loop = setup.loop
    ctl = loop.controller
    if "plant/sensors" not in groups or COMMAND_GROUP not in groups:
        raise ReplayError(f"{path} has no recorded sensors/commands to replay")
    # The stream the controller saw: the measured one when the run had a sensing layer.
    seen = MEASURED_GROUP if MEASURED_GROUP in groups else "plant/sensors"
    snames, _, steps, svals = groups[seen]
    missing = [s for s in ctl.sensors if s not in snames]
    if missing:
        raise ReplayError(
            f"the trace lacks sensors {', '.join(missing)} that the current controller reads"
        )
    cols = [snames.index(s) for s in ctl.sensors]
    _, _, tsteps, tvals = groups[TIME_ENTITY]
    time = dict(zip(tsteps.tolist(), tvals[:, 0].tolist(), strict=True))
    y = svals[:, cols]
    n = len(steps)
    u_new = np.empty((n, len(ctl.actuators)))
    w_new = np.empty((n, len(ctl.internal_names)))
    state = ctl.initial_state(y[0])
    every = loop.control_every
    u = np.zeros(len(ctl.actuators))
    w = np.zeros(len(ctl.internal_names))
    for i in range(n):
        if steps[i] % every == 0:
            u, state, w = ctl.step(time[int(steps[i])], y[i], state)
        u_new[i], w_new[i] = u, w
    new: Groups = {COMMAND_GROUP: (tuple(ctl.actuators), steps, steps, u_new)}
    if ctl.internal_names:
        new["controller/internals"] = (tuple(ctl.internal_names), steps, steps, w_new)
    recorded = {g: groups[g] for g in new if g in groups}
    deviations, unmatched = compare(new, recorded, atol, rtol, groups=list(new))
    if unmatched:
        raise ReplayError(
            "the current controller's channels differ from the recorded ones: "
            + "; ".join(unmatched)
        )
    return deviations, meta


def resimulate(
    path: str | Path,
    overrides: Mapping[str, str] | None = None,
    atol: float = 1e-9,
    rtol: float = 1e-9,
    out_dir: str | Path | None = None,
    overwrite: bool = False,
) -> tuple[list[Deviation], dict[str, Any], Path]:
    """Re-run the recorded scenario/parameters/seed and compare every recorded channel
    (``overwrite``: replace a run already in ``out_dir``); ``meta["incomplete"]`` as for
    :func:`replay_controller`."""
    import tempfile

    from flexbed.runner import run_scenario

    meta, recorded = read_trace(path)
    meta = {**meta, "incomplete": incomplete(path, meta, recorded)}
    scenario, params = _params_from_metadata(meta, overrides or {})
    sets = {f.name: _as_text(getattr(params, f.name)) for f in dataclasses.fields(params)}
    if recorded_plugin(meta):
        sets[OVERRIDE_KEY] = recorded_plugin(meta)
    out = Path(out_dir) if out_dir else Path(tempfile.mkdtemp(prefix="flexbed-resim-"))
    run_scenario(
        scenario.name, sets, seed=_seed(meta), out=out, overwrite=overwrite
    )
    _, fresh = read_trace(out / "trace.rrd")
    names = [g for g in recorded if g != POSE_GROUP]
    deviations, unmatched = compare(fresh, recorded, atol, rtol, groups=names)
    if unmatched:
        raise ReplayError(
            "the re-simulated run records different channels: " + "; ".join(unmatched)
        )
    return deviations, meta, out


def _seed(meta: Mapping[str, Any]) -> int:
    seed = meta.get("seed", 0)
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ReplayError(f"the trace's metadata is corrupt (seed {seed!r}); re-record it")
    return seed


def _as_text(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    return repr(value) if isinstance(value, float) else str(value)


def format_report(deviations: list[Deviation]) -> str:
    width = max((len(d.channel) for d in deviations), default=10)
    lines = [f"{'channel':<{width}}  {'max |dev|':>11}  {'rms':>11}  {'limit':>9}  ok"]
    for d in deviations:
        lines.append(
            f"{d.channel:<{width}}  {d.max_abs:11.3e}  {d.rms:11.3e}  {d.limit:9.2e}  "
            f"{'yes' if d.ok else 'NO'}"
        )
    bad = sum(not d.ok for d in deviations)
    lines.append(
        f"{bad} of {len(deviations)} channels beyond tolerance"
        if bad
        else f"all {len(deviations)} channels within tolerance"
    )
    return "\n".join(lines)
