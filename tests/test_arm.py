"""Two-joint flexible arm: model, feed-forward, controller wiring, determinism, snapshots and
the end-effector benefit of torsion feedback."""

from __future__ import annotations

import math
from dataclasses import replace

import mujoco
import numpy as np
import pytest

from flexbed.analysis.stability import StabilityParams, build_A
from flexbed.runner import evaluate, run_scenario
from flexbed.scenarios import get
from flexbed.scenarios.arm import (
    PAYLOAD_RANGE,
    ArmParams,
    blend9,
    build_arm_setup,
    make_table,
)
from flexbed.sim.arm_dynamics import (
    Arm2Params,
    build_arm2,
    build_rigid_arm2,
    coupled_closed_loop,
    end_effector_positions,
    gravity_torque,
    motor_inertias,
)


def _run(params: ArmParams, kind: str, n_steps: int):
    setup = build_arm_setup(params, kind)
    rec = setup.loop.new_recorder()
    with setup.plant.callback_installed():
        setup.loop.start()
        setup.loop.run(n_steps, rec)
    return setup, rec.trajectory()


def test_model_loads_steps_and_names_its_signals():
    """Every keyframe steps 0.2 s of deterministic excitation without a MuJoCo warning."""
    m = build_arm2(Arm2Params())
    d = mujoco.MjData(m)
    for name in ("motor_angle", "motor_velocity", "motor_torque", "link_angle", "torsion"):
        for j in (1, 2):
            assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR, f"{name}_{j}") >= 0
    assert m.sensor_dim[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR, "end_effector")] == 3
    for k in range(m.nkey):
        mujoco.mj_resetDataKeyframe(m, d, k)
        for i in range(2000):
            d.ctrl[:] = (20 * math.sin(i * 1e-3), 5 * math.cos(i * 2e-3))
            mujoco.mj_step(m, d)
        assert all(w.number == 0 for w in d.warning)
    np.testing.assert_allclose(motor_inertias(m), [1.0 + 1e-6, 0.4 + 1e-6])


def test_blend_is_c4_and_tables_follow_the_reference():
    tau = np.array([0.0, 1.0])
    s, ds, dds = blend9(tau)
    np.testing.assert_allclose(s, [0, 1])
    np.testing.assert_allclose(ds, 0, atol=0)
    np.testing.assert_allclose(dds, 0, atol=0)
    # Inside: ṡ and s̈ are the derivatives of s (central differences, error O(h²) ≈ 1e-6 of
    # their scale), s rises monotonically, and s − τ⁵·126 vanishes like τ⁶ at 0 (so the 1st to
    # 4th derivatives are 0 there: C⁴), and symmetrically s(1 − τ) = 1 − s(τ).
    h = 1e-4
    grid = np.linspace(0.01, 0.99, 99)
    s_m, ds_m, _ = blend9(grid - h)
    s_p, ds_p, _ = blend9(grid + h)
    s_0, ds_0, dds_0 = blend9(grid)
    np.testing.assert_allclose((s_p - s_m) / (2 * h), ds_0, rtol=0, atol=1e-5)
    np.testing.assert_allclose((ds_p - ds_m) / (2 * h), dds_0, rtol=0, atol=1e-4)
    assert np.all(np.diff(s_0) > 0) and np.all(ds_0 > 0)
    np.testing.assert_allclose(blend9(1.0 - grid)[0], 1.0 - s_0, rtol=0, atol=1e-12)
    small = np.array([1e-3, 2e-3])
    lead = blend9(small)[0] / small**5
    assert abs(lead[0] - 126) < 1.0 and abs(lead[1] - 126) < 2.0  # s ≈ 126 τ⁵ near 0
    s_c, ds_c, dds_c = blend9(np.array([-0.5, 1.5]))  # clamped outside [0, 1]
    np.testing.assert_array_equal(s_c, [0.0, 1.0])
    np.testing.assert_array_equal(ds_c, [0.0, 0.0])
    np.testing.assert_array_equal(dds_c, [0.0, 0.0])
    # regulation: one row, u_ff = g(q_target) for the model payload, θ_r = q_target
    P = ArmParams(payload_model=0.5)
    tab = make_table(P, "regulate")
    rigid = build_rigid_arm2(replace(P.arm, payload_mass=0.5))
    np.testing.assert_allclose(tab.u_ff[0], gravity_torque(rigid, P.q_target), rtol=1e-12)
    np.testing.assert_allclose(tab.theta_ref[0], P.q_target)
    # p2p: starts at q_start with the static torque, ends at q_target; deflection shifts θ_r
    tab = make_table(replace(ArmParams(), deflection_ff=True), "p2p")
    np.testing.assert_allclose(tab.theta_ref[-1] - tab.x_ff[-1], ArmParams().q_target)
    assert np.all(np.abs(tab.x_ff[-1]) > 1e-4)


def test_controller_reads_the_link_encoder_only_where_asked():
    P = ArmParams(torsion_feedback="vts", torsion_feedback_2="encoder")
    ctl = build_arm_setup(replace(P, duration=0.01), "regulate").loop.controller
    assert "link_angle_2" in ctl.sensors and "link_angle_1" not in ctl.sensors
    assert ctl.actuators == ("motor_1", "motor_2")
    ctl = build_arm_setup(replace(ArmParams(), duration=0.01), "regulate").loop.controller
    assert not any(s.startswith(("link", "torsion")) for s in ctl.sensors)


def test_same_parameters_give_identical_trajectories():
    P = replace(ArmParams(), duration=0.3)
    a = evaluate("arm.p2p", {"duration": "0.3"}).metrics
    b = evaluate("arm.p2p", {"duration": "0.3"}).metrics
    assert a == b
    _, t1 = _run(P, "p2p", 3000)
    _, t2 = _run(P, "p2p", 3000)
    for g in t1.values:
        np.testing.assert_array_equal(t1.values[g], t2.values[g])


def test_snapshot_restore_continues_bit_identically():
    """Hysteretic laws, VTS with hysteretic inverse: the snapshot holds plant memory, observer
    and inverse memory."""
    P = ArmParams(inverse="hysteretic")
    setup = build_arm_setup(P, "p2p")
    loop = setup.loop
    with setup.plant.callback_installed():
        loop.start()
        loop.run(2000)
        snap = loop.snapshot()
        r1 = loop.new_recorder()
        loop.run(3000, r1)
        loop.restore(snap)
        r2 = loop.new_recorder()
        loop.run(3000, r2)
    t1, t2 = r1.trajectory(), r2.trajectory()
    for g in t1.values:
        np.testing.assert_array_equal(t1.values[g], t2.values[g])
    assert np.abs(t1.values["hysteresis/memory"]).max() > 0


def test_vts_recovers_the_link_pose_without_hysteresis():
    """Cubic laws, exact payload model: at rest u = τ = g(q), x̃ = h⁻¹(τ) = x, so
    Kp (q_r − θ + x̃) = g(q) − g(q_r) forces q = q_r. Measured 6e-9 rad after 3 s."""
    m = evaluate("arm.regulate", {"law_1": "cubic", "law_2": "cubic"}).metrics
    assert abs(m["q_final_error_1"]) < 1e-6 and abs(m["q_final_error_2"]) < 1e-6
    assert m["ee_error_final"] < 1e-6


@pytest.mark.parametrize("scenario", ["arm.regulate", "arm.p2p"])
def test_end_effector_error_with_vts_is_below_no_torsion_feedback(scenario):
    """Default arm (hysteretic joints, 1 kg payload): measured final EE error none 3.9 / 3.1 mm,
    vts 0.12 / 0.47 mm (regulate / p2p); the p2p tracking maximum 3.7 mm vs 0.47 mm."""
    none = evaluate(scenario, {"torsion_feedback": "none"})
    vts = evaluate(scenario, {"torsion_feedback": "vts"})
    assert none.status == vts.status == "ok"
    assert vts.metrics["ee_error_final"] < 0.25 * none.metrics["ee_error_final"]
    assert vts.metrics["ee_error_max"] < 0.5 * none.metrics["ee_error_max"]
    assert none.metrics["ee_error_final"] > 2e-3  # gravity deflection the baseline leaves


def test_payload_uncertainty_for_campaigns():
    sc = get("arm.p2p")
    assert sc.uncertainty is not None
    for seed in range(5):
        over = sc.uncertainty.sample(seed)
        assert PAYLOAD_RANGE[0] <= float(over["payload_mass"]) <= PAYLOAD_RANGE[1]
        assert over == sc.uncertainty.sample(seed)
    assert set(sc.uncertainty.corners) == {"empty", "max"}


def test_coupled_linearisation_reduces_to_the_paper_matrix_for_one_joint():
    """N = 1, no gravity stiffness: the state order [q, q̇, θ, θ̇, x̃] and entries of (35)."""
    sp = StabilityParams(J=1.0, H=2.0, D=5.0, Kp=1e4, Kd=200.0, k=1e4, L=10.0, B=0.5)
    A = coupled_closed_loop(
        np.array([[2.0]]),
        np.zeros((1, 1)),
        np.array([1.0]),
        np.array([1e4]),
        np.array([5.0]),
        np.array([0.5]),
        np.array([1e4]),
        np.array([200.0]),
        np.array([10.0]),
        ["vts"],
    )
    np.testing.assert_allclose(A, build_A(sp), rtol=1e-14)


def test_run_writes_figures_and_reports_inertia_bounds(tmp_path):
    res = run_scenario("arm.regulate", {}, out_dir=tmp_path / "r", duration=0.05)
    for name in ("joint_angles", "torsions", "end_effector"):
        assert (tmp_path / "r" / f"{name}.png").is_file()
    m = res.metrics
    assert 0 < m["H_min_1"] < m["H_max_1"] and 0 < m["H_min_2"] < m["H_max_2"]


@pytest.mark.parametrize("kind", ["regulate", "p2p"])
@pytest.mark.parametrize("payload", [0.0, 2.0])
def test_vts_arm_converges_over_the_payload_range(kind, payload):
    """Coupled arm, vts on both joints, payload at the ends of the campaign range while the
    feed-forward assumes 1 kg: the arm comes to rest (|θ̇|, |q̇| < 1e-3 rad/s over the last
    0.5 s) within 2 mm of the target; the residual is the gravity feed-forward error over Kp
    (measured 1.2 mm at 0 kg, 0.4 mm at 2 kg for p2p)."""
    P = get(f"arm.{kind}").defaults
    _, tr = _run(replace(P, payload_mass=payload), kind, round(P.duration / P.dt))
    late = tr.time >= tr.time[-1] - 0.5
    for j in (1, 2):
        for sig in ("motor_velocity", "link_velocity"):
            assert np.abs(tr.channel("plant/sensors", f"{sig}_{j}")[late]).max() < 1e-3
    ee = np.column_stack([tr.channel("plant/sensors", f"end_effector[{i}]") for i in range(3)])
    rigid = build_rigid_arm2(P.arm)
    target = end_effector_positions(rigid, P.q_target[None, :])[0]
    assert np.linalg.norm(ee[-1] - target) < 2e-3
