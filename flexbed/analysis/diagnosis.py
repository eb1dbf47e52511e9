"""Note lines for a run that is ``ok`` but did not do what it is for.

* :func:`not_settled` – a regulation run that did not settle, with the likely reason when the
  scenario knows it;
* :func:`saturated` – a run whose commands were clamped by the actuator's range or the
  sensing layer's saturation for more than :data:`SATURATION_NOTE_FRACTION` of its steps;
* :func:`run_notes` – every note of a run, computed once when the run ends: stored in
  ``run.json`` (``notes``), printed by ``flexbed run`` and shown in the trace's verdict panel;
* :func:`settled_line` – the verdict's "settled" line from the same settling metrics.

A run can be numerically fine (status ``ok``) and still not do what a regulation scenario is
for: reach its target and stay there. :func:`not_settled` reads the run's settling metrics
(``None`` = never settled inside the run) and the resolved parameters and says which signal
did not settle, where it ended and, for the causes measured in ``docs/vts-claims.md``, why.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

__all__ = [
    "AT_REST_S",
    "OPEN_LOOP_TAG",
    "SATURATION_NOTE_FRACTION",
    "STALL_MARGIN",
    "not_settled",
    "run_notes",
    "saturated",
    "settled_line",
    "unsettled_joints",
]

#: settling metric -> (what did not settle, final-value metric, band); ``{settle_band}`` is
#: the run's parameter of that name
SETTLING: dict[str, tuple[str, str, str]] = {
    "settling_time_q": ("link angle q", "q_final", "1e-3 rad of the target"),
    "time_to_band": ("link angle x1", "x1_final", "1e-2 rad of 0"),
    "ee_settling_time": ("end effector", "ee_error_final", "1 mm of the reference"),
    "settling_time_max": (
        "every joint's link angle",
        "q_error_final_max",
        "settle_band = {settle_band} rad of its reference",
    ),
}

#: The scenario tag of runs without a target to settle at (open-loop excitation).
OPEN_LOOP_TAG = "open-loop"

#: A run whose commands are clamped for more than this fraction of its steps gets a note.
SATURATION_NOTE_FRACTION = 0.01


def _reason(scenario: str, params: Mapping[str, Any]) -> str | None:
    """The likely cause, for the cases measured in docs/vts-claims.md (one joint)."""
    if not scenario.startswith(("vts.", "joint.")):
        return None
    laws = [params.get(k) for k in ("law", "law_1", "law_2") if k in params]
    sticking = any(law in ("hysteretic", "dahl") for law in laws)
    # joint.pd is a plain motor-side PD: no torsion feedback
    feedback = params.get("torsion_feedback", "none" if scenario == "joint.pd" else None)
    if sticking and feedback == "vts":
        return (
            "the sticking Coulomb term holds torque at rest and the torsion estimate "
            f"x̃ = h⁻¹(r) ({params.get('inverse', 'memoryless')} inverse) cannot see it, so "
            "the link stops short of the target (docs/vts-claims.md); "
            "--set torsion_feedback=encoder reaches it"
        )
    if sticking and feedback == "none":
        return (
            "without torsion feedback the motor PD leaves the link at the torsion the "
            "sticking joint holds (docs/vts-claims.md)"
        )
    if feedback == "none" and params.get("g"):
        return "without torsion feedback the link keeps the static deflection h⁻¹(g)"
    return None


#: A joint stopped within its stall bound when |e| ≤ this factor × c/k (the bound is the
#: torsion a stuck Coulomb element can hide; the link stops inside it, up to rounding).
STALL_MARGIN = 1.05
#: A joint is at rest at the end when at its final link velocity it would move less than the
#: settle band in this long [s] (a joint still moving or ringing has not stalled).
AT_REST_S = 0.1


def unsettled_joints(metrics: Mapping[str, Any]) -> list[str]:
    """The joints of a robot run (metrics ``settling_time_<joint>`` beside
    ``settling_time_max``) that did not settle; none for any other run."""
    if "settling_time_max" not in metrics:
        return []
    return [
        k.removeprefix("settling_time_")
        for k, v in metrics.items()
        if k.startswith("settling_time_") and k != "settling_time_max" and v is None
    ]


def _robot_reason(params: Mapping[str, Any], metrics: Mapping[str, Any]) -> str | None:
    """The likely cause for the robot family: joints at rest within their stall bound c/k with
    a feedback that cannot see a stuck Coulomb element; else a clamped command (its own note
    says how much in either case)."""
    feedback, band = params.get("torsion_feedback"), params.get("settle_band")
    stalled = []
    for j in unsettled_joints(metrics):
        e, bound = metrics.get(f"q_error_final_{j}"), metrics.get(f"stall_bound_{j}")
        v = metrics.get(f"q_velocity_final_{j}")
        at_rest = isinstance(v, float) and isinstance(band, float) and abs(v) * AT_REST_S < band
        if (
            feedback != "encoder" and at_rest and isinstance(e, float)
            and isinstance(bound, float) and 0 < abs(e) <= STALL_MARGIN * bound
        ):  # fmt: skip
            stalled.append((j, abs(e), bound))
    reasons = []
    if stalled:
        names = ", ".join(j for j, _, _ in stalled)
        within = ", ".join(f"{j} {e:.3g} ≤ {b:.3g}" for j, e, b in stalled)
        seer = "VTS estimate" if feedback == "vts" else "motor PD"
        reasons.append(
            f"{names} stopped at rest within the stall bound c/k ({within} rad): "
            f"the sticking Coulomb term holds torque at rest that the {seer} cannot see "
            "(docs/vts-claims.md); --set torsion_feedback=encoder reaches the target"
        )
    f = metrics.get("saturated_fraction")
    if not reasons and isinstance(f, float) and f > SATURATION_NOTE_FRACTION:
        reasons.append(f"the command was clamped for {100 * f:.3g} % of the run (below)")
    return "; ".join(reasons) or None


def not_settled(
    scenario: str,
    params: Mapping[str, Any],
    metrics: Mapping[str, Any],
    duration: float,
    tags: tuple[str, ...] = (),
) -> str | None:
    """The line to print when the run did not settle, else None (always None for a scenario
    tagged :data:`OPEN_LOOP_TAG`). A robot run names the joints that did not settle."""
    if OPEN_LOOP_TAG in tags:
        return None
    for key, (what, final, band) in SETTLING.items():
        if key in metrics and metrics[key] is None:
            end = metrics.get(final)
            at = f" (ends at {final} = {end:.4g})" if isinstance(end, float) else ""
            joints = unsettled_joints(metrics)
            if joints:
                what = "the link angle of " + ", ".join(joints)
                ends = [(j, metrics.get(f"q_error_final_{j}")) for j in joints]
                at = " (ends " + ", ".join(
                    f"{e:.3g} rad from it" if len(ends) == 1 else f"{j} {e:.3g} rad"
                    for j, e in ends if isinstance(e, float)
                ) + ")"  # fmt: skip
            band = band.format(settle_band=params.get("settle_band"))
            line = f"{what} did not settle within {band} in {duration:g} s{at}"
            reason = _robot_reason(params, metrics) if joints else _reason(scenario, params)
            return line + (f"; likely reason: {reason}" if reason else "")
    return None


def saturated(metrics: Mapping[str, Any]) -> str | None:
    """The line for a run clamped for more than :data:`SATURATION_NOTE_FRACTION` of its
    steps (metric ``saturated_fraction``), else None."""
    f = metrics.get("saturated_fraction")
    if not isinstance(f, float) or f <= SATURATION_NOTE_FRACTION:
        return None
    return (
        f"the command was clamped at the actuator's limit (ctrlrange or u_max) for "
        f"{100 * f:.3g} % of the run (saturated_fraction = {f:.3g}): the controller asked for "
        "more than the actuator delivers; lower the gains or raise the limit"
    )


def run_notes(
    scenario: str,
    params: Mapping[str, Any],
    metrics: Mapping[str, Any],
    duration: float,
    tags: tuple[str, ...] = (),
) -> list[str]:
    """Every note line of a run (none for a run that did what it is for)."""
    lines = [not_settled(scenario, params, metrics, duration, tags), saturated(metrics)]
    return [line for line in lines if line]


def settled_line(metrics: Mapping[str, Any] | None, notes, open_loop: bool = False) -> str:
    """The verdict's answer to "did it settle, and if not why" (``notes``: :func:`run_notes`)."""
    if open_loop:
        return "open-loop excitation: no target to settle at (excitation metrics below)"
    metrics = metrics or {}
    for key, (what, _, _) in SETTLING.items():
        if key in metrics:
            t = metrics[key]
            if t is None:
                why = next((n for n in notes if "did not settle" in n), "")
                return f"**no** — {why or what + ' did not settle'}"
            if t == 0:
                return f"yes — {what} stayed in its band from the start (`{key}` = 0)"
            return f"yes — {what} settled at t = {t:.4g} s (`{key}`)"
    return "no settling criterion for this scenario"


def overrides_of(defaults: Any, params: Any) -> dict[str, tuple[Any, Any]]:
    """``{key: (value, default)}`` for the parameters of ``params`` that differ from
    ``defaults`` (both the scenario's parameter dataclass)."""
    import dataclasses

    if not (dataclasses.is_dataclass(defaults) and dataclasses.is_dataclass(params)):
        return {}
    now, base = dataclasses.asdict(params), dataclasses.asdict(defaults)
    return {k: (v, base.get(k)) for k, v in now.items() if v != base.get(k)}


def run_outcome(scenario, params: Any, setup, traj, info: Mapping[str, Any], metrics):
    """The :class:`~flexbed.traces.verdict.Outcome` of a finished run (for the verdict panel):
    status, metrics, notes (:func:`run_notes`, the ones ``run.json`` stores), the settled line,
    overrides, the scenario's targets and the actuator limits (``setup.limits``, else
    :func:`~flexbed.scenarios.metrics.command_limits`)."""
    from flexbed.scenarios.metrics import command_limits
    from flexbed.traces.verdict import Outcome

    duration = float(traj.time[-1] - traj.time[0]) if len(traj) else 0.0
    notes = (
        run_notes(scenario.name, info.get("parameters", {}), metrics, duration, scenario.tags)
        if metrics
        else []
    )
    targets = {}
    if setup.targets is not None and len(traj):
        try:
            targets = dict(setup.targets(traj))
        except KeyError:  # a target of a channel this run does not record
            targets = {}
    limits = setup.limits
    if limits is None:
        limits = command_limits(setup.plant.model, params)
    open_loop = OPEN_LOOP_TAG in scenario.tags
    return Outcome(
        scenario=scenario.name,
        status=str(info.get("status", "ok")),
        error=info.get("error"),
        metrics=metrics,
        notes=tuple(notes),
        overrides=overrides_of(scenario.defaults, params),
        targets=targets,
        limits=dict(limits),
        torque_per_command=dict(setup.torque_per_command),
        delivered_torque=dict(setup.delivered_torque),
        open_loop=open_loop,
        duration=duration,
        settled=settled_line(metrics, notes, open_loop),
    )
