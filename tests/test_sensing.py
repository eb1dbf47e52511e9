"""The sensing/actuation layer, motor friction and link load, each against its definition
(docs/sensing.md), read back from the recorded trace."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from scipy.optimize import brentq

from controllers.friction import StribeckFriction
from flexbed.errors import FlexbedError, InvalidParameterError
from flexbed.runner import run_scenario
from flexbed.sim.sensing import NOISE_BLOCK, noise_rows
from flexbed.traces.replay import replay_controller, resimulate
from flexbed.traces.trace import read_trace

MEAS, APPLIED, CMD, SENS = (
    "controller/measured",
    "actuation/applied",
    "controller/command",
    "plant/sensors",
)


def _run(tmp_path, name, sets, seed=0, duration=0.2, tag="run"):
    out = tmp_path / f"{tag}-{seed}"
    result = run_scenario(name, {k: str(v) for k, v in sets.items()}, seed=seed, out_dir=out,
                          duration=duration)  # fmt: skip
    assert result.status == "ok"
    return result.trajectory, out / "trace.rrd"


def test_ideal_layer_records_no_extra_groups(tmp_path):
    traj, _ = _run(tmp_path, "vts.hyst_grav", {}, duration=0.05)
    assert MEAS not in traj.groups and APPLIED not in traj.groups


def test_encoder_values_lie_on_the_grid_within_half_a_count(tmp_path):
    counts_m, counts_l = 2**10, 2**9
    sets = {"counts_motor": counts_m, "counts_link": counts_l, "torsion_feedback": "encoder"}
    traj, _ = _run(tmp_path, "vts.hyst_grav", sets)
    for name, counts in (("motor_angle", counts_m), ("link_angle", counts_l)):
        quantum = 2 * math.pi / counts
        meas, true = traj.channel(MEAS, name), traj.channel(SENS, name)
        n = meas / quantum
        assert np.max(np.abs(n - np.round(n))) < 1e-9
        assert np.max(np.abs(meas - true)) <= quantum / 2 * (1 + 1e-12)
        assert np.max(np.abs(meas - true)) > 0.1 * quantum  # quantisation really acted


def test_difference_and_filtered_velocity_follow_their_recurrences(tmp_path):
    every, counts = 2, 2**14
    base = {"counts_motor": counts, "control_every": every}
    traj, _ = _run(tmp_path, "vts.hyst_grav", {**base, "velocity": "difference"}, tag="d")
    rows = np.flatnonzero(traj.step % every == 0)
    T = every * 1e-4
    theta = traj.channel(MEAS, "motor_angle")[rows]
    v = traj.channel(MEAS, "motor_velocity")[rows]
    assert v[0] == 0.0
    np.testing.assert_array_equal(v[1:], (theta[1:] - theta[:-1]) / T)
    cutoff = 300.0
    sets = {**base, "velocity": "filtered", "velocity_cutoff": cutoff}
    traj, _ = _run(tmp_path, "vts.hyst_grav", sets, tag="f")
    theta = traj.channel(MEAS, "motor_angle")[rows]
    v = traj.channel(MEAS, "motor_velocity")[rows]
    a = math.exp(-cutoff * T)
    expected = np.zeros_like(v)
    for n in range(1, len(v)):
        expected[n] = a * expected[n - 1] + (1 - a) * (theta[n] - theta[n - 1]) / T
    np.testing.assert_allclose(v, expected, rtol=1e-12, atol=1e-12)


def test_torque_measurement_has_its_gain_error_and_offset(tmp_path):
    sets = {"torque_gain_error": 0.05, "torque_offset": 3.0}
    traj, _ = _run(tmp_path, "vts.hyst_grav", sets)
    true, meas = traj.channel(SENS, "motor_torque"), traj.channel(MEAS, "motor_torque")
    np.testing.assert_allclose(meas, 1.05 * true + 3.0, rtol=1e-15, atol=1e-12)


@pytest.mark.parametrize("delay", [1, 2])
def test_a_delay_of_d_periods_shifts_the_command_by_d_periods(tmp_path, delay):
    every = 3
    traj, _ = _run(tmp_path, "vts.hyst_grav", {"delay": delay, "control_every": every})
    cmd, applied = traj.channel(CMD, "motor"), traj.channel(APPLIED, "motor")
    shift = delay * every
    np.testing.assert_array_equal(applied[shift:], cmd[:-shift])
    np.testing.assert_array_equal(applied[:shift], 0.0)  # the initial command
    # and the plant received it: actuatorfrc at row k is the force applied over the step before
    np.testing.assert_array_equal(traj.channel(SENS, "motor_torque")[1:], applied[:-1])


def test_saturation_rate_limit_and_lag_follow_their_definitions(tmp_path):
    u_max, rate, lag, dt = 2500.0, 2e5, 2e-3, 1e-4
    traj, _ = _run(tmp_path, "vts.hyst_grav", {"u_max": u_max, "u_rate": rate, "u_lag": lag})
    cmd, applied = traj.channel(CMD, "motor"), traj.channel(APPLIED, "motor")
    assert np.max(np.abs(cmd)) > 2 * u_max  # the bound is active
    assert np.max(np.abs(applied)) <= u_max
    # the lag, exact for its held input: state sampled, the interval's mean applied
    decay, mean = math.exp(-dt / lag), (1 - math.exp(-dt / lag)) * lag / dt
    u_r = x = 0.0
    expected = np.empty_like(cmd)
    for k, c in enumerate(cmd):
        target = min(max(c, -u_max), u_max)
        u_r += min(max(target - u_r, -rate * dt), rate * dt)
        expected[k] = u_r + (x - u_r) * mean
        x = u_r + (x - u_r) * decay
    np.testing.assert_allclose(applied, expected, rtol=1e-12, atol=1e-9)


def test_saturation_alone_holds_the_bound_exactly(tmp_path):
    traj, _ = _run(tmp_path, "vts.hyst_grav", {"u_max": 2500.0})
    cmd, applied = traj.channel(CMD, "motor"), traj.channel(APPLIED, "motor")
    np.testing.assert_array_equal(applied, np.clip(cmd, -2500.0, 2500.0))


NOISY = {"noise_motor": 1e-4, "torque_noise": 5.0, "counts_motor": 2**17, "delay": 1}


def test_same_seed_same_trace_other_seed_other_noise(tmp_path):
    _, a = _run(tmp_path, "vts.hyst_grav", NOISY, seed=1, tag="a")
    _, b = _run(tmp_path, "vts.hyst_grav", NOISY, seed=1, tag="b")
    _, c = _run(tmp_path, "vts.hyst_grav", NOISY, seed=2, tag="c")
    ga, gb, gc = (read_trace(p)[1] for p in (a, b, c))
    for group in ga:
        for i in (1, 3):  # step and values arrays
            np.testing.assert_array_equal(ga[group][i], gb[group][i])
    meas_a = ga[MEAS][3][:, 2]
    meas_c = gc[MEAS][3][:, 2]
    assert np.all(meas_a[1:] != meas_c[1:])


def test_noise_has_its_standard_deviation_and_sources_are_independent(tmp_path):
    sigma = 2.0
    traj, _ = _run(tmp_path, "vts.hyst_grav", {"torque_noise": sigma}, duration=0.5)
    err = traj.channel(MEAS, "motor_torque") - traj.channel(SENS, "motor_torque")
    assert abs(np.std(err) / sigma - 1) < 0.05  # 5001 draws: the std's std is ~1 %
    assert abs(np.mean(err)) < 4 * sigma / math.sqrt(len(err))
    both = {"torque_noise": sigma, "noise_motor": 1e-3}
    traj2, _ = _run(tmp_path, "vts.hyst_grav", both, duration=0.5, tag="both")
    err2 = traj2.channel(MEAS, "motor_torque") - traj2.channel(SENS, "motor_torque")
    np.testing.assert_allclose(err2, err, rtol=0, atol=1e-9)  # same draws for the torque


def test_noise_rows_do_not_depend_on_how_a_run_is_split():
    whole = noise_rows(7, 2, 0, 2 * NOISE_BLOCK + 10)
    parts = np.concatenate(
        [noise_rows(7, 2, 0, 5), noise_rows(7, 2, 5, NOISE_BLOCK + 3),
         noise_rows(7, 2, NOISE_BLOCK + 3, 2 * NOISE_BLOCK + 10)]
    )  # fmt: skip
    np.testing.assert_array_equal(whole, parts)
    assert not np.array_equal(noise_rows(7, 1, 0, 10), noise_rows(7, 2, 0, 10))


def test_replay_check_is_exact_with_noise_on(tmp_path):
    _, rrd = _run(tmp_path, "vts.hyst_grav", {**NOISY, "velocity": "filtered"}, seed=3)
    deviations, _ = replay_controller(rrd)
    assert deviations and all(d.max_abs == 0.0 for d in deviations)
    deviations, _, _ = resimulate(rrd, out_dir=tmp_path / "resim")  # same seed, same draws
    assert all(d.max_abs == 0.0 for d in deviations)
    assert any(d.channel.startswith(MEAS) for d in deviations)
    # the measured stream matters: replaying the true sensors would not be exact
    _, rrd_smc = _run(tmp_path, "smc.fig3", {"counts_motor": 2**12, "noise_motor": 1e-3},
                      seed=3, tag="smc")  # fmt: skip
    deviations, _ = replay_controller(rrd_smc)
    assert all(d.max_abs == 0.0 for d in deviations)


def test_smc_gets_the_layer_on_its_encoder_and_command(tmp_path):
    counts = 2**12
    sets = {"counts_motor": counts, "velocity": "difference", "delay": 1}
    traj, _ = _run(tmp_path, "smc.fig3", sets, duration=0.5)
    n = traj.channel(MEAS, "angle") / (2 * math.pi / counts)
    assert np.max(np.abs(n - np.round(n))) < 1e-9
    cmd, applied = traj.channel(CMD, "actuator"), traj.channel(APPLIED, "actuator")
    np.testing.assert_array_equal(applied[1:], cmd[:-1])


def test_compiled_backend_refuses_a_non_ideal_layer_before_running(tmp_path):
    from flexbed.sim.compiled import UnsupportedBackendError

    out = tmp_path / "c"
    with pytest.raises(UnsupportedBackendError, match=r"counts_motor.*backend=python"):
        run_scenario("vts.hyst_grav", {"backend": "compiled", "counts_motor": "1024"},
                     out_dir=out, duration=0.01)  # fmt: skip
    assert not out.exists()
    with pytest.raises(UnsupportedBackendError, match="fc/fs"):  # the exact stick runs compiled
        run_scenario("joint.pd", {"backend": "compiled", "fc": "1", "friction": "tanh"},
                     out_dir=out, duration=0.01)  # fmt: skip


@pytest.mark.parametrize(
    "sets",
    [{"counts_motor": "-1"}, {"delay": "-2"}, {"u_lag": "-1e-3"}, {"velocity": "spline"},
     {"velocity_cutoff": "0"}, {"fs": "1", "fc": "2"},
     {"fs": "100", "v_eps": "1e-6", "friction": "tanh"}],
)  # fmt: skip
def test_bad_layer_parameters_are_refused_with_one_line(tmp_path, sets):
    with pytest.raises((FlexbedError, InvalidParameterError)) as info:
        run_scenario("vts.hyst_grav", sets, out_dir=tmp_path / "bad", duration=0.01)
    assert "\n" not in str(info.value)
    assert not (tmp_path / "bad").exists()


def test_stribeck_curve_is_reproduced_in_an_open_loop_velocity_sweep(tmp_path):
    """Constant motor torque u: the steady velocity solves u = f(v) (viscous B as damping)."""
    fric = StribeckFriction(fc=5.0, fs=8.0, vs=1.0, B=4.0, v_eps=0.01)
    sets = {"law": "linear", "kp": 0, "kd": 0, "theta0": 0, "H": 0.1, "dt": 1e-3, "fc": fric.fc,
            "fs": fric.fs, "vs": fric.vs, "B": fric.B, "v_eps": fric.v_eps}  # fmt: skip
    dry = []
    for v_target in (-0.7, 0.3, 0.7, 1.2, 2.5):
        u = fric.torque(v_target)
        traj, _ = _run(tmp_path, "joint.pd", {**sets, "u_ff": u}, duration=12.0,
                       tag=f"v{v_target}")  # fmt: skip
        v = traj.channel(SENS, "motor_velocity")[-1]
        v_root = brentq(lambda s, u=u: fric.torque(s) - u, -10, 10)
        assert v_root == pytest.approx(v_target, abs=1e-9)
        assert v == pytest.approx(v_target, rel=1e-5)
        dry.append((u - fric.B * v) * np.sign(v))  # the measured dry (Coulomb + Stribeck) part
    stribeck = [fric.fc + (fric.fs - fric.fc) * math.exp(-((v / fric.vs) ** 2))
                for v in (-0.7, 0.3, 0.7, 1.2, 2.5)]  # fmt: skip
    np.testing.assert_allclose(dry, stribeck, atol=1e-4)
    assert dry[1] > 7.7 and dry[4] < 5.01  # the sweep spans the curve from f_s down to f_c


def test_pendulum_load_is_g_cos_q_on_the_link(tmp_path):
    from flexbed import scenarios

    scenario = scenarios.get("vts.hyst_grav")
    from flexbed.overrides import apply_overrides

    for q0 in (-1.0, 0.0, 0.6):
        params = apply_overrides(scenario.defaults, {"load": "pendulum", "theta0": repr(q0)})
        setup = scenario.build(params, 0)
        plant = setup.plant
        with plant.callback_installed():
            plant.forward()
        m, d = plant.model, plant.data
        # rest, zero torsion, zero torque: only the load acts on q = θ − x
        q_ddot = d.qacc[0] - d.qacc[1]
        assert q_ddot == pytest.approx(-params.g * math.cos(q0) / params.H, rel=1e-9)
        assert d.qacc[0] == pytest.approx(0.0, abs=1e-9)
        full = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, full)
        J, H = params.J, params.H
        np.testing.assert_allclose(full, [[J + H, -H], [-H, H]], rtol=1e-12)  # link inertia H kept


def test_pendulum_load_runs_on_both_backends_with_the_same_bits():
    from flexbed.runner import evaluate

    sets = {"load": "pendulum", "g": "500", "gravity_ff": "false"}
    python = evaluate("vts.hyst_grav", sets, duration=0.05)
    compiled = evaluate("vts.hyst_grav", {**sets, "backend": "compiled"}, duration=0.05)
    assert python.status == compiled.status == "ok"
    assert python.metrics == compiled.metrics
    constant = evaluate("vts.hyst_grav", {"g": "500", "gravity_ff": "false"}, duration=0.05)
    assert constant.metrics["q_final"] != python.metrics["q_final"]  # cos q ≠ 1 on the way


def test_observer_friction_model_is_chosen_separately_from_the_plant(tmp_path):
    """With motor Coulomb/Stribeck friction, the matched observer (observer_friction=plant)
    estimates the joint torque; one that ignores the dry part (viscous) is off by about f_c."""
    sets = {"fc": 50, "fs": 80, "vs": 0.05, "v_eps": 0.01, "L": 1000, "duration": 0.6}
    errors = {}
    for kind in ("plant", "viscous"):
        traj, _ = _run(tmp_path, "vts.nohyst_nograv", {**sets, "observer_friction": kind},
                       duration=0.6, tag=kind)  # fmt: skip
        r = traj.channel("controller/internals", "r")
        tau = traj.channel("plant/joint_torque", "torsion")
        # the observer is the filter r_n = a r_{n-1} + (1 - a) τ̄_n of the interval-mean torque
        a = math.exp(-1000 * 1e-4)
        tau_f = np.zeros_like(tau)
        for n in range(1, len(tau)):
            tau_f[n] = a * tau_f[n - 1] + (1 - a) * 0.5 * (tau[n - 1] + tau[n])
        moving = np.abs(traj.channel(SENS, "motor_velocity")) > 0.5  # dry friction ≈ f_c there
        errors[kind] = float(np.sqrt(np.mean((r - tau_f)[moving] ** 2)))
    assert errors["plant"] < 0.5  # measured 0.17 N m (the interval-mean approximation)
    assert abs(errors["viscous"] - 50) < 5  # measured 49.7: the Coulomb level it ignores


def test_noise_with_a_negative_seed_is_refused_before_any_file(tmp_path):
    with pytest.raises(InvalidParameterError, match="seed >= 0"):
        run_scenario("vts.hyst_grav", {"torque_noise": "1"}, seed=-1, out_dir=tmp_path / "n",
                     duration=0.01)  # fmt: skip
    assert not (tmp_path / "n").exists()


def test_a_plugin_controller_runs_through_the_same_layer(tmp_path):
    from flexbed.cli import main

    sets = ["--set", "counts_motor=1024", "--set", "delay=1", "--set", "velocity=difference"]
    for tag, extra in (("plug", ["--controller", "plugin_controllers:pd"]), ("builtin", [])):
        args = ["run", "joint.pd", "--duration", "0.05", "--out", str(tmp_path / tag)]
        assert main([*args, *sets, *extra]) == 0
    plug, builtin = (read_trace(tmp_path / t / "trace.rrd")[1] for t in ("plug", "builtin"))
    for group in (MEAS, APPLIED, CMD):
        np.testing.assert_array_equal(plug[group][3], builtin[group][3])
    assert main(["replay", str(tmp_path / "plug" / "trace.rrd"), "--check"]) == 0


def test_gym_env_refuses_a_non_ideal_layer():
    from flexbed.gym_env import FlexbedEnv

    with pytest.raises(InvalidParameterError, match="counts_motor"):
        FlexbedEnv("vts.hyst_grav", {"counts_motor": "1024"})
