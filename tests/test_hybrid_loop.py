"""The hybrid loop (Python controller; compiled recording, stepping and plant) against the
Python loop: the same rows and loop state on every way a run can end (compiled/loop.py)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from controllers import ControlStep, MotorPD
from flexbed.scenarios import get
from flexbed.sim.backends import select_loop


@dataclasses.dataclass(frozen=True)
class _ListPD(MotorPD):
    """MotorPD returning plain lists, failing at its ``fail_at``-th update (no kernel: a
    subclass)."""

    fail_at: int = -1

    def step(self, t, y, state):
        u, _, w = super().step(t, y, state)
        n = int(state[0]) if len(state) else 0
        if n == self.fail_at:
            raise RuntimeError("controller failed")
        return ControlStep([float(u[0])], np.array([n + 1.0]), [float(v) for v in w])

    def initial_state(self, y0):
        return np.zeros(1)


def _setup(fail_at=-1, every=1):
    scenario = get("vts.hyst_grav")
    params = dataclasses.replace(scenario.defaults, duration=0.05, control_every=every)
    setup = scenario.build(params, 0)
    c = setup.loop.controller
    setup.loop.controller = _ListPD(c.kp, c.kd, c.theta_ref, c.u_ff, fail_at=fail_at)
    return setup


def _run(backend, fail_at=-1, every=1, chunk=7, steps=(30, 25)):
    setup = _setup(fail_at, every)
    loop, ran = select_loop(setup.loop, backend)
    assert ran == backend
    rec = setup.loop.new_recorder(chunk_size=chunk)
    error = None
    with loop.callback_installed():
        loop.start()
        try:
            for n in steps:
                loop.run(n, rec)
        except RuntimeError as exc:
            error = str(exc)
    return rec.trajectory(), setup, error


def _same(a, b):
    (ta, sa, ea), (tb, sb, eb) = a, b
    assert ea == eb
    np.testing.assert_array_equal(ta.step, tb.step)
    for group in ta.groups:
        np.testing.assert_array_equal(ta.values[group], tb.values[group], err_msg=group)
    la, lb = sa.loop.loop_state(), sb.loop.loop_state()
    assert la.step == lb.step
    np.testing.assert_array_equal(la.controller, lb.controller)
    np.testing.assert_array_equal(la.command, lb.command)
    np.testing.assert_array_equal(la.internals, lb.internals)
    np.testing.assert_array_equal(sa.plant.data.qpos, sb.plant.data.qpos)
    assert sa.plant.data.time == sb.plant.data.time


@pytest.mark.parametrize("every", [1, 3])
def test_a_controller_returning_lists_runs_as_in_the_python_loop(every):
    a = _run("python", every=every)
    b = _run("hybrid", every=every)
    assert a[2] is None
    assert len(b[0].step) == 30 + 1 + 25  # the boundary row of the second run is recorded once
    _same(a, b)


@pytest.mark.parametrize("fail_at", [0, 6, 7, 19, 40])
def test_a_controller_that_raises_leaves_the_rows_and_state_of_the_python_loop(fail_at):
    a = _run("python", fail_at=fail_at)
    b = _run("hybrid", fail_at=fail_at)
    assert a[2] == "controller failed"
    _same(a, b)


def test_a_command_of_the_wrong_size_is_refused():
    setup = _setup()

    @dataclasses.dataclass(frozen=True)
    class TwoCommands(MotorPD):
        def step(self, t, y, state):
            u, s, w = super().step(t, y, state)
            return ControlStep(np.array([u[0], u[0]]), s, w)

    c = setup.loop.controller
    setup.loop.controller = TwoCommands(c.kp, c.kd, c.theta_ref, c.u_ff)
    loop, _ = select_loop(setup.loop, "hybrid")
    with loop.callback_installed():
        loop.start()
        with pytest.raises(ValueError, match="2 values where 1 are expected"):
            loop.run(5)
