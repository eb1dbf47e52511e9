"""The closed loop: sense → control → actuate → integrate → commit, in one place.

Row ``k`` of the record holds the plant at ``t_k`` (sensors, joint coordinates, joint torques,
hysteresis memory) and the command the controller computed from those sensors, which is then
held over ``[t_k, t_k + control_every·dt)``. A run of ``n`` steps has ``n + 1`` rows; the last
row is the state reached and the command that would follow it. With ``record_every = r > 1``
(:mod:`flexbed.sim.timing`) only the rows of steps ``k ≡ 0 (mod r)`` and the final row are
kept; the physics and the controller still run every step and every control period.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import mujoco
import numpy as np

from controllers import Controller
from flexbed.errors import InvalidParameterError
from flexbed.sim.plant import Plant
from flexbed.sim.plant_kernels import joint_torques
from flexbed.sim.sensing import SensingLayer
from flexbed.sim.timing import check_timing
from flexbed.traces.channels import COMMAND_GROUP
from flexbed.traces.recording import Derivation, Recorder
from hysteresis import HysteresisOperator

__all__ = ["ClosedLoop", "LoopResult", "LoopState"]


def _names(model: mujoco.MjModel, obj: mujoco.mjtObj, count: int) -> list[str]:
    return [mujoco.mj_id2name(model, obj, i) or f"{obj.name[6:].lower()}{i}" for i in range(count)]


_ROW_GROUPS = (
    "plant/sensors",
    "plant/qpos",
    "plant/qvel",
    "plant/joint_torque",
    COMMAND_GROUP,
    "plant/body_pose",
)


@dataclass(frozen=True)
class LoopState:
    """The loop's side of the state between steps: the controller's state, the command held
    and the internals last computed (for steps between control updates), the step index and
    the sensing/actuation layer's state (empty when the layer is ideal)."""

    controller: np.ndarray
    command: np.ndarray
    internals: np.ndarray
    step: int
    sensing: np.ndarray = field(default_factory=lambda: np.zeros(0))


@dataclass(frozen=True)
class LoopResult:
    steps: int
    time: float


class ClosedLoop:
    """A plant, a controller, and the wiring between them by sensor and actuator name.

    With a non-ideal ``sensing`` layer (:mod:`flexbed.sim.sensing`) the controller sees the
    measured sensors and its commands pass through the actuation stages; both are recorded
    (``controller/measured``, ``actuation/applied``).
    """

    #: ``run`` calls its ``progress`` callback every this many steps (a live viewer lowers it).
    progress_every = 1000

    def __init__(
        self,
        plant: Plant,
        controller: Controller,
        control_every: int = 1,
        sensing: SensingLayer | None = None,
    ) -> None:
        m = plant.model
        if control_every < 1:
            raise InvalidParameterError(f"need control_every >= 1, got {control_every}")
        gather: list[int] = []
        for name in controller.sensors:
            sid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SENSOR, name)
            if sid < 0:
                raise InvalidParameterError(
                    f"controller reads sensor '{name}', which the model lacks; sensors: "
                    + ", ".join(_names(m, mujoco.mjtObj.mjOBJ_SENSOR, m.nsensor))
                )
            adr, dim = int(m.sensor_adr[sid]), int(m.sensor_dim[sid])
            gather.extend(range(adr, adr + dim))
        act: list[int] = []
        for name in controller.actuators:
            aid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, name)
            if aid < 0:
                raise InvalidParameterError(
                    f"controller writes actuator '{name}', which the model lacks; actuators: "
                    + ", ".join(_names(m, mujoco.mjtObj.mjOBJ_ACTUATOR, m.nu))
                )
            act.append(aid)
        self.plant = plant
        self.controller = controller
        self.control_every = control_every
        self._record_every = 1
        self._gather = np.array(gather, dtype=np.intp)
        self._act = np.array(act, dtype=np.intp)
        self._tau_idx = np.array(
            [
                m.jnt_dofadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, cj.joint)]
                for cj in plant.joints
            ],
            dtype=np.intp,
        )
        self.sensing = sensing
        dt = m.opt.timestep
        self._io = (
            sensing.bind(controller.sensors, len(act), control_every * dt, dt)
            if sensing is not None and not sensing.ideal
            else None
        )
        self._io_state = np.zeros(0)
        self._state: np.ndarray | None = None
        self._u = np.zeros(len(act))
        self._w = np.zeros(len(controller.internal_names))
        self._k = 0

    # -- what is recorded ----------------------------------------------------------------------
    @property
    def record_every(self) -> int:
        """Keep the row of every ``record_every``-th step (and the final row); a whole multiple
        of :attr:`control_every` (1: every step)."""
        return self._record_every

    @record_every.setter
    def record_every(self, every: int) -> None:
        check_timing(self.control_every, every)
        self._record_every = every

    def channel_groups(self) -> dict[str, tuple[str, ...]]:
        m = self.plant.model
        sensor_names: list[str] = []
        for i in range(m.nsensor):
            name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_SENSOR, i) or f"sensor{i}"
            dim = int(m.sensor_dim[i])
            sensor_names.extend([name] if dim == 1 else [f"{name}[{j}]" for j in range(dim)])
        joints = _names(m, mujoco.mjtObj.mjOBJ_JOINT, m.njnt)
        groups = {
            "plant/sensors": tuple(sensor_names),
            "plant/qpos": tuple(joints),
            "plant/qvel": tuple(joints),
            "plant/joint_torque": tuple(cj.joint for cj in self.plant.joints),
            COMMAND_GROUP: tuple(self.controller.actuators),
            "plant/body_pose": tuple(
                f"{b}.{c}"
                for b in self.moving_bodies()
                for c in ("x", "y", "z", "qw", "qx", "qy", "qz")
            ),
        }
        mem = [f"{owner}.{n}" for owner, op in self.memory_owners() for n in op.memory_names]
        if mem:
            groups["hysteresis/memory"] = tuple(mem)
        if self.controller.internal_names:
            groups["controller/internals"] = tuple(self.controller.internal_names)
        if self._io is not None:
            groups["controller/measured"] = tuple(self.controller.sensors)
            groups["actuation/applied"] = tuple(self.controller.actuators)
        return groups

    def moving_bodies(self) -> tuple[str, ...]:
        m = self.plant.model
        return tuple(
            mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, b) or f"body{b}"
            for b in range(1, m.nbody)
        )

    def memory_owners(self) -> list[tuple[str, HysteresisOperator]]:
        """``(owner, operator)`` of the plant's memory in userdata order: each compliant joint
        with its torsion map, then each hysteretic actuator with its operator."""
        owners = [(cj.joint, cj.law.torsion_map) for cj in self.plant.joints]
        return owners + [(ha.actuator, ha.operator) for ha in self.plant.actuators]

    def derived_groups(self) -> dict[str, Derivation]:
        """Per-chunk derived channels: the segment of every segmented hysteresis operator."""
        out: dict[str, Derivation] = {}
        names = self.channel_groups().get("hysteresis/memory", ())
        seg_names, fns = [], []
        for owner, op in self.memory_owners():
            if hasattr(op, "segments") and op.state_size:
                cols = [names.index(f"{owner}.{n}") for n in op.memory_names]
                seg_names.append(owner)
                fns.append((op, cols))
        if seg_names:

            def segments(values, fns=tuple(fns)) -> np.ndarray:
                mem = values["hysteresis/memory"]
                return np.column_stack([op.segments(mem[:, cols]) for op, cols in fns])

            out["hysteresis/segment"] = (tuple(seg_names), segments)
        return out

    def new_recorder(self, **kwargs) -> Recorder:
        return Recorder(self.channel_groups(), derived=self.derived_groups(), **kwargs)

    def callback_installed(self):
        """The plant's callbacks, installed for the duration of a ``with`` block."""
        return self.plant.callback_installed()

    # -- snapshots ------------------------------------------------------------------------------
    # -- wiring and state, for the compiled loop ------------------------------------------------
    @property
    def sensor_index(self) -> np.ndarray:
        """Indices into ``sensordata`` of the controller's sensors, in its order."""
        return self._gather

    @property
    def actuator_index(self) -> np.ndarray:
        """Actuator ids of the controller's commands, in its order."""
        return self._act

    @property
    def torque_dofs(self) -> np.ndarray:
        """The dof of each compliant joint (its torque is recorded as −qfrc_passive there)."""
        return self._tau_idx

    def loop_state(self) -> LoopState:
        if self._state is None:
            raise RuntimeError("ClosedLoop.loop_state before ClosedLoop.start")
        return LoopState(
            self._state.copy(), self._u.copy(), self._w.copy(), self._k, self._io_state.copy()
        )

    def set_loop_state(self, state: LoopState) -> None:
        self._state = state.controller.copy()
        self._u, self._w, self._k = state.command.copy(), state.internals.copy(), state.step
        if self._io is not None:
            self._io_state = state.sensing.copy()

    # -- snapshots ------------------------------------------------------------------------------
    def snapshot(self) -> tuple[np.ndarray, LoopState]:
        """Plant integration state plus loop state, enough to continue bit-identically."""
        return (self.plant.snapshot(), self.loop_state())

    def restore(self, snap: tuple[np.ndarray, LoopState]) -> None:
        plant_state, loop_state = snap
        self.set_loop_state(loop_state)
        self.plant.restore(plant_state)

    # -- running -------------------------------------------------------------------------------
    def start(self) -> None:
        """Compute derived quantities at the current state and initialise the controller."""
        self.plant.forward()
        y0 = self.plant.data.sensordata[self._gather]
        self._u = self.plant.data.ctrl[self._act].copy()
        self._w = np.zeros(len(self.controller.internal_names))
        self._k = round(self.plant.data.time / self.plant.model.opt.timestep)
        io = self._io
        if io is not None:  # the controller starts from the first measurement it will see
            self._io_state = io.initial_state(y0, self._u)
            row = io.noise(self._k // self.control_every, self._k // self.control_every + 1)
            y0, _ = io.measure(y0, row[0], self._io_state)
        self._state = self.controller.initial_state(y0)

    def run(
        self,
        n_steps: int,
        recorder: Recorder | None = None,
        progress: Callable[[int], None] | None = None,
    ) -> LoopResult:
        """Advance ``n_steps`` physics steps from the current state (call :meth:`start` first).

        Must run with the plant's callback installed. On :class:`DivergenceError` (or any
        exception from the plant) the rows up to the failing step are already recorded.
        """
        if self._state is None:
            raise RuntimeError("ClosedLoop.run before ClosedLoop.start")
        plant, ctl = self.plant, self.controller
        d = plant.data
        plant.refresh()
        sensordata, ctrl, gather, act = d.sensordata, d.ctrl, self._gather, self._act
        tau_idx = self._tau_idx
        mem_n = plant.memory_size
        has_int = bool(ctl.internal_names)
        every, keep = self.control_every, self._record_every
        xpos, xquat = d.xpos[1:], d.xquat[1:]
        n_bodies = plant.model.nbody - 1
        state, u, w = self._state, self._u, self._w
        b_sens = b_qpos = b_qvel = b_tau = b_cmd = b_pose = b_mem = b_int = None
        b_meas = b_app = None
        k0 = self._k
        k = 0
        io, io_state = self._io, self._io_state
        applied = u
        if io is not None:  # every draw of this run, made before the loop
            c0 = -(-k0 // every)
            noise = io.noise(c0, (k0 + n_steps) // every + 1)
        try:
            for k in range(n_steps + 1):
                new_state = state
                if io is None:
                    if (k0 + k) % every == 0:
                        u, new_state, w = ctl.step(d.time, sensordata[gather], state)
                    applied = u
                else:
                    command = None
                    if (k0 + k) % every == 0:
                        y, io_new = io.measure(
                            sensordata[gather], noise[(k0 + k) // every - c0], io_state
                        )
                        u, new_state, w = ctl.step(d.time, y, state)
                        command = u
                    else:
                        io_new = io_state
                    applied, io_new = io.actuate(command, io_new)
                if recorder is not None and ((k0 + k) % keep == 0 or k == n_steps):
                    i = recorder.row()
                    if i == 0 or b_sens is None:  # a new chunk: new buffers
                        b_sens, b_qpos, b_qvel, b_tau, b_cmd, b_pose = (
                            recorder.buffer(g) for g in _ROW_GROUPS
                        )
                        b_mem = recorder.buffer("hysteresis/memory") if mem_n else None
                        b_int = recorder.buffer("controller/internals") if has_int else None
                    b_sens[i] = sensordata
                    b_qpos[i] = d.qpos
                    b_qvel[i] = d.qvel
                    joint_torques(d.qfrc_passive, tau_idx, b_tau[i])
                    b_cmd[i] = u
                    pose = b_pose[i]
                    pose.shape = (n_bodies, 7)
                    pose[:, :3] = xpos
                    pose[:, 3:] = xquat
                    if mem_n:
                        b_mem[i] = d.userdata[:mem_n]
                    if has_int:
                        b_int[i] = w
                    if io is not None:
                        if b_meas is None or i == 0:
                            b_meas = recorder.buffer("controller/measured")
                            b_app = recorder.buffer("actuation/applied")
                        b_meas[i] = io.held_measurement(io_new)
                        b_app[i] = applied
                    recorder.commit_row(d.time, k0 + k)
                if k == n_steps:
                    break
                # The last row's command is recorded but not applied: a later run continues
                # from the same controller state and recomputes it identically.
                ctrl[act] = applied
                state, self._u, self._w = new_state, u, w
                if io is not None:
                    io_state = io_new
                plant.step()
                if progress is not None and k % self.progress_every == 0:
                    progress(k)
        finally:
            self._state = state
            self._k = k0 + k
            self._io_state = io_state
            if recorder is not None:
                recorder.flush()
        return LoopResult(steps=k, time=float(d.time))
