"""Plant callbacks never change another model's forces: two plants alive at once, in every
order of installation and every pair of backends (flexbed/sim/compiled/callbacks.py)."""

from __future__ import annotations

import dataclasses
from contextlib import ExitStack

import mujoco
import numpy as np
import pytest

from flexbed.scenarios import get
from flexbed.sim.backends import select_loop


def _setup(name, **extra):
    scenario = get(name)
    return scenario.build(dataclasses.replace(scenario.defaults, duration=0.05, **extra), 0)


def _loaded(setup):
    """Put the plant at a state where its law and actuator forces are non-zero."""
    d = setup.plant.data
    d.qpos[:] = np.linspace(0.011, 0.017, len(d.qpos))
    d.qvel[:] = np.linspace(-0.3, 0.2, len(d.qvel))
    d.ctrl[:] = 2.5


def _forces(setup) -> np.ndarray:
    m, d = setup.plant.model, setup.plant.data
    mujoco.mj_forward(m, d)
    return np.concatenate([d.qfrc_passive, d.actuator_force])


def _reference(name, **extra) -> np.ndarray:
    setup = _setup(name, **extra)
    _loaded(setup)
    with setup.plant.callback_installed():
        return _forces(setup)


PAIRS = [
    ("vts.hyst_grav", "smc.fig3"),  # joint law vs hysteretic actuator + generalized force
    ("smc.fig3", "vts.hyst_grav"),
    ("vts.hyst_grav", "joint.pd"),
]


@pytest.mark.parametrize(("first", "second"), PAIRS)
@pytest.mark.parametrize("backends", [("compiled", "python"), ("python", "compiled"),
                                      ("compiled", "compiled"), ("hybrid", "python")])  # fmt: skip
def test_two_plants_keep_their_own_forces(first, second, backends):
    want = {first: _reference(first), second: _reference(second)}
    setups = {first: _setup(first), second: _setup(second)}
    with ExitStack() as stack:
        for name, backend in zip((first, second), backends, strict=True):
            active, ran = select_loop(setups[name].loop, backend)
            assert ran == backend
            stack.enter_context(active.callback_installed())
            for setup in setups.values():  # both plants evaluated while both are alive
                _loaded(setup)
            for n, setup in setups.items():
                if n == name or n == first:
                    np.testing.assert_array_equal(_forces(setup), want[n], err_msg=n)
        assert mujoco.get_mjcb_passive() is not None
    assert mujoco.get_mjcb_passive() is None
    assert mujoco.get_mjcb_act_bias() is None


def test_a_model_without_a_plant_gets_no_force_from_a_compiled_plant():
    setup = _setup("vts.hyst_grav")
    other = _setup("vts.hyst_grav")
    active, _ = select_loop(setup.loop, "compiled")
    with active.callback_installed():
        _loaded(setup)
        _loaded(other)
        assert _forces(setup)[1] != 0.0
        assert _forces(other)[1] == 0.0  # no callback of its own: MuJoCo's passive forces only
