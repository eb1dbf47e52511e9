"""Per-step cost of a transformed robot (Gymnasium's 7-joint pusher) against bare MuJoCo.

Measured side by side in one process, best of ``repeats``, interleaved:

* ``bare``: a Python ``mj_step`` loop of the *same transformed model* (18 dofs) with every
  torsion hinge as MuJoCo's native linear spring–damper (k of the law's elastic part, its D),
  no callback, no control, no recording — with and without the bindings' profiling clock
  (:func:`flexbed.studies.bench_timing.time_bare`);
* ``python``, ``hybrid``, ``compiled``: ``robot.posture`` on that model (hysteretic laws, VTS
  on every joint, recording every step), each backend.

``flexbed bench robot.posture`` runs it (result under ``robot`` in ``bench.json``);
``python -m flexbed.studies.bench_robot`` prints the table.
"""

from __future__ import annotations

from typing import Any

from flexbed import scenarios
from flexbed.scenarios.robot import RobotParams
from flexbed.studies.bench_timing import bare_model, time_bare, time_loop
from flexbed.studies.robot_checks import gymnasium_model

__all__ = ["ROBOT_BENCHES", "bench_pusher"]


def bench_pusher(steps: int = 20_000, repeats: int = 3) -> dict[str, Any]:
    """The table row of the transformed pusher (module doc)."""
    name = "robot.posture"
    params = RobotParams(model=gymnasium_model("pusher.xml"), duration=steps * 1e-4 + 0.01)
    bare = bare_model(scenarios.get(name).build(params, 0))
    times: dict[str, list[float]] = {k: [] for k in ("bare", "bare_off", "python", "hybrid",
                                                      "compiled")}  # fmt: skip
    for backend in ("hybrid", "compiled"):  # compile and warm the kernels first
        time_loop(name, params, 100, backend, True)
    for _ in range(repeats):
        times["bare"].append(time_bare(bare, steps))
        times["bare_off"].append(time_bare(bare, steps, clock=False))
        for backend in ("python", "hybrid", "compiled"):
            n = steps if backend != "python" else max(steps // 4, 1000)
            times[backend].append(time_loop(name, params, n, backend, True))
    best = {k: min(v) for k, v in times.items()}
    out: dict[str, Any] = {
        "scenario": "robot.posture on gymnasium pusher.xml (7 joints, hysteretic, vts)",
        "nq": int(bare.nq),
        "steps": steps,
        "bare_us": best["bare"] * 1e6,
        "bare_clock_off_us": best["bare_off"] * 1e6,
    }
    for backend in ("python", "hybrid", "compiled"):
        out[f"{backend}_us"] = best[backend] * 1e6
        out[f"{backend}_ratio"] = best[backend] / best["bare"]
        out[f"{backend}_ratio_clock_off"] = best[backend] / best["bare_off"]
    return out


#: Scenario names ``flexbed bench`` hands to this module (robot.posture: on pusher, not arm3).
ROBOT_BENCHES = {"robot.posture": bench_pusher}


def format_row(r: dict[str, Any]) -> str:
    return (
        f"{r['scenario']}: bare {r['bare_us']:.2f} µs (clock off {r['bare_clock_off_us']:.2f}); "
        + "; ".join(
            f"{b} {r[f'{b}_us']:.2f} µs = {r[f'{b}_ratio']:.2f}× bare "
            f"({r[f'{b}_ratio_clock_off']:.2f}× clock off)"
            for b in ("python", "hybrid", "compiled")
        )
    )


if __name__ == "__main__":  # pragma: no cover
    print(format_row(bench_pusher()))
