"""Exact motor stick–slip friction (flexbed.sim.motor_stick) against its definition and an
independent event-driven integration (tests/motor_stick_reference.py)."""

from __future__ import annotations

import math
from itertools import pairwise

import numpy as np
import pytest
from motor_stick_reference import MotorJoint, sample, simulate

from flexbed.errors import InvalidParameterError, OverrideError
from flexbed.runner import run_scenario

SENS = "plant/sensors"


def _trace(tmp_path, name, sets, tag="run"):
    result = run_scenario(name, {k: str(v) for k, v in sets.items()}, out_dir=tmp_path / tag)
    assert result.status == "ok"
    assert (tmp_path / tag / "trace.rrd").exists()
    return result.trajectory


#: Open loop u = u_ff on one linear joint, no load (joint.pd with kp = kd = 0).
HOLD = {"kp": 0, "kd": 0, "theta0": 0.3, "law": "linear", "dt": 1e-3, "duration": 10.0}


def test_motor_does_not_move_below_breakaway_for_10_s(tmp_path):
    """f_c = 5 > |u| = 3: the angle stays at θ0 to round-off (bit-exact here) for 10 s; the
    tanh model under the same drive creeps at v_ε atanh(u/f_s) (so the check can fail)."""
    tr = _trace(tmp_path, "joint.pd", {**HOLD, "u_ff": 3.0, "fc": 5.0})
    theta = tr.channel(SENS, "motor_angle")
    assert tr.time[-1] == pytest.approx(10.0)
    assert np.max(np.abs(theta - 0.3)) <= 1e-12
    assert np.all(tr.channel(SENS, "motor_velocity") == 0.0)
    sets = {**HOLD, "u_ff": 3.0, "fc": 5.0, "friction": "tanh", "dt": 1e-4, "duration": 0.1}
    tanh = _trace(tmp_path, "joint.pd", sets, "tanh")
    creep = 1e-3 * math.atanh(3.0 / 5.0)
    v = tanh.channel(SENS, "motor_velocity")
    assert v[-1] == pytest.approx(creep, rel=0.05)  # the link still being dragged along


def test_negative_drive_uses_the_negative_breakaway_level(tmp_path):
    """fs = 5 but fs_neg = 2: u = −3 breaks away (slides at once), u = +3 holds."""
    pos = _trace(tmp_path, "joint.pd", {**HOLD, "u_ff": 3.0, "fc": 4.0, "fs": 5.0, "fc_neg": 1.0,
                                        "fs_neg": 2.0, "duration": 0.2}, "pos")  # fmt: skip
    neg = _trace(tmp_path, "joint.pd", {**HOLD, "u_ff": -3.0, "fc": 4.0, "fs": 5.0, "fc_neg": 1.0,
                                        "fs_neg": 2.0, "duration": 0.2}, "neg")  # fmt: skip
    assert np.all(pos.channel(SENS, "motor_angle") == 0.3)
    assert neg.channel(SENS, "motor_velocity")[-1] < -0.1


#: Open-loop sine u = 150 sin(4π t) on one linear joint with asymmetric Coulomb, Stribeck and
#: viscous motor friction: four stick and four slip phases in 1 s.
SINE = {"law": "linear", "k": 1e4, "D": 5.0, "J": 1.0, "H": 2.0, "B": 2.0, "B_neg": 4.0,
        "fc": 50.0, "fs": 80.0, "fc_neg": 30.0, "fs_neg": 60.0, "vs": 0.05, "amplitude": 150.0,
        "frequency": 2.0, "duration": 1.0, "dt": 1e-4}  # fmt: skip
REF = MotorJoint(J=1.0, H=2.0, k=1e4, D=5.0, g=0.0, B=2.0, B_neg=4.0, fc=50.0, fs=80.0,
                 fc_neg=30.0, fs_neg=60.0, vs=0.05)  # fmt: skip


def test_stick_slip_matches_the_event_driven_reference(tmp_path):
    """Switching instants within 2 dt = 0.2 ms (the event is located to one step; the joint's
    stop element reproduces frictionloss switching to about 1 ms); slip velocity within
    6e-3 rad/s of a 4.4 rad/s peak (measured 5.0e-3), angles within 3e-4 rad (2.2e-4): the
    O(dt) error of the event location."""
    tr = _trace(tmp_path, "joint.sine", SINE)
    phases = simulate(REF, lambda t: 150.0 * math.sin(4.0 * math.pi * t), 1.0)
    starts = np.array([p.t0 for p in phases if p.mode == 0][1:])
    slips = np.array([p.t0 for p in phases if p.mode != 0])
    assert len(starts) == 3 and len(slips) == 4 and {p.mode for p in phases} == {0, 1, -1}
    v, t = tr.channel(SENS, "motor_velocity"), tr.time
    stuck = v == 0.0
    to_stick = t[1:][np.diff(stuck.astype(int)) == 1]
    to_slip = t[:-1][np.diff(stuck.astype(int)) == -1]
    assert len(to_stick) == len(starts) and len(to_slip) == len(slips)
    assert np.max(np.abs(to_stick - starts)) <= 2e-4
    assert np.max(np.abs(to_slip - slips)) <= 2e-4
    ref = sample(phases, t)
    assert np.max(np.abs(v - ref[:, 1])) <= 6e-3
    assert np.max(np.abs(tr.channel(SENS, "motor_angle") - ref[:, 0])) <= 3e-4
    assert np.max(np.abs(tr.channel(SENS, "link_angle") - ref[:, 2])) <= 3e-4


def test_stick_state_survives_a_snapshot_restore():
    from flexbed.runner import resolve

    scenario, params = resolve("joint.pd", {**{k: str(v) for k, v in HOLD.items()}, "u_ff": "3",
                                            "fc": "5"})  # fmt: skip
    plant = scenario.build(params, 0).loop.plant
    assert plant.mode() == 0.0
    state = plant.snapshot()
    plant.data.userdata[plant._slot] = 1.0
    with plant.callback_installed():
        plant.restore(state)
    assert plant.mode() == 0.0


def test_bad_friction_values_fail_with_one_line():
    from flexbed.runner import resolve

    with pytest.raises(InvalidParameterError, match="fs_neg >= Coulomb fc_neg"):
        resolve("joint.pd", {"fc": "5", "fc_neg": "3", "fs_neg": "2"})
    with pytest.raises(OverrideError, match="choose one of stick, tanh"):
        resolve("joint.pd", {"friction": "lugre"})


def test_motor_and_joint_stick_slip_match_the_two_element_reference(tmp_path):
    """Motor stick (exact) and the joint's hysteretic law (stop element, k_stick = 1e7) under
    u = 300 sin(4π t), against the rigid two-element event-driven reference: 20 phases with
    all four mode pairs. The joint's existing tolerance (tests/test_stick_convergence.py:
    final q within 2.5e-4 rad at k_stick = 1e7) holds (measured 1.6e-4); over the whole run
    q within 6e-4 rad (4.6e-4 of a 2.8 rad swing), x within 5.6e-5 (4.3e-5 of 0.013: the
    pre-sliding band 2c/k_stick = 2e-5 and its ringing); every motor stick onset within 2 dt,
    every reference switching of the joint within 1 ms of a switching of the stop element
    (|F| reaching c, F = τ − k x − p x³ − D ẋ from the trace)."""
    from motor_stick_reference import MotorCoulombJoint, simulate_two

    c = 100.0
    sets = {**SINE, "law": "hysteretic", "p": 1e4, "c": c, "k_stick": 1e7, "amplitude": 300.0}
    tr = _trace(tmp_path, "joint.sine", sets)
    P = MotorCoulombJoint(**{**REF.__dict__, "p": 1e4, "c": c})
    phases = simulate_two(P, lambda t: 300.0 * math.sin(4.0 * math.pi * t), 1.0)
    assert {(p.motor, p.joint) for p in phases} >= {(0, 0), (1, 0), (1, 1), (0, 1), (-1, -1)}
    t = tr.time
    ref = np.array([next((p for p in phases if p.t0 <= s <= p.t1), phases[-1]).sol(s) for s in t])
    q, x = tr.channel(SENS, "link_angle"), tr.channel(SENS, "torsion")
    assert abs(q[-1] - ref[-1, 2]) <= 2.5e-4
    assert np.max(np.abs(q - ref[:, 2])) <= 6e-4
    assert np.max(np.abs(x - (ref[:, 0] - ref[:, 2]))) <= 5.6e-5
    stuck = tr.channel(SENS, "motor_velocity") == 0.0
    to_stick = t[1:][np.diff(stuck.astype(int)) == 1]
    ref_stick = [b.t0 for a, b in pairwise(phases) if a.motor != 0 and b.motor == 0]
    assert len(to_stick) == len(ref_stick) >= 1
    assert np.max(np.abs(to_stick - ref_stick)) <= 2e-4
    xd = tr.channel(SENS, "torsion_velocity")
    F = tr.channel("plant/joint_torque", "torsion") - 1e4 * x - 1e4 * x**3 - 5.0 * xd
    slipping = np.abs(np.abs(F) - c) < 1e-6 * c
    flex_joint = t[1:][np.diff(slipping.astype(int)) != 0]
    ref_joint = [b.t0 for a, b in pairwise(phases) if (a.joint == 0) != (b.joint == 0)]
    assert len(ref_joint) >= 10
    assert max(np.min(np.abs(flex_joint - s)) for s in ref_joint) <= 1e-3
