"""Fill numba's disk cache with every compiled function, then mark it ready.

``python -m flexbed.studies.kernel_warmup [LOCK]`` (started in the background by
:func:`flexbed.sim.kernel_cache.start_warm_up`, or waited for by
:func:`~flexbed.sim.kernel_cache.compile_now`): imports the
compiled callbacks, runs a few steps of ``smc.fig3`` (a hysteretic actuator and a generalized
force) and ``vts.hyst_grav`` (a compliant joint with memory) on the compiled and the hybrid
loops, and calls the plant dispatchers that the Python side calls. Every compiled function has
one signature for every scenario (arrays, ints, floats), so this compiles all of them; the
marker :func:`flexbed.sim.kernel_cache.ready` then holds for the current sources.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

__all__ = ["warm_up"]

_SCENARIOS = ("smc.fig3", "vts.hyst_grav")


def warm_up() -> float:
    """Compile (or load) every compiled function; mark the cache ready; the seconds taken."""
    t0 = time.perf_counter()
    from flexbed import scenarios
    from flexbed.sim import kernel_cache
    from flexbed.sim.compiled import compile_loop, hybrid_loop
    from flexbed.sim.compiled.kernels import (
        actuator_force,
        plant_commit,
        plant_hold_speed,
        plant_passive,
    )

    for name in _SCENARIOS:
        scenario = scenarios.get(name)
        for make in (compile_loop, hybrid_loop):
            setup = scenario.build(scenario.defaults, 0)
            loop = make(setup.loop)
            with loop.callback_installed():
                loop.start()
                loop.run(3, setup.loop.new_recorder())
        prog = loop.plant_program
        d = setup.plant.data
        user, qfrc = d.userdata.copy(), d.qfrc_passive.copy()
        plant_passive(prog.cfg, prog.par, d.qpos, d.qvel, qfrc, user, d.ctrl)
        actuator_force(prog.cfg, prog.par, d.qpos, d.ctrl, user, 0)
        plant_hold_speed(prog.cfg, d.qvel, user)
        plant_commit(prog.cfg, prog.par, d.qpos, d.qvel, d.ctrl, user)
    seconds = time.perf_counter() - t0
    kernel_cache.mark_ready(seconds)
    return seconds


def main(argv: list[str]) -> int:
    lock = Path(argv[0]) if argv else None
    if lock is not None:  # in the background: the run that started it has the foreground
        try:
            os.nice(5)
        except OSError:
            pass
    try:
        warm_up()
    finally:
        if lock is not None:
            lock.unlink(missing_ok=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
