"""One line for a run that did not settle, with the likely reason when the scenario knows it.

A run can be numerically fine (status ``ok``) and still not do what a regulation scenario is
for: reach its target and stay there. :func:`not_settled` reads the run's settling metrics
(``None`` = never settled inside the run) and the resolved parameters and says which signal
did not settle, where it ended and, for the causes measured in ``docs/vts-claims.md``, why.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

__all__ = ["OPEN_LOOP_TAG", "not_settled"]

#: settling metric -> (what did not settle, final-value metric, band)
SETTLING: dict[str, tuple[str, str, str]] = {
    "settling_time_q": ("link angle q", "q_final", "1e-3 rad of the target"),
    "time_to_band": ("link angle x1", "x1_final", "1e-2 rad of 0"),
    "ee_settling_time": ("end effector", "ee_error_final", "1 mm of the reference"),
}

#: The scenario tag of runs without a target to settle at (open-loop excitation).
OPEN_LOOP_TAG = "open-loop"


def _reason(scenario: str, params: Mapping[str, Any]) -> str | None:
    """The likely cause, for the cases measured in docs/vts-claims.md (one joint)."""
    if not scenario.startswith(("vts.", "joint.")):
        return None
    laws = [params.get(k) for k in ("law", "law_1", "law_2") if k in params]
    sticking = any(law in ("hysteretic", "dahl") for law in laws)
    feedback = params.get("torsion_feedback")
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


def not_settled(
    scenario: str,
    params: Mapping[str, Any],
    metrics: Mapping[str, Any],
    duration: float,
    tags: tuple[str, ...] = (),
) -> str | None:
    """The line to print when the run did not settle, else None (always None for a scenario
    tagged :data:`OPEN_LOOP_TAG`)."""
    if OPEN_LOOP_TAG in tags:
        return None
    for key, (what, final, band) in SETTLING.items():
        if key in metrics and metrics[key] is None:
            end = metrics.get(final)
            at = f" (ends at {final} = {end:.4g})" if isinstance(end, float) else ""
            line = f"{what} did not settle within {band} in {duration:g} s{at}"
            reason = _reason(scenario, params)
            return line + (f"; likely reason: {reason}" if reason else "")
    return None
