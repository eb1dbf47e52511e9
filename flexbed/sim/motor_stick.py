"""Exact stick–slip dry friction on the motor hinge of the flexible joint (the default).

The rotor's equation, in the physical (parallel) form of the serial model (θ, x = θ − q)::

    J θ̈ = d + f,     d = u − B± θ̇ − τ(x, ẋ, m)     (the drive: every torque but the friction)

with the friction ``f`` in one of three modes, kept in ``userdata`` after the laws' memory
(so snapshots, restores and copies carry it):

* **stick** (σ = 0): ``f = −clip(d, −f_s⁻, f_s⁺)``
  (:func:`flexbed.sim.drive_kernels.stick_friction`).
  While the drive stays within the break-away levels the net torque is zero at every integrator
  stage and the rotor does not move; after each accepted step the rotor is put back exactly at
  its stick angle with θ̇ = 0 (the link keeps its angle and velocity), so the angle is constant
  to the last bit, not merely small.
* **slip** (σ = ±1): ``f = −σ [f_c + (f_s − f_c) e^{−(θ̇/v_s)²}]`` with the levels of direction
  σ (the same kernel), smooth within a step, so RK4 keeps its order.
* **switching**, once per accepted step (after the laws' memory is committed): stick → slip
  when the drive leaves ``[−f_s⁻, f_s⁺]`` (σ = sign d); slip → stick when θ̇ has reached or
  crossed zero and the drive at θ̇ = 0 lies within the break-away levels (θ̇ is then set to 0,
  the stick angle is the current θ); otherwise slip in direction sign d.

This is the event-driven (Karnopp-type) stick of the joint's rigid-stick reference
(``tests/stick_slip_reference.py``) with the event located to one time step. It has no
stiffness, so unlike the ``tanh`` regularisation (or a stop element of pre-sliding stiffness
k_s, whose stiffness bounds ``dt`` by ``√(J/k_s)``) it imposes no condition on ``dt`` and
suits the small rotor inertias of real motors. The viscous part ``B`` is MuJoCo's native
damping; an asymmetric ``B_neg`` adds ``−(B_neg − B) θ̇`` for θ̇ < 0 (a generalized force,
:func:`flexbed.sim.plant_kernels.add_generalized_force`).

The arithmetic — drive, friction of each mode, switching, the hold — is
:mod:`flexbed.sim.drive_kernels`, which the compiled backend runs too
(:mod:`flexbed.sim.compiled.drives`).
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np

from controllers.friction import StribeckFriction
from flexbed.errors import InvalidParameterError
from flexbed.sim import drive_kernels as K
from flexbed.sim.plant import CompliantJoint, GeneralizedForce, Plant

__all__ = ["STICK_SLOTS", "StickingMotorPlant", "friction_vector"]

#: userdata slots the friction adds after the laws' memory: mode σ and stick angle.
STICK_SLOTS = 2


def friction_vector(friction: StribeckFriction, B: float) -> np.ndarray:
    """The kernels' friction vector (:data:`~flexbed.sim.drive_kernels.FRICTION_LAYOUT`) of
    ``friction`` on a hinge whose native damping is ``B``."""
    fc_pos, fs_pos, _ = friction.levels(1.0)
    fc_neg, fs_neg, b_neg = friction.levels(-1.0)
    named = {
        "fc_pos": fc_pos, "fs_pos": fs_pos, "fc_neg": fc_neg, "fs_neg": fs_neg, "B": B,
        "extra_neg": b_neg - B, "vs": friction.vs,
    }  # fmt: skip
    vec = np.array([float(named[n]) for n in K.FRICTION_LAYOUT])
    vec.setflags(write=False)
    return vec


class StickingMotorPlant(Plant):
    """A :class:`Plant` of the flexible joint with exact stick–slip friction on ``motor``.

    ``motor``: the rotor hinge (to the world); ``actuator``: the motor-torque actuator on it
    (a ``motor`` actuator, force = gear · ctrl); the first compliant joint is the torsion
    hinge, a child of the rotor, whose coordinate is x = θ − q.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        joints: Sequence[CompliantJoint],
        friction: StribeckFriction,
        forces: Sequence[GeneralizedForce] = (),
        motor: str = "motor",
        actuator: str = "motor",
    ) -> None:
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, motor)
        aid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, actuator)
        if jid < 0 or aid < 0 or not joints:
            raise InvalidParameterError(
                f"motor stick friction needs the hinge '{motor}', the actuator '{actuator}' and a "
                "compliant torsion joint in the model"
            )
        self.friction = friction
        self._slot = sum(cj.law.state_size for cj in joints)
        self._mq = int(model.jnt_qposadr[jid])
        self._md = int(model.jnt_dofadr[jid])
        self._aid = aid
        self._gear = float(model.actuator_gear[aid, 0] * model.actuator_gainprm[aid, 0])
        self._f = friction_vector(friction, float(model.dof_damping[self._md]))
        if self._slot + STICK_SLOTS > model.nuserdata:
            raise InvalidParameterError(
                f"motor stick friction needs {self._slot + STICK_SLOTS} userdata slots, the "
                f"model has nuserdata={model.nuserdata}; raise <size nuserdata> in the MJCF"
            )
        super().__init__(model, joints, (), forces)
        b = self._bound[0]
        self._tq, self._td = b.qadr, b.dadr
        self._tau = (self._userdata[b.mem], b.law.torque)
        self.reset()

    def stick_addresses(self) -> dict[str, float]:
        """The stick's wiring for the compiled program (:data:`flexbed.sim.compiled.wiring
        .STICK_RECORD` minus the record offsets): rotor and torsion addresses, userdata slot,
        motor actuator and its gear; the friction vector is :attr:`friction_vector`."""
        return {
            "motor_q": self._mq, "motor_d": self._md, "torsion_q": self._tq,
            "torsion_d": self._td, "slot": self._slot, "actuator": self._aid, "gear": self._gear,
        }  # fmt: skip

    @property
    def friction_vector(self) -> np.ndarray:
        """The kernels' friction vector of this rotor (:func:`friction_vector`)."""
        return self._f

    # -- the drive and the friction ------------------------------------------------------------
    def motor_torque(self) -> float:
        """The actuator's torque on the rotor at the current state (here gear · ctrl)."""
        return self._gear * self._ctrl[self._aid]

    def drive(self) -> float:
        """Every torque on the rotor but the dry friction, at the current state (pure)."""
        qpos, qvel = self._qpos, self._qvel
        memory, torque = self._tau
        joint = torque(qpos[self._tq], qvel[self._td], memory)
        return K.motor_drive(self._f, self.motor_torque(), qvel[self._md], joint)

    def drive_at_rest(self) -> float:
        """The drive with θ̇ = 0 (the link's q̇ kept): the torque a stick would have to hold."""
        qpos, qvel = self._qpos, self._qvel
        memory, torque = self._tau
        joint = torque(qpos[self._tq], qvel[self._td] - qvel[self._md], memory)
        return K.motor_drive(self._f, self.motor_torque(), 0.0, joint)

    def friction_torque(self) -> float:
        """The dry friction f of the committed mode at the current (trial) state (pure)."""
        sigma = self._userdata[self._slot]
        drive = self.drive() if sigma == 0.0 else 0.0
        return K.stick_friction(self._f, sigma, drive, self._qvel[self._md])

    def passive(self, m: mujoco.MjModel, d: mujoco.MjData) -> None:
        super().passive(m, d)
        sigma = self._userdata[self._slot]
        drive = self.drive() if sigma == 0.0 else 0.0
        K.stick_passive(self._qfrc, self._md, self._f, sigma, drive, self._qvel[self._md])

    # -- switching -----------------------------------------------------------------------------
    def advance_drive(self) -> None:
        """Advance any state of the drive itself (none here) once per accepted step, after
        the laws' memory and before the friction's switching."""

    def commit(self) -> None:
        if self._commit_fn is not None:  # the compiled commit does all of it
            self._commit_fn()
            return
        super().commit()
        self.advance_drive()
        sigma, v = self._userdata[self._slot], self._qvel[self._md]
        if K.needs_rest(sigma, v):
            K.stick_settle(
                self._qpos, self._qvel, self._userdata, self._slot, self._mq, self._md,
                self._tq, self._td, self._f, self.drive_at_rest(),
            )  # fmt: skip

    def reset(self, keyframe: str | None = None, qpos: np.ndarray | None = None) -> None:
        super().reset(keyframe, qpos)
        if not hasattr(self, "_tau"):
            return  # the base constructor's reset, before the friction is bound
        v = float(self._qvel[self._md])
        self._userdata[self._slot] = 0.0 if v == 0.0 else float(np.sign(v))
        self._userdata[self._slot + 1] = self._qpos[self._mq]

    def mode(self) -> float:
        """The committed friction mode: 0 stick, ±1 slip."""
        return float(self._userdata[self._slot])
