"""A compiled MuJoCo model whose compliant joints get their torque from hysteresis laws.

For each compliant hinge j with torsion coordinate ``x_j`` the passive force is

    qfrc_passive[x_j] −= τ_j,   τ_j = law_j.torque(x_j, ẋ_j, m_j)

where ``m_j`` is the law's committed memory, stored in ``mjData.userdata``. The callback is a
pure function of (qpos, qvel, userdata): multi-stage integrators (RK4 calls it four times a
step) evaluate trial states without advancing the memory. After each accepted step
:meth:`Plant.commit` sets ``m_j ← law_j.advance(x_j(t+dt), m_j)``, once.

Because the memory lives in ``userdata``, ``mj_getState/mj_setState(mjSTATE_INTEGRATION)``
snapshot and restore the whole plant, and ``mj_copyData`` copies it.

Step order (one accepted step, see :meth:`Plant.step`): the caller has set ``ctrl`` from the
sensors at ``t``; the plant integrates to ``t + dt``, commits the memory at the new torsion and
recomputes position/velocity sensors and passive forces at ``t + dt``. For Euler and the
implicit integrators this is ``mj_step2`` then ``mj_step1`` (one forward pass per step); RK4
uses ``mj_forwardSkip(mjSTAGE_VEL)``, ``mj_checkAcc``, ``mj_RungeKutta`` (``mj_step`` without
the position/velocity stages ``mj_step1`` already computed) then ``mj_step1``.
Acceleration-stage sensors (``actuatorfrc``) then hold the value applied over the last
interval.

Model terms without a physical element in MJCF enter as :class:`GeneralizedForce`: added to
``qfrc_passive`` in the same pure callback, so every integrator stage sees them at its own
trial state (RK4 evaluates them four times a step).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from contextlib import ExitStack, contextmanager
from dataclasses import dataclass

import mujoco
import numpy as np

from flexbed.errors import DivergenceError, InvalidParameterError
from flexbed.sim.callbacks import (
    captured_warnings,
    installed_act_bias,
    installed_passive,
    profiling_timers_off,
)
from flexbed.sim.plant_kernels import (
    CHECK_ACC,
    COMMIT,
    FORWARD_SKIP_VEL,
    HOLD_SPEED,
    RUNGE_KUTTA_4,
    STEP1,
    STEP2,
    STEP_OTHER,
    STEP_RK4,
    add_generalized_force,
    diverged,
    subtract_joint_torque,
)
from hysteresis import HysteresisOperator, JointTorqueLaw

__all__ = [
    "BAD_WARNINGS",
    "BAD_WARNING_INDICES",
    "CompliantJoint",
    "ForcedPlant",
    "GeneralizedForce",
    "HystereticActuator",
    "Plant",
]

_STATE = mujoco.mjtState.mjSTATE_INTEGRATION
_STAGE_VEL = mujoco.mjtStage.mjSTAGE_VEL
#: The divergence rule of every backend: MuJoCo flagged a bad (non-finite or huge) acceleration,
#: velocity or position during the step.
BAD_WARNINGS = (
    mujoco.mjtWarning.mjWARN_BADQACC,
    mujoco.mjtWarning.mjWARN_BADQVEL,
    mujoco.mjtWarning.mjWARN_BADQPOS,
)
#: Their indices into ``mjData.warning`` (the compiled loop reads them from its wiring table).
BAD_WARNING_INDICES: tuple[int, ...] = tuple(int(w) for w in BAD_WARNINGS)


@dataclass(frozen=True)
class CompliantJoint:
    """A hinge of the model whose coordinate is a torsion, and the law that loads it."""

    joint: str
    law: JointTorqueLaw


@dataclass(frozen=True)
class HystereticActuator:
    """An actuator whose delivered force is ``u = operator[v]`` of its command ``v = ctrl``.

    The MJCF actuator must have ``gainprm="0"`` and ``biastype="user"``: MuJoCo then asks
    ``mjcb_act_bias`` for its force, which the plant answers purely from the committed
    memory; ``actuatorfrc`` sensors report the delivered ``u``.
    """

    actuator: str
    operator: HysteresisOperator


@dataclass(frozen=True)
class GeneralizedForce:
    """A generalized force ``gain · fn(q, q̇)`` on hinge ``joint`` (pure in the state)."""

    joint: str
    gain: float
    fn: Callable[[float, float], float]


@dataclass(frozen=True)
class _BoundActuator:
    aid: int
    mem: slice
    op: HysteresisOperator


@dataclass(frozen=True)
class _Bound:
    qadr: int
    dadr: int
    mem: slice
    law: JointTorqueLaw


class Plant:
    """Model, data and the compliant joints' laws and memory layout.

    The plant does not install its callback by itself: use :meth:`callback_installed` (a
    context manager) around any stepping, so that the process-global ``mjcb_passive`` never
    leaks to another model or run.

    The plant owns the model it is given: it sets ``mjDSBL_AUTORESET`` in ``model.opt``
    (NaN must reach the divergence check); pass ``copy.copy(model)`` to keep the caller's.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        joints: Sequence[CompliantJoint] = (),
        actuators: Sequence[HystereticActuator] = (),
        forces: Sequence[GeneralizedForce] = (),
    ) -> None:
        bound_forces = []
        for gf in forces:
            jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, gf.joint)
            if jid < 0 or model.jnt_type[jid] != mujoco.mjtJoint.mjJNT_HINGE:
                raise InvalidParameterError(f"generalized force on '{gf.joint}': no such hinge")
            bound_forces.append(
                (int(model.jnt_qposadr[jid]), int(model.jnt_dofadr[jid]), gf.gain, gf.fn)
            )
        bound, start = [], 0
        for cj in joints:
            jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, cj.joint)
            if jid < 0:
                raise InvalidParameterError(f"compliant joint '{cj.joint}' is not in the model")
            if model.jnt_type[jid] != mujoco.mjtJoint.mjJNT_HINGE:
                raise InvalidParameterError(f"compliant joint '{cj.joint}' must be a hinge")
            size = cj.law.state_size
            bound.append(
                _Bound(
                    int(model.jnt_qposadr[jid]),
                    int(model.jnt_dofadr[jid]),
                    slice(start, start + size),
                    cj.law,
                )
            )
            start += size
        bound_act = []
        for ha in actuators:
            aid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, ha.actuator)
            if aid < 0:
                raise InvalidParameterError(
                    f"hysteretic actuator '{ha.actuator}' is not in the model"
                )
            if model.actuator_biastype[aid] != mujoco.mjtBias.mjBIAS_USER or np.any(
                model.actuator_gainprm[aid] != 0
            ):
                raise InvalidParameterError(
                    f"hysteretic actuator '{ha.actuator}' needs gainprm=\"0\" and "
                    'biastype="user" in the MJCF'
                )
            size = ha.operator.state_size
            bound_act.append(_BoundActuator(aid, slice(start, start + size), ha.operator))
            start += size
        if start > model.nuserdata:
            raise InvalidParameterError(
                f"the laws need {start} userdata slots but the model has nuserdata="
                f"{model.nuserdata}; raise <size nuserdata> in the MJCF"
            )
        # NaN must reach the divergence check instead of being hidden by an automatic reset.
        # This sets a flag on the caller's model: a Plant owns the model it is given.
        model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET
        self.model = model
        self.data = mujoco.MjData(model)
        self.joints = tuple(joints)
        self.actuators = tuple(actuators)
        self.forces = tuple(forces)
        self._forces = tuple(bound_forces)
        self._bound = tuple(bound)
        self._bound_act = {b.aid: b for b in bound_act}
        self.memory_size = start
        self._rk4 = model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
        self._qpos = self.data.qpos
        self._qvel = self.data.qvel
        self._qfrc = self.data.qfrc_passive
        self._userdata = self.data.userdata
        self._ctrl = self.data.ctrl
        # Per joint, for the hot path: addresses, a view of its memory in userdata (the buffer
        # never moves), and the law's bound methods.
        self._hot = tuple(
            (b.qadr, b.dadr, self._userdata[b.mem], b.law.torque, b.law.advance) for b in bound
        )
        self._warning = self.data.warning
        self._warning_numbers = self.data.warning.number  # a view: counters stride 1 apart
        d = self.data
        ops = {
            FORWARD_SKIP_VEL: lambda: mujoco.mj_forwardSkip(model, d, _STAGE_VEL, 0),
            CHECK_ACC: lambda: mujoco.mj_checkAcc(model, d),
            RUNGE_KUTTA_4: lambda: mujoco.mj_RungeKutta(model, d, 4),
            STEP2: lambda: mujoco.mj_step2(model, d),
            COMMIT: self.commit,
            STEP1: lambda: mujoco.mj_step1(model, d),
            HOLD_SPEED: self.hold_speed,
        }
        order = STEP_RK4 if self._rk4 else STEP_OTHER
        if type(self).hold_speed is Plant.hold_speed:  # nothing to hold: no call per step
            order = tuple(op for op in order if op != HOLD_SPEED)
        self._step_calls = tuple(ops[op] for op in order)
        self._commit_fn = None
        self.warnings: list[str] = []
        self.reset()

    # -- the callback --------------------------------------------------------------------------
    def passive(self, m: mujoco.MjModel, d: mujoco.MjData) -> None:
        """``mjcb_passive`` body: add −τ_j to each torsion dof (pure in the memory)."""
        qpos, qvel, qfrc = self._qpos, self._qvel, self._qfrc
        for qadr, dadr, memory, torque, _ in self._hot:
            subtract_joint_torque(qfrc, dadr, torque(qpos[qadr], qvel[dadr], memory))
        for qadr, dadr, gain, fn in self._forces:
            add_generalized_force(qfrc, dadr, gain, fn(qpos[qadr], qvel[dadr]))

    def actuator_bias(self, m: mujoco.MjModel, d: mujoco.MjData, aid: int) -> float:
        """``mjcb_act_bias`` body: delivered ``u = operator.output(ctrl, memory)`` (pure)."""
        b = self._bound_act[aid]
        return b.op.output(self._ctrl[aid], self._userdata[b.mem])

    @contextmanager
    def callback_installed(self) -> Iterator[None]:
        """Install :meth:`passive` (and :meth:`actuator_bias` if any actuator is hysteretic)
        for this model only, and capture MuJoCo's warnings into :attr:`warnings`; all are
        restored on exit."""
        with ExitStack() as stack:
            stack.enter_context(installed_passive(self.model, self.passive))
            if self._bound_act:
                stack.enter_context(installed_act_bias(self.model, self.actuator_bias))
            stack.enter_context(captured_warnings(self.warnings))
            stack.enter_context(profiling_timers_off())
            yield

    # -- memory --------------------------------------------------------------------------------
    @contextmanager
    def commit_replaced(self, fn) -> Iterator[None]:
        """Within the block :meth:`commit` calls ``fn()`` instead (the hybrid backend's compiled
        form of the same laws)."""
        previous, self._commit_fn = self._commit_fn, fn
        try:
            yield
        finally:
            self._commit_fn = previous

    def commit(self) -> None:
        """Advance every memory once per accepted step: joint laws to the current torsion,
        actuator operators to the command held over the step."""
        if self._commit_fn is not None:
            self._commit_fn()
            return
        qpos, mem, ctrl = self._qpos, self._userdata, self._ctrl
        for qadr, _, memory, _, advance in self._hot:
            if len(memory):
                memory[:] = advance(qpos[qadr], memory)
        for a in self._bound_act.values():
            mem[a.mem] = a.op.advance(ctrl[a.aid], mem[a.mem])

    def hold_speed(self) -> None:
        """Keep what the drives hold over the step (an electric drive's rotor speed) before
        it starts; none here."""

    def force_addresses(self) -> list[tuple[int, int]]:
        """Per generalized force: its hinge's qpos and dof address."""
        return [(qadr, dadr) for qadr, dadr, _, _ in self._forces]

    def actuator_addresses(self) -> list[tuple[int, slice]]:
        """Per hysteretic actuator: its id and memory slice in userdata."""
        return [(b.aid, b.mem) for b in self._bound_act.values()]

    def joint_addresses(self) -> list[tuple[int, int, slice]]:
        """Per compliant joint: its qpos address, dof address and memory slice in userdata."""
        return [(b.qadr, b.dadr, b.mem) for b in self._bound]

    def last_warning(self) -> str:
        """The newest MuJoCo warning captured, first sentence only."""
        return self.warnings[-1].split(". ")[0] if self.warnings else "non-finite state"

    def clear_warnings(self) -> None:
        """Zero MuJoCo's warning counters (they survive mj_setState) and the captured texts."""
        self._warning.number[:] = 0  # views of mjData's counters
        self._warning.lastinfo[:] = 0
        self.warnings.clear()

    def memory(self, j: int = 0) -> np.ndarray:
        """Copy of joint ``j``'s committed memory."""
        return self._userdata[self._bound[j].mem].copy()

    # -- stepping ------------------------------------------------------------------------------
    def reset(self, keyframe: str | None = None, qpos: np.ndarray | None = None) -> None:
        """Reset data (to a named keyframe, then ``qpos`` if given); virgin memory at the
        initial torsion; velocities zero unless the keyframe sets them."""
        m, d = self.model, self.data
        if keyframe is None:
            mujoco.mj_resetData(m, d)
        else:
            kid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, keyframe)
            if kid < 0:
                raise InvalidParameterError(f"keyframe '{keyframe}' is not in the model")
            mujoco.mj_resetDataKeyframe(m, d, kid)
        if qpos is not None:
            d.qpos[:] = qpos
        for b in self._bound:
            self._userdata[b.mem] = b.law.initial_state(float(self._qpos[b.qadr]))
        for a in self._bound_act.values():
            self._userdata[a.mem] = a.op.initial_state(float(self._ctrl[a.aid]))
        self.clear_warnings()

    def forward(self) -> None:
        """Recompute every derived quantity at the current state (callback must be installed)."""
        mujoco.mj_forward(self.model, self.data)

    def refresh(self) -> None:
        """Recompute position/velocity stages, sensors and passive forces at the current state
        (``mj_step1``), as :meth:`step` expects. The loops call it at the start of every run,
        so that a state edited between runs is stepped correctly; on an unchanged state it
        reproduces the same bits."""
        mujoco.mj_step1(self.model, self.data)

    def step(self) -> None:
        """One accepted step from t to t + dt with the current ``ctrl`` (see module doc).

        Requires :meth:`forward`, :meth:`refresh` or a previous :meth:`step` at the current
        state (the RK4 path reuses their position/velocity stages), and the callback installed.
        Raises :class:`DivergenceError` on NaN/Inf or an unstable state.
        """
        t0 = self.data.time
        for call in self._step_calls:  # the order of flexbed.sim.plant_kernels.STEP_*
            call()
        if diverged(self._warning_numbers, 1, BAD_WARNING_INDICES):
            raise DivergenceError.in_step(
                float(t0), round(t0 / self.model.opt.timestep), self.last_warning()
            )

    # -- snapshots -----------------------------------------------------------------------------
    def snapshot(self) -> np.ndarray:
        """Full integration state (qpos, qvel, act, ctrl, warmstart, userdata = memory, …)."""
        state = np.empty(mujoco.mj_stateSize(self.model, _STATE))
        mujoco.mj_getState(self.model, self.data, state, _STATE)
        return state

    def restore(self, state: np.ndarray) -> None:
        """Restore a :meth:`snapshot` and recompute derived quantities (callback installed)."""
        mujoco.mj_setState(self.model, self.data, state, _STATE)
        self.clear_warnings()
        mujoco.mj_forward(self.model, self.data)


#: A plant with generalized forces (kept as a name: every :class:`Plant` takes ``forces``).
ForcedPlant = Plant
