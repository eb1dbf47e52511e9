"""A run turns MuJoCo's profiling clock off and puts it back (flexbed/sim/callbacks.py)."""

from __future__ import annotations

import ctypes
import dataclasses

import mujoco
import numpy as np
import pytest

from flexbed.scenarios import get
from flexbed.sim.backends import select_loop
from flexbed.sim.callbacks import LIBMUJOCO, profiling_timers_off

_CLOCK = ctypes.c_void_p.in_dll(LIBMUJOCO, "mjcb_time")


def _setup(name="vts.hyst_grav"):
    scenario = get(name)
    return scenario.build(dataclasses.replace(scenario.defaults, duration=0.02), 0)


def test_the_bindings_install_a_clock_that_the_plant_block_removes_and_restores():
    clock = _CLOCK.value
    assert clock, "the bindings no longer install a profiling clock: drop profiling_timers_off"
    setup = _setup()
    with setup.plant.callback_installed():
        assert _CLOCK.value is None
        setup.loop.start()
        setup.loop.run(20)
        assert all(t.duration == 0.0 for t in setup.plant.data.timer)  # nothing was timed
    assert _CLOCK.value == clock


@pytest.mark.parametrize("backend", ["python", "hybrid", "compiled"])
def test_the_clock_changes_no_bit_of_the_trajectory(backend):
    def run(timers_on: bool) -> np.ndarray:
        setup = _setup()
        loop, ran = select_loop(setup.loop, backend)
        assert ran == backend
        rec = setup.loop.new_recorder()
        with loop.callback_installed():
            if timers_on:  # put the clock back inside the block
                saved, _CLOCK.value = _CLOCK.value, _clock
            try:
                loop.start()
                loop.run(200, rec)
            finally:
                if timers_on:
                    _CLOCK.value = saved
        return rec.trajectory().values["plant/qpos"]

    _clock = _CLOCK.value
    on, off = run(True), run(False)
    assert np.array_equal(on, off)


def test_blocks_nest_and_end_in_any_order():
    clock = _CLOCK.value
    a, b = profiling_timers_off(), profiling_timers_off()
    a.__enter__()
    b.__enter__()
    a.__exit__(None, None, None)  # the outer block ends first
    assert _CLOCK.value is None
    b.__exit__(None, None, None)
    assert _CLOCK.value == clock


def test_a_clock_the_user_installed_is_left_running():
    calls = []

    def clock() -> float:
        calls.append(1)
        return 0.0

    mujoco.set_mjcb_time(clock)
    try:
        setup = _setup()
        with setup.plant.callback_installed():
            setup.loop.start()
            setup.loop.run(5)
        assert calls, "the user's clock was switched off"
    finally:
        mujoco.set_mjcb_time(None)  # the bindings put their own clock back
