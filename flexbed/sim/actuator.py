"""Actuators as they are built: motor electrics → rotor → compliant gearbox → torsion bar → link.

An actuator file (``actuators/*.toml``, format in docs/actuators.md) gives the motor (rotor
inertia, k_t, R, L, current loop, limits, friction, ripple, cogging), the gear (ratio N, output
inertia, its compliance law) and an optional linear torsion bar. The plant is simulated in
**link-side coordinates**: the rotor angle θ = θ_m/N, so every rotor quantity is reflected
once, here::

    J = N² J_m,   B = N² b_m,   f_c,s = N f_c,s(m),   v_s = v_s(m)/N,   τ = N τ_m,   ω_m = N θ̇

Each compliance is its own degree of freedom (``mjcf/actuator_chain``: hinges ``gearbox`` and
``torsion`` = the bar; without a bar, ``mjcf/flexible_joint`` whose ``torsion`` hinge is the
gearbox). The gear output inertia is its own body; the bar's inertia is added to the link.
The motor's dry friction is the exact stick of :mod:`flexbed.sim.motor_stick` acting on the
rotor; the gear's output-side friction in the file is reported (datasheet) but not simulated.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from actuators import actuator_path
from controllers.friction import StribeckFriction
from flexbed.errors import InvalidParameterError
from flexbed.sim import drive_kernels as K
from flexbed.sim.electrics import ELECTRIC_SLOTS, MotorElectrics
from flexbed.sim.models import INTEGRATORS
from flexbed.sim.motor_stick import STICK_SLOTS, StickingMotorPlant
from flexbed.sim.plant import CompliantJoint, Plant
from hysteresis import BoucWen, Dahl, JointTorqueLaw, MaxwellSlip, PrandtlIshlinskii, require
from mjcf import model_path

__all__ = [
    "ActuatorPlant",
    "ActuatorSpec",
    "DrivenPlant",
    "ElectricDrive",
    "GearSpec",
    "MotorSpec",
    "TorsionBarSpec",
    "build_actuator_plant",
    "load_actuator",
    "lumped_keys",
    "lumped_law",
]

#: Operator laws a gearbox may name (``[gear] law = "dahl"`` with ``[gear.params]``); the joint
#: laws ``linear``, ``cubic``, ``hysteretic`` take ``stiffness``, ``cubic``, ``coulomb_limit``.
OPERATOR_LAWS = {
    "dahl": Dahl,
    "bouc_wen": BoucWen,
    "maxwell_slip": MaxwellSlip,
    "prandtl_ishlinskii": PrandtlIshlinskii,
}


@dataclass(frozen=True)
class MotorSpec:
    """The motor, rotor side (SI). ``*_neg`` < 0: as for positive speed; 0 limits: none."""

    inertia: float
    torque_constant: float
    resistance: float
    inductance: float
    pole_pairs: int = 0
    bus_voltage: float = 0.0
    peak_current: float = 0.0
    continuous_current: float = 0.0
    current_bandwidth: float = 0.0
    viscous: float = 0.0
    viscous_neg: float = -1.0
    coulomb: float = 0.0
    coulomb_neg: float = -1.0
    static_friction: float = 0.0
    static_friction_neg: float = -1.0
    stribeck_velocity: float = 0.01
    ripple: tuple[tuple[float, float, float], ...] = ()
    cogging: tuple[tuple[float, float, float], ...] = ()

    def __post_init__(self) -> None:
        require(
            math.isfinite(self.inertia) and self.inertia > 0,
            f"[motor] inertia must be > 0 kg m², got {self.inertia}",
        )
        self.electrics()  # validates k_t, R, L, limits, harmonics

    def electrics(self) -> MotorElectrics:
        return MotorElectrics(
            self.torque_constant, self.resistance, self.inductance, self.current_bandwidth,
            self.bus_voltage, self.peak_current, self.ripple, self.cogging,
        )  # fmt: skip


@dataclass(frozen=True)
class GearSpec:
    """Ratio N (θ_m = N θ), output inertia [kg m²], compliance ``law`` and its parameters."""

    ratio: float
    inertia: float = 0.0
    law: str = "linear"
    stiffness: float = 0.0
    cubic: float = 0.0
    coulomb_limit: float = 0.0
    k_stick: float = 0.0
    damping: float = 0.0
    viscous: float = 0.0
    coulomb: float = 0.0
    params: dict[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        require(
            math.isfinite(self.ratio) and self.ratio > 0,
            f"[gear] ratio must be > 0, got {self.ratio}",
        )
        require(self.inertia >= 0, f"[gear] inertia must be >= 0, got {self.inertia}")
        self.torque_law()

    def torque_law(self) -> JointTorqueLaw:
        """The gearbox's torsion–torque law ``τ = h[x] + D ẋ`` (output side)."""
        D = self.damping
        if self.law in OPERATOR_LAWS:
            return JointTorqueLaw(OPERATOR_LAWS[self.law](**self.params), D)
        require(
            self.stiffness > 0,
            f"[gear] law {self.law!r} needs stiffness > 0 N m/rad, got {self.stiffness}",
        )
        if self.law == "linear":
            return JointTorqueLaw.linear(self.stiffness, D)
        if self.law == "cubic":
            return JointTorqueLaw.cubic(self.stiffness, self.cubic, D)
        if self.law == "hysteretic":
            ks = self.k_stick if self.k_stick > 0 else None
            return JointTorqueLaw.hysteretic(self.stiffness, self.cubic, self.coulomb_limit, D, ks)
        known = ", ".join(["linear", "cubic", "hysteretic", *OPERATOR_LAWS])
        raise InvalidParameterError(f"[gear] unknown law {self.law!r}; choose one of {known}")

    @property
    def linear_stiffness(self) -> float:
        """Small-deflection stiffness of the law (for the linearised datasheet)."""
        if self.law in OPERATOR_LAWS:
            return float(self.params.get("k", self.params.get("sigma", 0.0)))
        return self.stiffness


@dataclass(frozen=True)
class TorsionBarSpec:
    stiffness: float
    damping: float = 0.0
    inertia: float = 0.0

    def __post_init__(self) -> None:
        require(self.stiffness > 0, f"[torsion_bar] stiffness must be > 0, got {self.stiffness}")
        require(self.damping >= 0 and self.inertia >= 0, "[torsion_bar] damping, inertia >= 0")


@dataclass(frozen=True)
class ActuatorSpec:
    """One actuator file."""

    name: str
    source: str
    assumed: tuple[str, ...]
    motor: MotorSpec
    gear: GearSpec
    torsion_bar: TorsionBarSpec | None = None
    max_output_speed: float = 0.0
    path: str = ""

    # -- reflected (link-side) quantities: the one place the ratio is applied --------------------
    @property
    def reflected_inertia(self) -> float:
        """reflected inertia = inertia × ratio² [kg m²] (rotor, seen at the output)."""
        return self.motor.inertia * self.gear.ratio**2

    def reflected_friction(self) -> StribeckFriction:
        m, N = self.motor, self.gear.ratio

        def neg(v: float, scale: float) -> float:
            return v if v < 0 else v * scale

        return StribeckFriction(
            fc=m.coulomb * N, fs=m.static_friction * N, vs=m.stribeck_velocity / N,
            B=m.viscous * N**2, fc_neg=neg(m.coulomb_neg, N), fs_neg=neg(m.static_friction_neg, N),
            B_neg=neg(m.viscous_neg, N**2),
        )  # fmt: skip

    @property
    def peak_torque(self) -> float:
        """Output torque at the peak current, N k_t i_peak [N m] (0: no limit given)."""
        return self.gear.ratio * self.motor.torque_constant * self.motor.peak_current

    @property
    def continuous_torque(self) -> float:
        return self.gear.ratio * self.motor.torque_constant * self.motor.continuous_current

    @property
    def no_load_speed(self) -> float:
        """Output speed at the bus voltage with no load and no friction, V/(k_t N) [rad/s]."""
        return self.motor.bus_voltage / (self.motor.torque_constant * self.gear.ratio)

    @property
    def stall_torque(self) -> float:
        """Output torque at zero speed and the bus voltage, N k_t V/R [N m]."""
        m = self.motor
        return self.gear.ratio * m.torque_constant * m.bus_voltage / m.resistance


def _tuple_harmonics(rows: Any, where: str) -> tuple[tuple[float, float, float], ...]:
    try:
        return tuple((float(a), float(b), float(c)) for a, b, c in rows)
    except (TypeError, ValueError):
        raise InvalidParameterError(
            f"{where} must be a list of [order, amplitude, phase] triples, got {rows!r}"
        ) from None


def _section(cls, table: dict[str, Any], where: str):
    known = {f.name for f in fields(cls)}
    unknown = sorted(set(table) - known)
    require(
        not unknown,
        f"{where}: unknown key(s) {', '.join(unknown)}; known: {', '.join(sorted(known))}",
    )
    try:
        return cls(**table)
    except TypeError as exc:
        raise InvalidParameterError(f"{where}: {exc}") from None


def load_actuator(name: str | Path) -> ActuatorSpec:
    """Read and validate an actuator file (a shipped name or a path)."""
    try:
        path = actuator_path(str(name))
    except FileNotFoundError as exc:
        raise InvalidParameterError(str(exc)) from None
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise InvalidParameterError(f"{path}: not valid TOML ({exc})") from None
    for key in ("source", "motor", "gear"):
        require(key in data, f"{path}: missing the required entry {key!r} (docs/actuators.md)")
    where = str(path)
    motor = dict(data["motor"])
    for h in ("ripple", "cogging"):
        motor[h] = _tuple_harmonics(motor.get(h, []), f"{where} [motor] {h}")
    bar = data.get("torsion_bar")
    return ActuatorSpec(
        name=str(data.get("name", path.stem)),
        source=str(data["source"]),
        assumed=tuple(str(a) for a in data.get("assumed", ())),
        motor=_section(MotorSpec, motor, f"{where} [motor]"),
        gear=_section(GearSpec, dict(data["gear"]), f"{where} [gear]"),
        torsion_bar=None
        if bar is None
        else _section(TorsionBarSpec, dict(bar), f"{where} [torsion_bar]"),
        max_output_speed=float(data.get("limits", {}).get("max_output_speed", 0.0)),
        path=str(path),
    )


# -- the plant --------------------------------------------------------------------------------
#: What ``ctrl[motor]`` means: the current reference [A] (voltage [V] without a current loop),
#: or the output torque wanted [N m] (a drive in torque mode: i* = τ*/(N k_t)).
COMMANDS = ("current", "torque")


class _WithActuatorBias:
    """A plant whose motor torque reaches MuJoCo as a user actuator bias
    (``actuator_bias``): its callbacks are the plant's plus ``mjcb_act_bias``."""

    def callback_installed(self):
        from contextlib import ExitStack, contextmanager

        from flexbed.sim.callbacks import installed_act_bias

        base = super().callback_installed

        @contextmanager
        def both():
            with ExitStack() as stack:
                stack.enter_context(base())
                stack.enter_context(installed_act_bias(self.model, self.actuator_bias))
                yield

        return both()


def ctrl_range(model: mujoco.MjModel, aid: int) -> tuple[float, float]:
    """Where MuJoCo clamps actuator ``aid``'s ``ctrl``: its ``ctrlrange`` if limited (and
    clamping is not disabled), else ``(-inf, inf)``."""
    clamp = not model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CLAMPCTRL
    if clamp and model.actuator_ctrllimited[aid]:
        lo, hi = model.actuator_ctrlrange[aid]
        return float(lo), float(hi)
    return -math.inf, math.inf


class ActuatorPlant(_WithActuatorBias, StickingMotorPlant):
    """The chain of :class:`ActuatorSpec` with electrics: ``ctrl[motor]`` is the current
    reference [A] (or the voltage [V] with ``current_bandwidth = 0``); the actuator delivers
    ``N τ_m(i, θ_m)`` through its user bias (the ``motor_torque`` sensor reports it)."""

    def __init__(
        self, model: mujoco.MjModel, joints, spec: ActuatorSpec, command: str = "current"
    ) -> None:
        require(command in COMMANDS, f"unknown actuator command {command!r}; choose {COMMANDS}")
        self.spec = spec
        self.electrics = spec.motor.electrics()
        self._N = spec.gear.ratio
        # torque: ctrl is the output torque wanted, the drive's reference i* = ctrl/(N k_t).
        self._scale = 1.0 / (self._N * spec.motor.torque_constant) if command == "torque" else 1.0
        self._eslot = sum(cj.law.state_size for cj in joints) + STICK_SLOTS
        if self._eslot + ELECTRIC_SLOTS > model.nuserdata:
            raise InvalidParameterError("the actuator model needs more userdata; raise nuserdata")
        self._evec = self.electrics.vector(float(model.opt.timestep))
        super().__init__(model, joints, spec.reflected_friction())
        self._range = ctrl_range(model, self._aid)

    def current(self) -> float:
        """The committed armature current i [A]."""
        return float(self._userdata[self._eslot])

    def motor_torque(self) -> float:
        """``N τ_m(i, θ_m = N θ)`` at the current (trial) state."""
        e = self._eslot
        return K.drive_torque(self._evec, self._N, self._userdata[e], self._qpos[self._mq])

    def actuator_bias(self, m: mujoco.MjModel, d: mujoco.MjData, aid: int) -> float:
        return self.motor_torque() if aid == self._aid else 0.0

    def hold_speed(self) -> None:
        self._userdata[self._eslot + K.SPEED] = self._qvel[self._md]

    def drive_addresses(self) -> list[tuple[int, int, int, int, float, float, np.ndarray]]:
        """The drive, as :meth:`DrivenPlant.drive_addresses`."""
        return [(self._aid, self._mq, self._md, self._eslot, self._N, self._scale, self._evec)]

    def drive_ctrl_ranges(self) -> list[tuple[float, float]]:
        """Where the drive's ``ctrl`` is clamped (:func:`ctrl_range`)."""
        return [self._range]

    def advance_drive(self) -> None:
        e, mem = self._eslot, self._userdata
        lo, hi = self._range
        K.electrics_advance(
            self._evec, K.drive_command(self._ctrl[self._aid], lo, hi, self._scale),
            self._N * mem[e + K.SPEED], mem[e : e + ELECTRIC_SLOTS],
        )  # fmt: skip

    def reset(self, keyframe: str | None = None, qpos: np.ndarray | None = None) -> None:
        super().reset(keyframe, qpos)
        if hasattr(self, "electrics"):
            self._userdata[self._eslot : self._eslot + ELECTRIC_SLOTS] = (
                self.electrics.initial_state()
            )


def build_actuator_plant(
    spec: ActuatorSpec, H: float, g: float = 0.0, dt: float = 1e-4, integrator: str = "rk4",
    theta0: float = 0.0,
    command: str = "current",
) -> ActuatorPlant:  # fmt: skip
    """The compiled chain of ``spec`` driving a link of inertia ``H`` [kg m²] against the
    constant load ``g`` [N m], at rest with every angle ``theta0`` (zero deflections)."""
    bar = spec.torsion_bar
    if bar is None:
        mj = mujoco.MjSpec.from_file(str(model_path("flexible_joint")))
        act = mj.actuator("motor")
        act.gainprm[0] = 0.0
        act.biastype = mujoco.mjtBias.mjBIAS_USER
        mj.nuserdata = 32
    else:
        mj = mujoco.MjSpec.from_file(str(model_path("actuator_chain")))
        require(
            spec.gear.inertia > 0,
            f"{spec.path}: [gear] inertia must be > 0 kg m² with a torsion bar (the gear output "
            "is a body between two compliances)",
        )
        mj.body("gear").inertia = [spec.gear.inertia] * 3
        mj.joint("torsion").damping[0] = 0.0
    mj.body("motor").inertia = [spec.reflected_inertia] * 3
    mj.body("link").inertia = [
        H + (bar.inertia if bar else 0.0) + (0.0 if bar else spec.gear.inertia)
    ] * 3
    mj.joint("motor").damping[0] = spec.reflected_friction().B
    mj.actuator("link_load").biasprm[0] = -g
    mj.option.timestep = dt
    mj.option.integrator = INTEGRATORS[integrator]
    model = mj.compile()
    joints = [CompliantJoint("gearbox" if bar else "torsion", spec.gear.torque_law())]
    if bar is not None:
        joints.append(CompliantJoint("torsion", JointTorqueLaw.linear(bar.stiffness, bar.damping)))
    plant = ActuatorPlant(model, joints, spec, command)
    qpos = np.zeros(model.nq)
    qpos[0] = theta0
    plant.reset(qpos=qpos)
    return plant


# -- several electric drives in one model (the arm; a robot per joint) -------------------------
def lumped_law(spec: ActuatorSpec) -> JointTorqueLaw:
    """Gearbox and torsion bar lumped into one compliance, for models with one torsion hinge
    per joint: linear springs in series ``k = k_g k_b/(k_g + k_b)``; damping
    ``D = d_g (k_b/(k_g + k_b))² + d_b (k_g/(k_g + k_b))²`` (the two Kelvin–Voigt elements'
    series form to first order in frequency); the gear output's inertia is left out. Without a
    bar it is the gearbox law itself. A non-linear gearbox with a bar cannot be lumped."""
    if spec.torsion_bar is None:
        return spec.gear.torque_law()
    keys = lumped_keys(spec)
    return JointTorqueLaw.linear(keys["k"], keys["D"])


#: The joint laws a gearbox can give a one-hinge joint as parameter keys (:func:`lumped_keys`).
JOINT_LAWS = ("linear", "cubic", "hysteretic")


def lumped_keys(spec: ActuatorSpec) -> dict[str, Any]:
    """The one-hinge joint law of :func:`lumped_law` as the keys ``law, k, p, c, k_stick, D``
    of a joint-law table (the robot's per-joint file): the gearbox's own keys without a bar,
    the series spring and damping of gearbox and bar with one (``k_stick`` only if the file
    gives it). An operator-law gearbox has no such keys and is refused."""
    bar, g = spec.torsion_bar, spec.gear
    if bar is None:
        require(
            g.law in JOINT_LAWS,
            f"{spec.path}: a {g.law} gearbox has no joint-law keys ({', '.join(JOINT_LAWS)} "
            "have); use it in a single-joint scenario",
        )
        keys = {"law": g.law, "k": g.stiffness, "p": g.cubic, "c": g.coulomb_limit,
                "D": g.damping}  # fmt: skip
        return keys | ({"k_stick": g.k_stick} if g.k_stick > 0 else {})
    require(
        g.law == "linear",
        f"{spec.path}: a {g.law} gearbox and a torsion bar cannot be lumped into one torsion "
        "hinge; use a single-joint scenario (each compliance its own hinge) or a linear gearbox",
    )
    kg, kb = g.stiffness, bar.stiffness
    D = g.damping * (kb / (kg + kb)) ** 2 + bar.damping * (kg / (kg + kb)) ** 2
    return {"law": "linear", "k": kg * kb / (kg + kb), "p": 0.0, "c": 0.0, "D": D}


@dataclass(frozen=True)
class ElectricDrive:
    """The actuator ``actuator`` (on a hinge, gainprm 0, biastype user) driven by ``spec``'s
    electrics; ``ctrl`` is the output torque wanted (torque mode: i* = ctrl/(N k_t)), or the
    current reference with ``command = "current"``."""

    actuator: str
    spec: ActuatorSpec
    command: str = "torque"


class DrivenPlant(_WithActuatorBias, Plant):
    """A :class:`Plant` whose motor actuators are :class:`ElectricDrive` s (no motor dry
    friction: the exact stick of :class:`ActuatorPlant` needs the single-joint topology).
    Electric state ``[i, ∫e, ω_m held]`` per drive in ``userdata`` after the laws' memory."""

    def __init__(self, model: mujoco.MjModel, joints, drives) -> None:
        start = sum(cj.law.state_size for cj in joints)
        bound = []
        for k, dr in enumerate(drives):
            aid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, dr.actuator)
            require(aid >= 0, f"electric drive on '{dr.actuator}': no such actuator")
            require(
                model.actuator_biastype[aid] == mujoco.mjtBias.mjBIAS_USER
                and not np.any(model.actuator_gainprm[aid]),
                f"electric drive on '{dr.actuator}' needs gainprm 0 and biastype user",
            )
            jid = int(model.actuator_trnid[aid, 0])
            N, kt = dr.spec.gear.ratio, dr.spec.motor.torque_constant
            scale = 1.0 / (N * kt) if dr.command == "torque" else 1.0
            slot = start + ELECTRIC_SLOTS * k
            vec = dr.spec.motor.electrics().vector(float(model.opt.timestep))
            bound.append((aid, int(model.jnt_qposadr[jid]), int(model.jnt_dofadr[jid]), slot,
                          N, scale, vec))  # fmt: skip
        require(
            start + ELECTRIC_SLOTS * len(drives) <= model.nuserdata,  # [i, ∫e, ω_m] each
            f"the drives need {start + ELECTRIC_SLOTS * len(drives)} userdata slots, the model "
            f"has {model.nuserdata}",
        )
        self.drives = tuple(drives)
        self._drives = tuple(bound)
        self._ranges = tuple(ctrl_range(model, b[0]) for b in bound)
        self._by_aid = {b[0]: b for b in bound}
        super().__init__(model, joints)

    def drive_addresses(self) -> list[tuple[int, int, int, int, float, float, np.ndarray]]:
        """Per drive: actuator id, the rotor's qpos and dof addresses, its userdata slot, the
        ratio N, the command scale and the electrics vector (the compiled program's fields)."""
        return list(self._drives)

    def drive_ctrl_ranges(self) -> list[tuple[float, float]]:
        """Per drive, where its ``ctrl`` is clamped (:func:`ctrl_range`)."""
        return list(self._ranges)

    def actuator_bias(self, m: mujoco.MjModel, d: mujoco.MjData, aid: int) -> float:
        _, qadr, _, slot, N, _, vec = self._by_aid[aid]
        return K.drive_torque(vec, N, self._userdata[slot], self._qpos[qadr])

    def hold_speed(self) -> None:
        mem, qvel = self._userdata, self._qvel
        for _, _, dadr, slot, _, _, _ in self._drives:
            mem[slot + K.SPEED] = qvel[dadr]

    def commit(self) -> None:
        if self._commit_fn is not None:  # the compiled commit does all of it
            self._commit_fn()
            return
        super().commit()
        mem, ctrl = self._userdata, self._ctrl
        for (aid, _, _, slot, N, scale, vec), (lo, hi) in zip(
            self._drives, self._ranges, strict=True
        ):
            K.electrics_advance(
                vec, K.drive_command(ctrl[aid], lo, hi, scale), N * mem[slot + K.SPEED],
                mem[slot : slot + ELECTRIC_SLOTS],
            )  # fmt: skip

    def hold(self, torques) -> None:
        """Electric state in the steady state that delivers output ``torques`` at rest
        (i = τ/(N k_t), at most the current limit: beyond it the drive holds i_peak; the PI
        integral at the voltage R i)."""
        for (_, _, _, slot, N, _, vec), tau in zip(self._drives, torques, strict=True):
            i = K.current_reference(vec, float(tau) / (N * vec[K.KT]))
            ki = vec[K.KI]
            self._userdata[slot : slot + 2] = (i, vec[K.RES] * i / ki if ki > 0 else 0.0)

    def reset(self, keyframe: str | None = None, qpos: np.ndarray | None = None) -> None:
        super().reset(keyframe, qpos)
        for b in getattr(self, "_drives", ()):
            self._userdata[b[3] : b[3] + ELECTRIC_SLOTS] = 0.0
