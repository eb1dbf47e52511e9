"""flexbed scenarios as Gymnasium environments (optional extra ``gym``).

>>> import gymnasium as gym
>>> import flexbed.gym_env  # registers the flexbed/<scenario> ids
>>> env = gym.make("flexbed/vts.hyst_grav")
>>> obs, info = env.reset(seed=0)
>>> obs.shape, env.action_space.shape
((3,), (1,))

Registered ids: ``flexbed/<scenario>`` for :data:`TASKS` (the single-joint scenarios and the
arm regulation). One environment step is one control period of the scenario
(``control_every · dt``), with the action held as the actuator command over it; an episode is
the scenario's ``duration`` (then ``truncated``).

* **Observation** – the motor-side sensors (``motor_angle``, ``motor_velocity``,
  ``motor_torque``; per joint for the arm), or the sensors named in ``observe=``.
  float64, unbounded.
* **Action** – the motor torque [N m] per motor actuator, clipped to the actuator's
  ``ctrlrange`` (the arm: ±300, ±100), or to ±``max_torque`` where the model leaves it unlimited
  (the single joint: ±10⁴ by default).
* **Reward** – ``−Σ_j (q_j − q_ref,j)²`` [rad²] with the link angles ``q_j`` after the step and
  the scenario's reference (``theta_ref`` for ``joint.pd``, 0 for the VTS cases, ``q_target``
  for ``arm.regulate``).
* **Termination** – a link error ``|q_j − q_ref,j|`` above ``max_error`` (default π rad) or a
  diverged simulation (``info["error"]`` says why; the observation is then the last finite one
  and the reward ``−n_links · max_error²``).
* **Reset** – the scenario's initial state; with ``init_noise > 0`` each motor angle and its
  link move together by ``U(−init_noise, init_noise)`` rad from the seeded ``np_random``.
* **Recording** – ``out=`` (``record_dir=``, deprecated) writes one Rerun trace per episode
  (``episode-000000/trace.rrd``: all sensors, the commands and ``env/reward``): a row at the
  reset and after every ``record_period`` (default: every step), and the episode's last row.

The plant is the scenario's, with its hysteresis and gravity; ``--set``-style ``overrides``
change its parameters (``gym.make("flexbed/joint.pd", overrides={"H": "0.5"})``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from controllers import Controller, ControlStep
from controllers.vts import MOTOR_SIDE_SENSORS
from flexbed import scenarios
from flexbed.deprecation import deprecated_alias
from flexbed.errors import InvalidParameterError, SimulationError
from flexbed.overrides import apply_overrides
from flexbed.sim.mjwarnings import raise_on_warnings
from flexbed.sim.sensing import nonideal_keys
from flexbed.sim.simulation import ClosedLoop, LoopState
from flexbed.traces.channels import COMMAND_GROUP
from flexbed.traces.recording import Recorder

__all__ = ["TASKS", "FlexbedEnv", "Task", "register_envs"]

_MOTOR_SIDE = MOTOR_SIDE_SENSORS


@dataclass(frozen=True)
class Task:
    """A scenario's reinforcement-learning task: which signals and what reference."""

    observe: tuple[str, ...]
    actuators: tuple[str, ...]
    links: tuple[str, ...]
    reference: Callable[[Any], np.ndarray]


_JOINT = Task(_MOTOR_SIDE, ("motor",), ("link_angle",), lambda p: np.array([0.0]))
_ARM = Task(
    tuple(f"{s}_{j}" for j in (1, 2) for s in _MOTOR_SIDE),
    ("motor_1", "motor_2"),
    ("link_angle_1", "link_angle_2"),
    lambda p: np.asarray(p.q_target, dtype=float),
)

#: The registered tasks, by scenario name.
TASKS: dict[str, Task] = {
    "joint.pd": Task(
        _JOINT.observe, _JOINT.actuators, _JOINT.links, lambda p: np.array([p.theta_ref])
    ),
    **{name: _JOINT for name in scenarios.names() if name.startswith("vts.")},
    "arm.regulate": _ARM,
}


@dataclass(frozen=True)
class _Held(Controller):
    """The agent's action as a controller: its state is the command, returned unchanged."""

    actuators: tuple[str, ...]
    sensors = ()
    internal_names = ()

    def initial_state(self, y0: np.ndarray) -> np.ndarray:
        return np.zeros(len(self.actuators))

    def step(self, t: float, y: np.ndarray, state: np.ndarray) -> ControlStep:
        return ControlStep(state, state, np.zeros(0))


class FlexbedEnv(gym.Env):
    """A flexbed scenario's plant driven by an agent's motor torques (see module doc)."""

    metadata = {"render_modes": []}  # noqa: RUF012 (gymnasium's convention)
    record_dir = deprecated_alias("out", "record_dir")

    def __init__(
        self,
        scenario: str,
        overrides: Mapping[str, str] | None = None,
        observe: tuple[str, ...] | None = None,
        max_torque: float = 1e4,
        max_error: float = math.pi,
        init_noise: float = 0.0,
        out: str | Path | None = None,
        record_dir: str | Path | None = None,
    ) -> None:
        if record_dir is not None:
            import warnings

            if out is not None:
                raise TypeError("FlexbedEnv() got both record_dir= (deprecated) and out=")
            warnings.warn(
                "FlexbedEnv(record_dir=...) is deprecated; use out=...",
                DeprecationWarning,
                stacklevel=2,
            )
            out = record_dir
        if scenario not in TASKS:
            raise InvalidParameterError(
                f"no Gymnasium task for scenario '{scenario}'; tasks: {', '.join(TASKS)}"
            )
        for name, v in (("max_torque", max_torque), ("max_error", max_error)):
            if not (math.isfinite(v) and v > 0):
                raise InvalidParameterError(f"need {name} > 0, got {v}")
        if not (math.isfinite(init_noise) and init_noise >= 0):
            raise InvalidParameterError(f"need init_noise >= 0, got {init_noise}")
        self.task = TASKS[scenario]
        self.scenario = scenario
        self.params = apply_overrides(scenarios.get(scenario).defaults, dict(overrides or {}))
        setup = scenarios.get(scenario).build(self.params, 0)
        if setup.loop.sensing is not None and not setup.loop.sensing.ideal:
            raise InvalidParameterError(
                "the Gymnasium env observes the true sensors and does not model the sensing/"
                f"actuation layer ({', '.join(nonideal_keys(self.params))}); unset those keys"
            )
        self.every = setup.loop.control_every
        #: environment steps between recorded rows (record_period ÷ control period)
        self.record_stride = max(1, getattr(self.params, "record_every", 1) // self.every)
        self.n_steps = max(1, round(setup.duration / (setup.plant.model.opt.timestep * self.every)))
        self.loop = ClosedLoop(setup.plant, _Held(self.task.actuators))
        self.plant = setup.plant
        groups = self.loop.channel_groups()
        sensors = groups["plant/sensors"]
        observe = tuple(observe or self.task.observe)
        missing = [s for s in (*observe, *self.task.links) if s not in sensors]
        if missing:
            raise InvalidParameterError(
                f"unknown sensors {', '.join(missing)}; sensors: {', '.join(sensors)}"
            )
        self._obs = np.array([sensors.index(s) for s in observe], dtype=np.intp)
        self._links = np.array([sensors.index(s) for s in self.task.links], dtype=np.intp)
        self.reference = self.task.reference(self.params)
        m = self.plant.model
        lo, hi = [], []
        for aid in self.loop.actuator_index:
            limited = bool(m.actuator_ctrllimited[aid])
            lo.append(m.actuator_ctrlrange[aid][0] if limited else -max_torque)
            hi.append(m.actuator_ctrlrange[aid][1] if limited else max_torque)
        self.action_space = gym.spaces.Box(np.array(lo), np.array(hi), dtype=np.float64)
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, (len(observe),), np.float64)
        self.observe = observe
        self.max_error = max_error
        self.init_noise = init_noise
        self.out = None if out is None else Path(out)
        self._motor_qpos = [
            int(m.jnt_qposadr[j])
            for j in range(m.njnt)
            if (m.joint(j).name or "").startswith("motor")
        ]
        self._initial = self.plant.snapshot()
        self._episode = -1
        self._writer: Any = None
        self._recorder: Recorder | None = None
        self._k = 0

    # -- helpers ---------------------------------------------------------------------------------
    def _observation(self) -> np.ndarray:
        return self.plant.data.sensordata[self._obs].astype(np.float64)

    def _open_trace(self) -> None:
        from flexbed.traces.trace import TraceWriter

        self._close_trace()
        if self.out is None:
            return
        out = self.out / f"episode-{self._episode:06d}"
        out.mkdir(parents=True, exist_ok=True)
        groups = {
            "plant/sensors": self.loop.channel_groups()["plant/sensors"],
            COMMAND_GROUP: self.task.actuators,
            "env/reward": ("reward",),
        }
        self._recorder = Recorder(groups, chunk_size=1000)
        info = {"scenario": self.scenario, "gymnasium": True, "episode": self._episode}
        self._writer = TraceWriter(out / "trace.rrd", groups, info, model=None)
        self._recorder.sink = self._writer.send

    def _record(self, command: np.ndarray, reward: float, last: bool = False) -> None:
        """The row after environment step ``self._k`` when it is kept: every
        ``record_stride``-th and the episode's last."""
        if self._recorder is None or not (last or self._k % self.record_stride == 0):
            return
        d = self.plant.data
        self._recorder.extend(
            np.array([d.time]),
            np.array([round(d.time / self.plant.model.opt.timestep)]),
            {
                "plant/sensors": d.sensordata[None, :].copy(),
                COMMAND_GROUP: command[None, :],
                "env/reward": np.array([[reward]]),
            },
        )

    def _close_trace(self) -> None:
        if self._writer is not None:
            self._recorder.flush()
            self._writer.close()
        self._writer, self._recorder = None, None

    # -- the Gymnasium interface -----------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self._episode += 1
        with self.loop.callback_installed():
            self.plant.restore(self._initial)
            self.plant.clear_warnings()  # a new episode starts with no warning counted
            if self.init_noise > 0:
                d = self.plant.data
                for adr in self._motor_qpos:
                    d.qpos[adr] += self.np_random.uniform(-self.init_noise, self.init_noise)
                self.plant.forward()
            self.loop.start()
        self._k = 0
        self._open_trace()
        self._record(np.zeros(len(self.task.actuators)), 0.0)
        return self._observation(), {}

    def step(self, action):
        """One control period. A non-finite action, a MuJoCo warning (e.g. MuJoCo zeroing a
        control) or a diverged state ends the episode: ``terminated`` with ``info["error"]``
        saying why, as ``flexbed run`` fails such a run (docs/errors.md)."""
        raw = np.asarray(action, dtype=np.float64).reshape(-1)
        info: dict[str, Any] = {}
        obs_before = self._observation()
        penalty = -float(self.max_error**2 * len(self._links))
        if not np.all(np.isfinite(raw)):
            info["error"] = (
                f"the action {raw.tolist()} is not finite: MuJoCo would zero every control "
                "(mjWARN_BADCTRL) and carry on, so the episode ends here"
            )
            self._close_trace()
            return obs_before, penalty, True, False, info
        u = np.clip(raw, self.action_space.low, self.action_space.high)
        state = self.loop.loop_state()
        self.loop.set_loop_state(LoopState(u.copy(), state.command, state.internals, state.step))
        try:
            with self.loop.callback_installed():
                self.loop.run(self.every)
            raise_on_warnings(self.plant.model, self.plant.data, self.plant.warnings)
        except SimulationError as exc:  # diverged, or a MuJoCo warning
            info["error"] = str(exc)
            self._close_trace()
            return obs_before, penalty, True, False, info
        self._k += 1
        err = self.plant.data.sensordata[self._links] - self.reference
        reward = -float(np.sum(err**2))
        terminated = bool(np.any(np.abs(err) > self.max_error))
        truncated = self._k >= self.n_steps and not terminated
        self._record(u, reward, last=terminated or truncated)
        if terminated or truncated:
            self._close_trace()
        return self._observation(), reward, terminated, truncated, info

    def close(self) -> None:
        self._close_trace()
        super().close()


def register_envs() -> None:
    """Register ``flexbed/<scenario>`` for every task (idempotent)."""
    for name in TASKS:
        env_id = f"flexbed/{name}"
        if env_id not in gym.registry:
            gym.register(env_id, entry_point=FlexbedEnv, kwargs={"scenario": name})


register_envs()
