"""Timing primitives of ``flexbed bench``: a bare ``mj_step`` loop of a scenario's model with
its compliant hinges as native linear spring–dampers, and a scenario's closed loop on a backend
(per-step wall time; best of several calls with :func:`best_of`)."""

from __future__ import annotations

import copy
import time

import mujoco

from flexbed import scenarios


def best_of(fn, repeats: int) -> float:
    return min(fn() for _ in range(repeats))


def linear_stiffness(op) -> float:
    parts = getattr(op, "parts", (op,))
    return float(sum(getattr(p, "k", 0.0) for p in parts)) or 1.0


def bare_model(setup) -> mujoco.MjModel:
    """The scenario's model with each compliant hinge as a native linear spring–damper."""
    m = copy.copy(setup.plant.model)
    for cj in setup.plant.joints:
        jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, cj.joint)
        m.jnt_stiffness[jid] = linear_stiffness(cj.law.torsion_map)
        m.dof_damping[m.jnt_dofadr[jid]] = cj.law.damping
    return m


def time_bare(model: mujoco.MjModel, n: int, clock: bool = True) -> float:
    """Per-step wall time of a bare ``mj_step`` loop, with or without the profiling clock."""
    from contextlib import nullcontext

    from flexbed.sim.callbacks import profiling_timers_off

    d = mujoco.MjData(model)
    step = mujoco.mj_step
    with nullcontext() if clock else profiling_timers_off():
        t0 = time.perf_counter()
        for _ in range(n):
            step(model, d)
        return (time.perf_counter() - t0) / n


def run_timed(name: str, params, n: int, backend: str, record: bool, laws: bool = True):
    """``(per-step wall time, recorder or None)`` of ``n`` steps of ``name``'s closed loop on
    ``backend``. ``laws=False`` (for timing only) runs it without the plant's callbacks: the
    same MuJoCo pipeline, controller, recording and stepping, with no joint law, generalized
    force or actuator hysteresis evaluated (the model's own forces only; the memory commit
    still runs), so that the loop's cost and the laws' cost can be told apart."""
    from flexbed.runner import active_loop
    from flexbed.sim.callbacks import profiling_timers_off

    setup = scenarios.get(name).build(params, 0)
    loop = active_loop(setup.loop, backend)
    rec = setup.loop.new_recorder() if record else None
    with loop.callback_installed() if laws else profiling_timers_off():
        loop.start()
        t0 = time.perf_counter()
        loop.run(n, rec)
        return (time.perf_counter() - t0) / n, rec


def time_loop(
    name: str, params, n: int, backend: str, record: bool, laws: bool = True
) -> float:
    """Per-step wall time of :func:`run_timed`."""
    return run_timed(name, params, n, backend, record, laws)[0]
