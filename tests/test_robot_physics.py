"""Physics of transformed robots nobody here wrote (Gymnasium's pusher and walker2d).

* linear joints with k → ∞ converge to the rigid model under the same commands, like 1/k;
* the per-joint energy balance closes to the quadrature's order (dt²);
* ``robot.posture`` on pusher with gravity regulates every joint (linear laws, VTS);
* the compiled backend runs the n-joint robot bit-identically to python.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from flexbed.scenarios import get
from flexbed.scenarios.robot import RobotParams
from flexbed.sim.backends import select_loop
from flexbed.studies.robot_checks import energy_balance, gymnasium_model, rigid_convergence

pytest.importorskip("gymnasium")

PUSHER = gymnasium_model("pusher.xml")
WALKER = gymnasium_model("walker2d_v5.xml")
#: Inside every joint's range (a limit engaged at the start is a different constraint: see
#: docs/robots.md), arm bent.
PUSHER_START = {"r_elbow_flex_joint": -0.8, "r_wrist_flex_joint": -0.5}
WALKER_BENT = {
    "thigh_joint": -0.4, "leg_joint": -0.5, "foot_joint": 0.2,
    "thigh_left_joint": -0.3, "leg_left_joint": -0.6, "foot_left_joint": -0.2,
}  # fmt: skip


@pytest.mark.parametrize(
    "path, start, scale", [(PUSHER, PUSHER_START, 0.3), (WALKER, WALKER_BENT, 0.05)],
    ids=["pusher", "walker2d"],
)  # fmt: skip
def test_linear_joints_converge_to_the_rigid_robot_like_one_over_k(path, start, scale):
    errors = [rigid_convergence(path, k, 0.05, scale, start).max_error for k in (1e4, 1e5)]
    assert errors[0] < 3e-4  # measured 2.7e-5 (pusher), 1.4e-4 (walker)
    assert 8 < errors[0] / errors[1] < 12  # 1/k: measured 9.9 and 9.9


@pytest.mark.slow
def test_convergence_holds_up_to_k_1e8():
    """The error keeps falling like 1/k up to 1e8 (dt shrinks with √k: ~2 min)."""
    errors = [
        rigid_convergence(PUSHER, k, 0.01, 0.3, PUSHER_START).max_error for k in (1e6, 1e7, 1e8)
    ]
    assert errors[-1] < 1e-8
    for a, b in itertools.pairwise(errors):
        assert 7 < a / b < 13


@pytest.mark.parametrize(
    "path, start, scale",
    [(PUSHER, PUSHER_START, 0.3), (WALKER, {**WALKER_BENT, "rootz": 2.0}, 0.05)],
    ids=["pusher", "walker2d_in_the_air"],
)  # fmt: skip
def test_energy_balance_per_joint_closes_to_second_order(path, start, scale):
    runs = [energy_balance(path, 1e4, 1.0, 0.04, dt, scale, start) for dt in (4e-5, 2e-5)]
    coarse, fine = runs
    scale_j = np.max(np.abs(fine.work_in))
    assert scale_j > 1e-4  # the motors did work
    assert np.max(np.abs(fine.residual)) < 1e-6 * scale_j
    assert 3.0 < np.max(np.abs(coarse.residual)) / np.max(np.abs(fine.residual)) < 5.0
    assert abs(fine.links_residual) < 1e-6 * abs(fine.links_energy)
    # each term is there: elastic energy, the dissipation and the work into the links
    assert np.all(fine.joint_damping > 0) and np.all(fine.motor_friction >= 0)
    assert np.max(np.abs(fine.to_links)) > 0.1 * scale_j


def _run(name, params, backend, steps):
    setup = get(name).build(params, 0)
    loop = setup.loop
    active, ran = select_loop(loop, backend)
    assert ran == backend
    rec = loop.new_recorder()
    with active.callback_installed():
        active.start()
        active.run(steps, rec)
    return setup, rec.trajectory(), loop


@pytest.mark.slow
def test_posture_on_pusher_with_gravity_regulates_every_joint(tmp_path):
    """Linear joints, VTS, gravity 9.81 (the pusher's own motors, ±2 N m, cannot hold it: the
    torque limit is lifted), 3 s: every joint within 1e-3 rad of its target."""
    toml = tmp_path / "unlimited.toml"
    toml.write_text("[default]\ntorque_limit = 0\n")
    params = RobotParams(model=PUSHER, law="linear", gravity="9.81", actuators=str(toml))
    setup, traj, _ = _run("robot.posture", params, "python", 30_000)
    metrics = setup.metrics(traj)
    assert metrics["q_error_final_max"] < 1e-3, metrics
    # without torsion feedback the gravity deflection stays (the baseline is worse)
    none = RobotParams(**{**params.__dict__, "torsion_feedback": "none", "duration": 1.0})
    s2, t2, _ = _run("robot.posture", none, "python", 10_000)
    assert s2.metrics(t2)["q_error_final_max"] > 1e-3


@pytest.mark.parametrize("law", ["linear", "hysteretic"])
def test_compiled_backend_runs_the_robot_bit_identically(law):
    params = RobotParams(model=PUSHER, law=law, gravity="9.81", duration=0.05)
    runs = [_run("robot.track", params, b, 500) for b in ("python", "compiled")]
    (_, ta, la), (_, tb, lb) = runs
    for group in ta.groups:
        np.testing.assert_array_equal(ta.values[group], tb.values[group], err_msg=group)
    np.testing.assert_array_equal(la.plant.data.userdata, lb.plant.data.userdata)
    np.testing.assert_array_equal(la.loop_state().controller, lb.loop_state().controller)
    assert np.max(np.abs(ta.channel("plant/sensors", "torsion_r_shoulder_lift_joint"))) > 0
