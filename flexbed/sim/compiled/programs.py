"""Programs for the compiled plant and controller, built from the parts' own parameter vectors.

A part has a kernel when its exact type is listed here (a subclass may change the maths, so it
does not inherit the kernel). Each part's parameters are its ``params_vector``
(:func:`hysteresis.layout.pack` of its dataclass fields), and :data:`LAYOUTS` names, per type,
the field entries its kernel reads: :func:`check_layout` refuses a type whose fields are no
longer exactly those (``tests/test_kernels.py`` runs it for every type).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controllers import MotorPD, SineTorque, VTSController
from controllers import kernels as CK
from controllers import zoo_kernels as ZK
from controllers.arm import ArmController, JointServo
from controllers.dob import DisturbanceObserver
from controllers.excitation import ChirpTorque
from controllers.linear_observer import LinearTorqueObserver
from controllers.pi_vts import IntegralVTS
from controllers.smc import (
    BacklashSMC,
    ClassicSMC,
    DeadZoneSMC,
    Lemma31SMC,
    PhiTerm,
    SlidingController,
    Theorem31SMC,
)
from controllers.state_feedback import StateFeedback
from controllers.torsion_pd import TorsionFeedbackPD
from controllers.vts import VTSObserver
from controllers.zoo_layout import check_fields
from flexbed.sim.compiled import wiring as W
from flexbed.sim.compiled.drives import drive_plant_types, drive_records
from flexbed.sim.kernel_support import UnsupportedBackendError, declared_without_kernel
from hysteresis import (
    BoucWen,
    Dahl,
    ExtendedHysteresis,
    MaxwellSlip,
    Parallel,
    Play,
    Polynomial,
    PrandtlIshlinskii,
    Stop,
)
from hysteresis import kernels as HK
from hysteresis.layout import flat_names, record

__all__ = [
    "LAYOUTS",
    "ControllerProgram",
    "PlantProgram",
    "check_layout",
    "controller_program",
    "plant_program",
]

OPERATOR_KINDS: dict[type, int] = {
    Polynomial: HK.POLYNOMIAL,
    Stop: HK.STOP,
    Play: HK.PLAY,
    Dahl: HK.DAHL,
    BoucWen: HK.BOUC_WEN,
    PrandtlIshlinskii: HK.PRANDTL_ISHLINSKII,
    MaxwellSlip: HK.MAXWELL_SLIP,
    ExtendedHysteresis: HK.EXTENDED,
}
SMC_KINDS: dict[type, int] = {
    Theorem31SMC: CK.SMC_THEOREM,
    Lemma31SMC: CK.SMC_THEOREM,
    ClassicSMC: CK.SMC_CLASSIC,
    BacklashSMC: CK.SMC_BACKLASH,
    DeadZoneSMC: CK.SMC_DEADZONE,
}
#: Per supported type: the entries of its parameter vector its kernel reads, in order.
LAYOUTS: dict[type, tuple[str, ...]] = {
    Polynomial: HK.POLYNOMIAL_LAYOUT,
    Stop: HK.STOP_LAYOUT,
    Play: HK.PLAY_LAYOUT,
    Dahl: HK.DAHL_LAYOUT,
    BoucWen: HK.BOUC_WEN_LAYOUT,
    PrandtlIshlinskii: HK.PRANDTL_ISHLINSKII_LAYOUT,
    MaxwellSlip: HK.MAXWELL_SLIP_LAYOUT,
    ExtendedHysteresis: HK.EXTENDED_LAYOUT,
    SineTorque: CK.SINE_LAYOUT,
    ChirpTorque: CK.CHIRP_LAYOUT,
    MotorPD: CK.PD_LAYOUT,
    VTSController: CK.VTS_LAYOUT,
    JointServo: CK.SERVO_LAYOUT,
    Theorem31SMC: CK.SLIDING_LAYOUT,
    Lemma31SMC: CK.SLIDING_LAYOUT,
    ClassicSMC: CK.CLASSIC_LAYOUT,
    BacklashSMC: CK.BACKLASH_LAYOUT,
    DeadZoneSMC: CK.DEADZONE_LAYOUT,
}
#: Fields that reach a kernel another way (tables, wiring) rather than the parameter vector.
TABLE_FIELDS: dict[type, tuple[str, ...]] = {
    ArmController: ("joints", "table"),
    Theorem31SMC: Theorem31SMC.table_fields,
    Lemma31SMC: Lemma31SMC.table_fields,
}


def check_layout(cls: type) -> None:
    """Raise :class:`UnsupportedBackendError` unless ``cls``'s fields are its kernel layout."""
    skip = TABLE_FIELDS.get(cls, ())
    have = flat_names(cls, skip=skip)
    want = LAYOUTS.get(cls, ())
    if have != want:
        raise UnsupportedBackendError(
            f"{cls.__name__}'s fields {have} are not its kernel's layout {want}; teach "
            "the kernel the new field (see hysteresis/layout.py) or use backend=python"
        )


def _vector(obj) -> np.ndarray:
    check_layout(type(obj))
    return np.asarray(obj.params_vector, dtype=float)


def _operator_parts(op) -> tuple[bool, list]:
    if type(op) is Parallel:
        for p in op.parts:
            if type(p) not in OPERATOR_KINDS:
                raise UnsupportedBackendError(
                    f"no compiled kernel for a {type(p).__name__} inside a Parallel law "
                    "(nested or unknown parts); use backend=python"
                )
        return True, list(op.parts)
    if type(op) in OPERATOR_KINDS:  # exact types: a subclass may change the maths
        return False, [op]
    raise UnsupportedBackendError(
        f"backend=compiled has no kernel for {type(op).__name__}; use backend=python"
    )


@dataclass(frozen=True, eq=False)
class PlantProgram:
    """The plant's joints, forces and actuators for :mod:`flexbed.sim.compiled.wiring`."""

    cfg: np.ndarray
    par: np.ndarray
    #: Whether an actuator's force comes from the program (hysteretic or electric drive).
    biased: bool = False


def plant_program(plant) -> PlantProgram:
    """Encode ``plant``'s laws, generalized forces and hysteretic actuators."""
    from flexbed.sim.plant import Plant

    declared_without_kernel(plant, "plant")
    own = type(plant).passive is not Plant.passive or type(plant).commit is not Plant.commit or (
        type(plant).actuator_bias is not Plant.actuator_bias
    )
    if own and type(plant) not in drive_plant_types():  # the drives: compiled/drives.py
        raise UnsupportedBackendError(
            f"{type(plant).__name__} computes its forces in Python code of its own; "
            "use backend=python"
        )
    par: list[float] = []

    def add(op, mem_start: int) -> list[float]:
        vec = _vector(op)
        rec = record(
            W.PART_RECORD, kind=OPERATOR_KINDS[type(op)], par_start=len(par), par_len=len(vec),
            mem_start=mem_start, mem_len=op.state_size,
        )  # fmt: skip
        par.extend(vec)
        return rec

    joints, forces, acts = [], [], []
    for cj, (qadr, dadr, mem) in zip(plant.joints, plant.joint_addresses(), strict=True):
        parallel, parts = _operator_parts(cj.law.torsion_map)
        rec = record(
            W.JOINT_RECORD, qadr=qadr, dadr=dadr, damping=cj.law.damping, parallel=parallel,
            n_parts=len(parts),
        )  # fmt: skip
        offset = mem.start
        for p in parts:
            rec += add(p, offset)
            offset += p.state_size
        joints += rec
    for gf, (qadr, dadr) in zip(plant.forces, plant.force_addresses(), strict=True):
        if type(gf.fn) is not PhiTerm:
            raise UnsupportedBackendError(
                f"no compiled kernel for the generalized force on '{gf.joint}' (a Python "
                "function); use backend=python"
            )
        forces += record(W.FORCE_RECORD, qadr=qadr, dadr=dadr, gain=gf.gain, phi=gf.fn.code)
    for ha, (aid, mem) in zip(plant.actuators, plant.actuator_addresses(), strict=True):
        _, parts = _operator_parts(ha.operator)
        if type(ha.operator) is Parallel:
            raise UnsupportedBackendError("no compiled kernel for a Parallel actuator operator")
        acts += record(W.ACTUATOR_HEAD, id=aid) + add(parts[0], mem.start)
    dr = drive_records(plant, par, W.HEADER + len(joints) + len(forces) + len(acts))
    cfg = record(
        W.PLANT_HEADER, n_joints=len(plant.joints), n_forces=len(plant.forces),
        n_actuators=len(plant.actuators), n_drives=dr.n_drives, n_sticks=dr.n_sticks,
    )  # fmt: skip
    cfg += joints + forces + acts + dr.drives + dr.sticks
    return PlantProgram(
        np.array(cfg, dtype=float), np.array(par or [0.0], dtype=float),
        bool(plant.actuators) or dr.n_drives > 0,
    )  # fmt: skip


@dataclass(frozen=True, eq=False)
class ControllerProgram:
    """A controller for :func:`flexbed.sim.compiled.wiring.control`."""

    kind: int
    sub: int
    par: np.ndarray
    table: np.ndarray
    rise: np.ndarray
    fall: np.ndarray


_NO_TABLE = np.zeros((1, 1))
_NO_LINES = np.zeros((0, len(CK.LINE_ROW)))


def _lines(rows) -> np.ndarray:
    return np.array(rows, dtype=float).reshape(-1, len(CK.LINE_ROW))


def controller_program(ctl) -> ControllerProgram:
    """The program of a supported controller (exact types only)."""
    declared_without_kernel(ctl, "controller")
    t = type(ctl)
    if t is SineTorque:
        return ControllerProgram(CK.SINE, 0, _vector(ctl), _NO_TABLE, _NO_LINES, _NO_LINES)
    if t is MotorPD:
        return ControllerProgram(CK.PD, 0, _vector(ctl), _NO_TABLE, _NO_LINES, _NO_LINES)
    if t is ChirpTorque:
        return ControllerProgram(CK.CHIRP, 0, _vector(ctl), _NO_TABLE, _NO_LINES, _NO_LINES)
    if t is VTSController:
        if not ctl.kernel_observer:
            raise UnsupportedBackendError(
                f"backend=compiled has no kernel for the observer {type(ctl.observer).__name__}"
                "; use backend=python or hybrid"
            )
        return ControllerProgram(CK.VTS, 0, _vector(ctl), _NO_TABLE, _NO_LINES, _NO_LINES)
    if t is ArmController:
        for s in ctl.joints:
            check_layout(type(s))
            if type(s) is not JointServo:
                raise UnsupportedBackendError(f"no compiled kernel for {type(s).__name__}")
        par = np.asarray(ctl.params_vector, dtype=float)
        return ControllerProgram(CK.ARM, 0, par, ctl.table_matrix, _NO_LINES, _NO_LINES)
    if t in SMC_KINDS:
        assert isinstance(ctl, SlidingController)
        return ControllerProgram(
            CK.SMC, SMC_KINDS[t], _vector(ctl), _NO_TABLE, _lines(ctl.rise_table),
            _lines(ctl.fall_table),
        )  # fmt: skip
    if t in ZOO_KINDS:
        return ControllerProgram(
            ZOO_KINDS[t], 0, zoo_vector(ctl), _NO_TABLE, _NO_LINES, _NO_LINES
        )  # fmt: skip
    raise UnsupportedBackendError(
        f"backend=compiled has no kernel for controller {t.__name__}; use backend=python or "
        "hybrid"
    )


#: The zoo's controllers (controllers.zoo_kernels): program kind, layout and trailing block.
ZOO_KINDS: dict[type, int] = {
    TorsionFeedbackPD: ZK.ZOO_TORSION_PD,
    StateFeedback: ZK.ZOO_STATE_FEEDBACK,
    IntegralVTS: ZK.ZOO_INTEGRAL,
}
ZOO_LAYOUTS: dict[type, tuple[tuple[str, ...], str]] = {
    TorsionFeedbackPD: (ZK.TORSION_PD_LAYOUT, "observer"),
    StateFeedback: (ZK.STATE_FEEDBACK_LAYOUT, "observer"),
    IntegralVTS: (ZK.INTEGRAL_LAYOUT, "inner"),
}
#: The observers the zoo's kernels know (exact types), with the layout of their own fields.
ZOO_OBSERVERS: dict[type, tuple[str, ...]] = {
    VTSObserver: CK.OBSERVER_LAYOUT,
    DisturbanceObserver: ZK.DOB_LAYOUT,
}


def zoo_vector(ctl) -> np.ndarray:
    """The parameter vector of a zoo controller, after checking that its class, its
    observer's and (integral law) its inner controller's fields are their kernels' layouts."""
    t = type(ctl)
    layout, trailing = ZOO_LAYOUTS[t]
    try:
        check_fields(t, layout, blocks=(trailing,))
        if t is IntegralVTS:
            if type(ctl.inner) is not TorsionFeedbackPD:
                raise UnsupportedBackendError(
                    f"no compiled kernel for IntegralVTS around a {type(ctl.inner).__name__} "
                    "(only a TorsionFeedbackPD); use backend=python or hybrid"
                )
            zoo_vector(ctl.inner)
        else:
            obs = ctl.observer
            if obs is not None and type(obs) is not LinearTorqueObserver:
                if type(obs) not in ZOO_OBSERVERS:
                    raise UnsupportedBackendError(
                        f"no compiled kernel for the observer {type(obs).__name__}; use "
                        "backend=python or hybrid"
                    )
                check_fields(type(obs), ZOO_OBSERVERS[type(obs)])
    except ValueError as exc:
        raise UnsupportedBackendError(f"{exc}, or use backend=python") from None
    return np.asarray(ctl.params_vector, dtype=float)
