"""The benchmark's scores of one run, from its trajectory, and the per-run campaign task.

With e_j = q_j − q_ref,j the link error of joint j (θ_r = 0 in the joint cases, the arm's
targets, the robot's posture), ‖·‖ the Euclidean norm over joints, x the true torsion, x̂ the
controller's ``x_hat`` internal and u the commanded motor torque(s):

================  =====  ===========================================================
metric            unit   definition
================  =====  ===========================================================
rms_error         rad    RMS over the run of ‖e‖ (dominated by the initial step)
tail_rms_error    rad    RMS of ‖e‖ over the second half of the run (regulation quality)
final_error       rad    max_j |e_j| at the last step
settling_time     s      first time after which ‖e‖ < 1e-3 rad for good (null: never)
peak_torsion      rad    max over the run and joints of |x_j|
effort            N m    RMS over the run of ‖u‖
chattering        N m    RMS of the per-step change of u over the second half of the run
peak_command      N m    max |u_j|
saturated         –      1 if peak_command > ``U_RATED`` (assumed 5·10⁴ N m), else 0
observer_rms      rad    RMS over the run of ‖x̂ − x‖ (entries that log x_hat)
observer_final    rad    max_j |x̂_j − x_j| at the last step
================  =====  ===========================================================
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from typing import Any

import numpy as np

from flexbed.scenarios.metrics import time_to_band
from flexbed.traces.channels import COMMAND_GROUP

__all__ = ["METRICS", "U_RATED", "bench_sample", "score"]

SETTLE_BAND = 1e-3
U_RATED = 5e4
METRICS = {
    "rms_error": "rad",
    "tail_rms_error": "rad",
    "final_error": "rad",
    "settling_time": "s",
    "peak_torsion": "rad",
    "effort": "N m",
    "chattering": "N m",
    "peak_command": "N m",
    "saturated": "-",
    "observer_rms": "rad",
    "observer_final": "rad",
}


def _joint_suffixes(names: tuple[str, ...]) -> list[str]:
    """``[""]`` for one joint, ``["_1", "_2", …]`` for an arm."""
    return [n[len("link_angle") :] for n in names if n.startswith("link_angle")]


def _reference(params: Mapping[str, Any], j: int, n: int) -> float:
    """Joint ``j``'s link target: the arm's ``q{j}_target``, the robot's ``posture`` (given
    explicitly: the suite names it), else ``theta_ref`` (0)."""
    key = f"q{j + 1}_target"
    if n > 1 and key in params:
        return float(params[key])
    posture = params.get("posture")
    if n > 1 and posture:
        values = posture if isinstance(posture, (tuple, list)) else str(posture).split(",")
        return float(values[j])
    return float(params.get("theta_ref", 0.0))


def score(traj, params: Mapping[str, Any]) -> dict[str, float | None]:
    """The metrics above of one trajectory (``params``: the run's resolved parameters)."""
    t = traj.time
    sensors = traj.groups["plant/sensors"]
    suffixes = _joint_suffixes(sensors)
    n = len(suffixes)
    e = np.stack(
        [traj.channel("plant/sensors", f"link_angle{s}") - _reference(params, j, n)
         for j, s in enumerate(suffixes)]
    )  # fmt: skip
    x = np.stack([traj.channel("plant/sensors", f"torsion{s}") for s in suffixes])
    cmd = traj.groups[COMMAND_GROUP]
    u = np.stack([traj.channel(COMMAND_GROUP, c) for c in cmd])
    norm_e = np.sqrt(np.sum(e * e, axis=0))
    half = u[:, len(t) // 2 :]
    du = np.diff(half, axis=1)
    out: dict[str, float | None] = {
        "rms_error": float(np.sqrt(np.mean(norm_e**2))),
        "tail_rms_error": float(np.sqrt(np.mean(norm_e[len(t) // 2 :] ** 2))),
        "final_error": float(np.max(np.abs(e[:, -1]))),
        "settling_time": time_to_band(t, norm_e, SETTLE_BAND),
        "peak_torsion": float(np.max(np.abs(x))),
        "effort": float(np.sqrt(np.mean(np.sum(u * u, axis=0)))),
        "chattering": float(np.sqrt(np.mean(np.sum(du * du, axis=0)))) if du.size else 0.0,
        "peak_command": float(np.max(np.abs(u))),
    }
    out["saturated"] = 1.0 if out["peak_command"] > U_RATED else 0.0  # type: ignore[operator]
    internals = traj.groups.get("controller/internals", ())
    if all(f"x_hat{s}" in internals for s in suffixes):
        xh = np.stack([traj.channel("controller/internals", f"x_hat{s}") for s in suffixes])
        d = xh - x
        out["observer_rms"] = float(np.sqrt(np.mean(np.sum(d * d, axis=0))))
        out["observer_final"] = float(np.max(np.abs(d[:, -1])))
    return {k: (v if v is None or math.isfinite(v) else None) for k, v in out.items()}


def bench_sample(scenario: str, base: Mapping[str, str], sample, duration: float | None):
    """Campaign task: run one sample and score it (a row of :mod:`flexbed.studies.campaign`)."""
    from flexbed.runner import evaluate
    from flexbed.studies.campaign_pool import sample_row

    t0 = time.perf_counter()
    metrics: dict[str, Any] = {}
    try:
        ev = evaluate(scenario, {**base, **sample.overrides}, seed=sample.seed, duration=duration)
        status, error = ev.status, ev.error
        if ev.trajectory is not None and len(ev.trajectory):
            with np.errstate(all="ignore"):
                metrics = score(ev.trajectory, ev.parameters)
    except Exception as exc:  # a plug-in that does not fit this plant, a build error
        status, error = "failed", f"{type(exc).__name__}: {exc}"
    return sample_row(sample, status, error, metrics, time.perf_counter() - t0)
