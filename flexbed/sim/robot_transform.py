"""Make the actuated hinges of any MJCF robot compliant: motor side → torsion → link.

Editing is done on a :class:`mujoco.MjSpec` (never on XML text). For every selected hinge ``j``
(default: every hinge driven by exactly one actuator) of body ``B``:

* the **original joint** ``j`` keeps its name, position and axis and becomes the **motor side**:
  its coordinate is the motor angle θ_j (at the gear output). Its ``armature`` is set to the
  reflected rotor inertia ``J_j = N_j² J_m,j`` (rotor inertia × gear ratio²; no gyroscopic
  coupling, Spong's reduced model). Its ``damping`` and ``frictionloss`` stay on it: they are
  read as motor/gearbox friction (viscous B_j θ̇_j and Coulomb), which the VTS observer's B
  models. Its native ``stiffness`` (rare on actuated joints) stays on θ as well.
* a new hinge ``torsion_j`` is appended to ``B`` at the same ``pos`` with the opposite axis, so
  that the body's rotation about the axis is θ_j − x_j: its coordinate is the torsion
  **x_j = θ_j − q_j** (the library's sign everywhere: ``τ = h[x] + D ẋ`` is the torque the
  transmission passes from the motor to the link, J θ̈ = u − τ, the link sees +τ). It has no
  native stiffness, damping, armature or limits: its torque comes from the plant callback
  (:class:`flexbed.sim.plant.CompliantJoint`). With both hinges in one body the mass matrix of
  the pair (θ, x) is ``[[J + H, −H], [−H, H]]`` (q̇ = θ̇ − ẋ; the "serial" topology).
* a fixed tendon ``link_angle_j = θ_j − x_j`` is the **link angle** q_j (relative to the parent
  body, as the original joint was). The original joint's **limits** move here (range, solref,
  solimp, margin, in radians): a joint stop limits the link, not the motor.
* the robot's **actuator** on ``j`` is untouched and so drives the motor side: ``ctrl`` keeps its
  meaning and ``ctrlrange``, and ``gear × ctrl`` is now the torque on θ_j (the gearbox output,
  before the compliance) instead of the torque on the link. An unnamed actuator is named
  ``motor_j``.
* sensors ``motor_angle_j``, ``motor_velocity_j``, ``motor_torque_j`` (``jointactuatorfrc`` on
  θ_j: gear × actuator force, the torque the observer needs), ``link_angle_j``,
  ``link_velocity_j``, ``torsion_j``, ``torsion_velocity_j``.
* keyframes get x_j = 0 (and ẋ_j = 0) inserted after θ_j, so that q_j = θ_j keeps the key's pose.

Geometry, contacts, other joints, tendons, equalities and unselected joints are unchanged;
what names a selected joint (a sensor, a fixed tendon, a joint equality) now refers to θ_j.
Where a selected joint is followed by other joints in its body, the body's joints are rewritten
in the order motor, torsion, next joint, … (names and settings kept).

Refused with :class:`RobotModelError` (bad input, exit 2, one line): a model MuJoCo cannot
compile (its message on one line), a selected joint that is missing or not a hinge, a selected
joint with no actuator, with several, or driven through a tendon, an actuator with gear 0, a
model without any actuated hinge.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from flexbed.errors import ModelCompileError, one_line

__all__ = [
    "FlexibleJoint",
    "RobotModel",
    "RobotModelError",
    "compile_spec",
    "load_spec",
    "select_joints",
    "transform",
]

_J = mujoco.mjtObj.mjOBJ_JOINT
_HINGE = int(mujoco.mjtJoint.mjJNT_HINGE)
_TRN_JOINTS = (int(mujoco.mjtTrn.mjTRN_JOINT), int(mujoco.mjtTrn.mjTRN_JOINTINPARENT))
_TRN_TENDON = int(mujoco.mjtTrn.mjTRN_TENDON)


class RobotModelError(ModelCompileError):
    """An MJCF model or joint selection the transform cannot turn into a flexible robot."""


@dataclass(frozen=True)
class FlexibleJoint:
    """One transformed joint: names of its elements and what the transform put there.

    ``armature`` J (reflected rotor inertia on θ), ``damping`` B and ``frictionloss`` (motor
    side), its actuator (name, and id: the same in both models), ``gear``, ``ctrlrange`` (None
    if unlimited), ``range`` of the link angle (None if unlimited), and the qpos/dof addresses
    of θ in the *original* model.
    """

    name: str
    actuator: str
    actuator_id: int
    gear: float
    armature: float
    damping: float
    frictionloss: float
    ctrlrange: tuple[float, float] | None
    range: tuple[float, float] | None
    rigid_qadr: int
    rigid_dadr: int

    @property
    def torsion(self) -> str:
        return f"torsion_{self.name}"

    @property
    def link(self) -> str:
        return f"link_angle_{self.name}"


@dataclass(frozen=True, eq=False)
class RobotModel:
    """The flexible model (compiled), its joints, and the original model (rigid, compiled)."""

    model: mujoco.MjModel
    rigid: mujoco.MjModel
    joints: tuple[FlexibleJoint, ...]

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(j.name for j in self.joints)

    def addresses(self, kind: str) -> np.ndarray:
        """qpos addresses in :attr:`model` of θ (``motor``) or x (``torsion``) per joint."""
        m = self.model
        names = [j.name if kind == "motor" else j.torsion for j in self.joints]
        return np.array([m.jnt_qposadr[mujoco.mj_name2id(m, _J, n)] for n in names], int)

    def dofs(self, kind: str) -> np.ndarray:
        m = self.model
        names = [j.name if kind == "motor" else j.torsion for j in self.joints]
        return np.array([m.jnt_dofadr[mujoco.mj_name2id(m, _J, n)] for n in names], int)

    def flexible_qpos(self, rigid_qpos: np.ndarray, x: np.ndarray) -> np.ndarray:
        """A qpos of :attr:`model` with link pose ``rigid_qpos`` (original coordinates) and
        torsions ``x``: θ_j = q_j + x_j, every other coordinate copied."""
        out = np.empty(self.model.nq)
        src = 0
        qadr_x = set(self.addresses("torsion").tolist())
        for i in range(self.model.nq):
            if i in qadr_x:
                continue
            out[i] = rigid_qpos[src]
            src += 1
        th, tx = self.addresses("motor"), self.addresses("torsion")
        out[th] += x
        out[tx] = x
        return out


def load_spec(path: str | os.PathLike) -> mujoco.MjSpec:
    """``MjSpec.from_file`` with its failures as one line (with its includes and assets)."""
    if not os.path.isfile(path):
        raise RobotModelError(f"model={path}: no such MJCF file; give the path of an .xml file")
    try:
        return mujoco.MjSpec.from_file(str(path))
    except ValueError as exc:
        raise RobotModelError(f"model={path}: MuJoCo cannot parse it ({one_line(exc)})") from None


def compile_spec(spec: mujoco.MjSpec, what: str) -> mujoco.MjModel:
    """``spec.compile()`` with MuJoCo's message on one line."""
    try:
        return spec.compile()
    except ValueError as exc:
        text = one_line(exc).removeprefix("Error: ")
        raise RobotModelError(f"{what}: MuJoCo cannot compile it ({text})") from None


def _name(m: mujoco.MjModel, obj: mujoco.mjtObj, i: int) -> str:
    return mujoco.mj_id2name(m, obj, i) or ""


def _tendon_joints(m: mujoco.MjModel, tid: int) -> set[int]:
    adr, num = int(m.tendon_adr[tid]), int(m.tendon_num[tid])
    return {
        int(m.wrap_objid[w])
        for w in range(adr, adr + num)
        if int(m.wrap_type[w]) == int(mujoco.mjtWrap.mjWRAP_JOINT)
    }


def _actuators_of(m: mujoco.MjModel) -> tuple[dict[int, list[int]], dict[int, list[int]]]:
    """Per joint id: the actuators on it directly, and those reaching it through a tendon."""
    direct: dict[int, list[int]] = {}
    via_tendon: dict[int, list[int]] = {}
    for a in range(m.nu):
        trn, tid = int(m.actuator_trntype[a]), int(m.actuator_trnid[a, 0])
        if trn in _TRN_JOINTS:
            direct.setdefault(tid, []).append(a)
        elif trn == _TRN_TENDON:
            for j in _tendon_joints(m, tid):
                via_tendon.setdefault(j, []).append(a)
    return direct, via_tendon


def select_joints(m: mujoco.MjModel, names: Sequence[str] | None = None) -> list[tuple[int, int]]:
    """``[(joint id, actuator id)]`` of the selected joints, in model order (see module doc)."""
    direct, via_tendon = _actuators_of(m)
    if not names:
        out = [
            (j, direct[j][0])
            for j in range(m.njnt)
            if m.jnt_type[j] == _HINGE and len(direct.get(j, ())) == 1 and j not in via_tendon
            and m.actuator_gear[direct[j][0], 0] != 0
        ]  # fmt: skip
        if not out:
            raise RobotModelError(
                "the model has no actuated hinge (a hinge driven by exactly one actuator); "
                "nothing to make compliant"
            )
        return out
    out = []
    for name in names:
        j = mujoco.mj_name2id(m, _J, name)
        if j < 0:
            hinges = [_name(m, _J, i) for i in range(m.njnt) if m.jnt_type[i] == _HINGE]
            raise RobotModelError(
                f"joints: no joint '{name}' in the model; its hinges: {', '.join(hinges)}"
            )
        if m.jnt_type[j] != _HINGE:
            kind = mujoco.mjtJoint(m.jnt_type[j]).name.removeprefix("mjJNT_").lower()
            raise RobotModelError(
                f"joints: '{name}' is a {kind} joint; only hinges can be made compliant"
            )
        if j in via_tendon:
            a = via_tendon[j][0]
            tendon = _name(m, mujoco.mjtObj.mjOBJ_TENDON, int(m.actuator_trnid[a, 0]))
            raise RobotModelError(
                f"joints: '{name}' is driven through tendon '{tendon}' (an actuator on a "
                "tendon, possibly of several joints); select joints with an actuator of their own"
            )
        acts = direct.get(j, [])
        if not acts:
            raise RobotModelError(f"joints: '{name}' has no actuator; select actuated hinges only")
        if len(acts) > 1:
            which = ", ".join(_name(m, mujoco.mjtObj.mjOBJ_ACTUATOR, a) or f"#{a}" for a in acts)
            raise RobotModelError(
                f"joints: '{name}' is driven by {len(acts)} actuators ({which}); need exactly one"
            )
        if m.actuator_gear[acts[0], 0] == 0:
            raise RobotModelError(f"joints: the actuator of '{name}' has gear 0 (it does nothing)")
        out.append((j, acts[0]))
    return sorted(set(out))


_JOINT_FIELDS = (
    "type", "name", "pos", "axis", "ref", "align", "limited", "range", "margin",
    "solref_limit", "solimp_limit", "solref_friction", "solimp_friction", "stiffness",
    "springref", "springdamper", "springyield", "damping", "armature", "frictionloss",
    "actfrclimited", "actfrcrange", "actgravcomp", "group",
)  # fmt: skip


def _snapshot(joint: mujoco.MjsJoint) -> dict:
    out = {}
    for f in _JOINT_FIELDS:
        v = getattr(joint, f)
        out[f] = v.copy() if isinstance(v, np.ndarray) else v
    out["userdata"] = list(joint.userdata)
    return out


def _apply(joint: mujoco.MjsJoint, values: dict) -> None:
    for f, v in values.items():
        setattr(joint, f, v)


def _torsion_of(motor: dict, name: str) -> dict:
    """The torsion hinge of ``motor``: same place, opposite axis, nothing native."""
    off = mujoco.mjtLimited.mjLIMITED_FALSE
    return {
        **motor, "name": name, "axis": -np.asarray(motor["axis"], dtype=float), "ref": 0.0,
        "limited": off, "range": np.zeros(2), "margin": 0.0, "stiffness": np.zeros(3),
        "springref": 0.0, "springdamper": np.zeros(2), "springyield": 0.0,
        "damping": np.zeros(3), "armature": 0.0, "frictionloss": 0.0, "actfrclimited": off,
        "actfrcrange": np.zeros(2), "actgravcomp": False, "userdata": [],
    }  # fmt: skip


def _insert_torsions(spec: mujoco.MjSpec, names: Sequence[str]) -> None:
    """Give every joint in ``names`` its torsion hinge right after it in its body.

    ``body.add_joint`` appends, and a body's joints act in their order; where a selected joint
    is followed by others, the body's joint elements are rewritten in the new order (every
    joint keeps its name and settings, so what refers to joints by name is unaffected).
    """
    selected = set(names)
    bodies: dict[int, mujoco.MjsBody] = {}
    for name in names:
        body = spec.joint(name).parent
        bodies[id(body)] = body
    for body in bodies.values():
        existing = list(body.joints)
        for j in existing:
            if j.frame is not None:
                raise RobotModelError(
                    f"joints: '{j.name}' is placed through a frame; not supported by the transform"
                )
        order = []
        for j in existing:
            snap = _snapshot(j)
            order.append(snap)
            if j.name in selected:
                order.append(_torsion_of(snap, f"torsion_{j.name}"))
        for k, values in enumerate(order):
            target = existing[k] if k < len(existing) else body.add_joint()
            _apply(target, values)


def transform(
    spec: mujoco.MjSpec,
    names: Sequence[str] | None = None,
    armature: Mapping[str, float] | None = None,
    damping: Mapping[str, float] | None = None,
    torque_limit: Mapping[str, float] | None = None,
    nuserdata: int = 0,
    what: str = "model",
) -> tuple[mujoco.MjSpec, RobotModel]:
    """Edit ``spec`` in place (see module doc) and compile both versions.

    ``armature``: reflected rotor inertia J per joint name (default: the model's own armature,
    which must then be > 0). ``damping``: motor-side viscous friction B per joint name (default:
    the joint's own damping). ``torque_limit``: the motor torque limit on θ [N m] per joint name
    (a motor's ctrlrange becomes ±limit/|gear · gain|; 0: unlimited; default: the model's
    ctrlrange). ``nuserdata``: userdata slots the plant's laws need (the model's
    own size is kept if larger). Returns the edited spec and the :class:`RobotModel`.
    """
    rigid = compile_spec(spec, what)
    selected = select_joints(rigid, names)
    armature = dict(armature or {})
    damping = dict(damping or {})
    torque_limit = dict(torque_limit or {})
    unknown = (set(armature) | set(damping) | set(torque_limit)) - {
        _name(rigid, _J, j) for j, _ in selected
    }
    if unknown:
        raise RobotModelError(
            f"motor inertia or friction given for unselected joints: {', '.join(sorted(unknown))}"
        )
    joints: list[FlexibleJoint] = []
    for jid, aid in selected:
        name = _name(rigid, _J, jid)
        sj = spec.joint(name)
        J = float(armature.get(name, rigid.dof_armature[rigid.jnt_dofadr[jid]]))
        if not J > 0:
            raise RobotModelError(
                f"joint '{name}': the motor side needs a reflected rotor inertia J > 0 (the "
                "model's armature is 0); give rotor_inertia and gear_ratio in the actuators file"
            )
        act = spec.actuators[aid]
        if not act.name:
            act.name = f"motor_{name}"
        if name in torque_limit:
            per_ctrl = float(rigid.actuator_gear[aid, 0] * rigid.actuator_gainprm[aid, 0])
            limit = float(torque_limit[name]) / abs(per_ctrl)
            act.ctrllimited = (
                mujoco.mjtLimited.mjLIMITED_TRUE if limit else (mujoco.mjtLimited.mjLIMITED_FALSE)
            )
            act.ctrlrange = [-limit, limit]
        limited = bool(rigid.jnt_limited[jid])
        lo, hi = (float(v) for v in rigid.jnt_range[jid])
        ctrl_limited = bool(rigid.actuator_ctrllimited[aid])
        ctrl_range = tuple(float(v) for v in rigid.actuator_ctrlrange[aid])
        if name in torque_limit:
            ctrl_limited = bool(torque_limit[name])
            ctrl_range = (-limit, limit)
        dadr = int(rigid.jnt_dofadr[jid])
        joints.append(
            FlexibleJoint(
                name=name,
                actuator=act.name,
                actuator_id=int(aid),
                gear=float(rigid.actuator_gear[aid, 0]),
                armature=J,
                damping=float(damping.get(name, rigid.dof_damping[dadr])),
                frictionloss=float(rigid.dof_frictionloss[dadr]),
                ctrlrange=ctrl_range if ctrl_limited else None,
                range=(lo, hi) if limited else None,
                rigid_qadr=int(rigid.jnt_qposadr[jid]),
                rigid_dadr=dadr,
            )
        )
        sj.armature = J
        if name in damping:
            sj.damping[0] = float(damping[name])
        sj.limited = mujoco.mjtLimited.mjLIMITED_FALSE
        tendon = spec.add_tendon(name=f"link_angle_{name}")
        tendon.wrap_joint(name, 1.0)
        tendon.wrap_joint(f"torsion_{name}", -1.0)
        tendon.stiffness = [0.0, 0.0, 0.0]
        tendon.damping = [0.0, 0.0, 0.0]
        tendon.frictionloss = 0.0
        tendon.armature = 0.0
        if limited:
            tendon.limited = mujoco.mjtLimited.mjLIMITED_TRUE
            tendon.range = [lo, hi]
            tendon.solref_limit = list(rigid.jnt_solref[jid])
            tendon.solimp_limit = list(rigid.jnt_solimp[jid])
            tendon.margin = float(rigid.jnt_margin[jid])
        else:
            tendon.limited = mujoco.mjtLimited.mjLIMITED_FALSE
        _add_sensors(spec, name)
    _insert_torsions(spec, [j.name for j in joints])
    _extend_keyframes(spec, rigid, [j.rigid_qadr for j in joints], [j.rigid_dadr for j in joints])
    spec.nuserdata = max(int(spec.nuserdata), int(nuserdata))
    model = compile_spec(spec, f"{what} (made compliant)")
    return spec, RobotModel(model, rigid, tuple(joints))


def _add_sensors(spec: mujoco.MjSpec, name: str) -> None:
    S, Ob = mujoco.mjtSensor, mujoco.mjtObj
    rows = (
        ("motor_angle", S.mjSENS_JOINTPOS, Ob.mjOBJ_JOINT, name),
        ("motor_velocity", S.mjSENS_JOINTVEL, Ob.mjOBJ_JOINT, name),
        ("motor_torque", S.mjSENS_JOINTACTFRC, Ob.mjOBJ_JOINT, name),
        ("link_angle", S.mjSENS_TENDONPOS, Ob.mjOBJ_TENDON, f"link_angle_{name}"),
        ("link_velocity", S.mjSENS_TENDONVEL, Ob.mjOBJ_TENDON, f"link_angle_{name}"),
        ("torsion", S.mjSENS_JOINTPOS, Ob.mjOBJ_JOINT, f"torsion_{name}"),
        ("torsion_velocity", S.mjSENS_JOINTVEL, Ob.mjOBJ_JOINT, f"torsion_{name}"),
    )
    for prefix, kind, objtype, objname in rows:
        spec.add_sensor(name=f"{prefix}_{name}", type=kind, objtype=objtype, objname=objname)


def _insert_after(values: np.ndarray, addresses: Sequence[int]) -> np.ndarray:
    out = list(values)
    for a in sorted(addresses, reverse=True):
        out.insert(a + 1, 0.0)
    return np.array(out)


def _extend_keyframes(
    spec: mujoco.MjSpec, rigid: mujoco.MjModel, qadr: Sequence[int], dadr: Sequence[int]
) -> None:
    """Zero torsion after each selected θ in every keyframe that sets qpos/qvel."""
    for key in spec.keys:
        if len(key.qpos) == rigid.nq:
            key.qpos = _insert_after(np.asarray(key.qpos), qadr).tolist()
        if len(key.qvel) == rigid.nv:
            key.qvel = _insert_after(np.asarray(key.qvel), dadr).tolist()
