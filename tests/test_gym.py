"""The Gymnasium environments: check_env for every id, seeded resets, and the env driven by the
PD law reproduces the joint.pd scenario's closed loop bit for bit."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

import flexbed  # noqa: E402
import flexbed.gym_env as fg  # noqa: E402
from flexbed.errors import InvalidParameterError  # noqa: E402
from flexbed.traces.trace import read_trace  # noqa: E402


@pytest.mark.parametrize("name", list(fg.TASKS))
def test_check_env_passes(name):
    from gymnasium.utils.env_checker import check_env

    env = gym.make(f"flexbed/{name}", init_noise=0.01)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the advice to normalise Box spaces
        check_env(env.unwrapped, skip_render_check=True)
    env.close()


def test_seeded_reset_is_reproducible_and_the_seed_matters():
    env = gym.make("flexbed/vts.hyst_grav", init_noise=0.05)
    a, _ = env.reset(seed=1)
    b, _ = env.reset(seed=1)
    c, _ = env.reset(seed=2)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    assert abs(a[0] - (-1.0)) <= 0.05  # motor angle around the scenario's theta0


def test_pd_through_the_env_equals_the_joint_pd_scenario():
    """The agent applies u = kp(θr − θ) − kd θ̇ from its observation: the link angles and the
    rewards must be the scenario's own closed loop (same plant, same step semantics)."""
    p = flexbed.params("joint.pd")
    env = gym.make("flexbed/joint.pd", max_torque=1e6)
    obs, _ = env.reset(seed=0)
    n = 300
    q, rewards = [], []
    for _ in range(n):
        theta, theta_dot = obs[0], obs[1]
        obs, r, term, trunc, _ = env.step(
            np.array([p.kp * (p.theta_ref - theta) - p.kd * theta_dot])
        )
        assert not term and not trunc
        q.append(env.unwrapped.plant.data.sensordata[env.unwrapped._links][0])
        rewards.append(r)
    ref = flexbed.run("joint.pd", duration=n * p.dt)
    np.testing.assert_array_equal(np.array(q), ref["link_angle"][1 : n + 1])
    np.testing.assert_array_equal(np.array(rewards), -((ref["link_angle"][1 : n + 1]) ** 2))


def test_actions_are_clipped_to_the_actuator_range_and_episodes_are_recorded(tmp_path):
    env = gym.make("flexbed/arm.regulate", out=tmp_path)
    env.reset(seed=0)
    for _ in range(3):
        env.step(np.array([1e9, -1e9]))
    env.close()
    meta, groups = read_trace(tmp_path / "episode-000000" / "trace.rrd")
    names, _, steps, cmd = groups["controller/command"]
    assert names == ("motor_1", "motor_2") and len(steps) == 4
    np.testing.assert_array_equal(cmd[1:], [[300.0, -100.0]] * 3)
    assert "env/reward" in groups and meta["scenario"] == "arm.regulate"


def test_record_period_keeps_every_kth_env_step_and_the_last(tmp_path):
    """record_period = 4 control periods: rows at the reset, after steps 4 and 8, and the
    truncating step 10 (dt = control period = 1e-4, duration 1e-3)."""
    env = gym.make(
        "flexbed/vts.nohyst_nograv", out=tmp_path,
        overrides={"duration": "0.001", "record_period": "0.0004"},
    )  # fmt: skip
    env.reset(seed=0)
    for _ in range(10):
        env.step(np.zeros(1))
    _, groups = read_trace(tmp_path / "episode-000000" / "trace.rrd")
    _, _, steps, _ = groups["env/reward"]
    np.testing.assert_array_equal(steps, [0, 4, 8, 10])


def test_episode_truncates_at_the_scenario_duration():
    env = gym.make("flexbed/vts.nohyst_nograv", overrides={"duration": "0.002"})
    env.reset(seed=0)
    flags = [env.step(np.zeros(1))[3] for _ in range(20)]
    assert flags == [False] * 19 + [True]


def test_bad_arguments_are_refused():
    with pytest.raises(InvalidParameterError, match="no Gymnasium task"):
        fg.FlexbedEnv("smc.fig3")
    with pytest.raises(InvalidParameterError, match="unknown sensors"):
        fg.FlexbedEnv("joint.pd", observe=("nope",))


def test_doctests_and_make_by_module_path():
    import doctest

    assert doctest.testmod(fg).failed == 0
    env = gym.make("flexbed.gym_env:flexbed/joint.pd")  # imports the module, which registers
    assert env.observation_space.shape == (3,)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_a_non_finite_action_ends_the_episode_saying_why(bad):
    """As ``flexbed run`` fails a run whose control MuJoCo would zero (docs/errors.md)."""
    env = gym.make("flexbed/joint.pd")
    obs0, _ = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(np.array([bad]))
    assert terminated and not truncated
    assert "not finite" in info["error"] and "mjWARN_BADCTRL" in info["error"]
    assert np.all(np.isfinite(obs)) and np.array_equal(obs, obs0) and reward < 0
    env.reset(seed=0)  # a new episode runs normally again
    _, reward, terminated, _, info = env.step(np.array([0.0]))
    assert not terminated and info == {} and np.isfinite(reward)
    env.close()


def test_a_mujoco_warning_inside_the_step_ends_the_episode():
    """A control MuJoCo refuses (here |u| > 1e10 via a huge actuator range) terminates."""
    env = gym.make("flexbed/joint.pd", max_torque=1e12)
    env.reset(seed=0)
    _, _, terminated, _, info = env.step(np.array([1e11]))
    assert terminated and "MuJoCo" in info["error"]
    env.close()
