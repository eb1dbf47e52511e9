"""The motor drives on every backend: exact motor stick and electrics, python = hybrid =
compiled bit for bit (the kernels of flexbed/sim/drive_kernels.py, wired by
flexbed/sim/compiled/drives.py), and backend=auto picks the compiled loop for them."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from test_actuator_electrics import spec_with
from test_differential import BACKENDS, _assert_same, _trajectory

from flexbed.scenarios import get
from flexbed.sim.backends import select_loop

SENS = "plant/sensors"


def _loop(name, **sets):
    scenario = get(name)
    return scenario.build(dataclasses.replace(scenario.defaults, **sets), 3).loop


def _same(make, steps):
    runs = [_trajectory(make(), backend, steps) for backend in BACKENDS]
    _assert_same(runs)
    return runs[0]


#: Open loop u = u_ff on one linear joint (joint.pd with kp = kd = 0), rotor at θ0 = 0.3.
HOLD = {"kp": 0.0, "kd": 0.0, "theta0": 0.3, "law": "linear", "dt": 1e-3}


def test_stick_below_breakaway_is_bit_identical_and_still():
    tr, loop = _same(lambda: _loop("joint.pd", **HOLD, u_ff=3.0, fc=5.0), 300)
    assert np.all(tr.channel(SENS, "motor_angle") == 0.3)
    assert loop.plant.mode() == 0.0


def test_slip_above_breakaway_is_bit_identical():
    tr, loop = _same(lambda: _loop("joint.pd", **HOLD, u_ff=30.0, fc=5.0, B_neg=3.0), 300)
    assert tr.channel(SENS, "motor_velocity")[-1] > 1.0
    assert loop.plant.mode() == 1.0


def test_stick_slip_switching_is_bit_identical():
    """Sine drive through both break-away levels (asymmetric Coulomb, Stribeck, viscous):
    several stick and slip phases, each switch at the same step on every backend."""
    sets = {"law": "linear", "k": 1e4, "D": 5.0, "B": 2.0, "B_neg": 4.0, "fc": 50.0,
            "fs": 80.0, "fc_neg": 30.0, "fs_neg": 60.0, "vs": 0.05, "amplitude": 150.0,
            "frequency": 8.0}  # fmt: skip
    tr, _ = _same(lambda: _loop("joint.sine", **sets), 2500)
    stuck = tr.channel(SENS, "motor_velocity") == 0.0
    assert np.count_nonzero(np.diff(stuck.astype(int))) >= 4  # ≥ 2 sticks and 2 slips


@pytest.mark.parametrize(
    "motor",
    [
        # current loop, clipped reference and bus, ripple and cogging on
        {"peak_current": 2.0, "bus_voltage": 20.0, "ripple": [[6, 0.05, 0.3], [12, 0.02, 1.0]],
         "cogging": [[36, 0.01, 0.0]]},
        # voltage command, clipped to the bus
        {"current_bandwidth": 0.0, "bus_voltage": 5.0, "cogging": [[18, 0.02, 0.5]]},
    ],
    ids=["current_loop", "voltage"],
)  # fmt: skip
@pytest.mark.parametrize("bar", ["keep", None], ids=["with_bar", "no_bar"])
def test_actuator_chain_is_bit_identical(tmp_path, motor, bar):
    """The actuator file's chain (electrics, motor stick, gearbox, optional bar) under VTS."""
    spec = spec_with(tmp_path, {**motor, "coulomb": 0.02, "static_friction": 0.03}, bar=bar)
    tr, loop = _same(lambda: _loop("vts.hyst_nograv", actuator=spec.path), 400)
    assert np.ptp(tr.channel(SENS, "motor_torque")) > 0.0
    assert loop.plant.current() != 0.0


def test_arm_with_an_electric_drive_per_joint_is_bit_identical():
    sets = {"actuator_1": "tree_pomegranate_160", "actuator_2": "tree_orange_80"}
    _same(lambda: _loop("arm.regulate", **sets), 300)


@pytest.mark.parametrize(
    ("name", "sets"),
    [
        ("joint.pd", {**HOLD, "u_ff": 3.0, "fc": 5.0}),
        ("vts.hyst_nograv", {"actuator": "tree_orange_80"}),
        ("arm.regulate", {"actuator_1": "tree_orange_80"}),
    ],
)
def test_auto_runs_the_drives_compiled(name, sets):
    _trajectory(_loop(name, **sets), "compiled", 2)  # numba loaded in this process
    assert select_loop(_loop(name, **sets), "auto")[1] == "compiled"


def test_python_only_friction_is_refused_with_its_own_keys(tmp_path):
    """B_neg without dry friction, and the tanh model, stay python: the refusal names them."""
    from flexbed.errors import FlexbedError
    from flexbed.runner import run_scenario

    for sets, key in (({"B_neg": 3.0}, "non-ideal: B_neg)"),
                      ({"fc": 5.0, "friction": "tanh"}, "fc/fs (friction=tanh)")):  # fmt: skip
        with pytest.raises(FlexbedError, match=key.replace("(", r"\(").replace(")", r"\)")):
            run_scenario("joint.pd", {"backend": "compiled", **{k: str(v) for k, v in
                                      sets.items()}}, out=tmp_path / key[:4])  # fmt: skip
