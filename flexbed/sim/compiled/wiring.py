"""How the compiled plant and loop reach the kernels: program interpreters, no maths.

Plain numba-compatible functions (compiled by :mod:`flexbed.sim.compiled.jit` like the kernels)
that walk the flat programs built by :mod:`flexbed.sim.compiled.programs` and call the shared
kernels in the same order as the Python classes do.

Plant program ``cfg`` (float64), with parameter vectors concatenated in ``par``: a
:data:`PLANT_HEADER`, then per joint a :data:`JOINT_RECORD` followed by one
:data:`PART_RECORD` per part, per generalized force a :data:`FORCE_RECORD`, per hysteretic
actuator an :data:`ACTUATOR_RECORD`, per electric drive a :data:`DRIVE_RECORD` and per motor
with the exact stick a :data:`STICK_RECORD` (:mod:`flexbed.sim.compiled.drives` builds those
two; the arithmetic is :mod:`flexbed.sim.drive_kernels`). These tuples are the one
definition of the records: :mod:`flexbed.sim.compiled.programs` builds them by name
(:func:`hysteresis.layout.record`) and the interpreters below read them through the offsets
derived from them.
"""

from __future__ import annotations

from controllers.kernels import (
    ARM,
    CHIRP,
    PD,
    SINE,
    VTS,
    arm_step,
    chirp_step,
    motor_pd,
    phi_term,
    sine_torque,
    smc_step,
    vts_step,
)
from controllers.zoo_kernels import ZOO_TORSION_PD, zoo_control
from flexbed.sim.drive_kernels import (
    ELECTRIC_SLOTS,
    SPEED,
    drive_command,
    drive_torque,
    electrics_advance,
    motor_drive,
    needs_rest,
    stick_passive,
    stick_settle,
)
from flexbed.sim.plant_kernels import add_generalized_force, subtract_joint_torque
from hysteresis.kernels import joint_torque, operator_advance, operator_output, parallel_output
from hysteresis.layout import offsets

INLINE = ("part_output",)  # see hysteresis.kernels.INLINE

PLANT_HEADER = ("n_joints", "n_forces", "n_actuators", "n_drives", "n_sticks")
JOINT_RECORD = ("qadr", "dadr", "damping", "parallel", "n_parts")
#: An operator: its kind, its parameter vector in ``par`` and its memory in ``userdata``.
PART_RECORD = ("kind", "par_start", "par_len", "mem_start", "mem_len")
FORCE_RECORD = ("qadr", "dadr", "gain", "phi")
ACTUATOR_HEAD = ("id",)
ACTUATOR_RECORD = (*ACTUATOR_HEAD, *PART_RECORD)
#: An electric drive: its actuator, rotor hinge, electric state ``[i, ∫e, ω_m]`` at ``slot``,
#: ratio N, command scale, electrics vector in ``par``.
DRIVE_RECORD = (
    "id", "qadr", "dadr", "slot", "ratio", "scale", "ctrl_lo", "ctrl_hi", "par_start", "par_len",
)  # fmt: skip
#: The exact stick on a rotor: its hinge, the torsion hinge, mode and stick angle at ``slot``,
#: the torsion joint's record (offset in ``cfg``), the motor torque — the electric drive's
#: record (offset, ``drive`` >= 0) or ``gear · ctrl[actuator]`` — and the friction vector.
STICK_RECORD = (
    "motor_q", "motor_d", "torsion_q", "torsion_d", "slot", "joint", "actuator", "gear", "drive",
    "par_start", "par_len",
)  # fmt: skip

HEADER, JOINT, PART = len(PLANT_HEADER), len(JOINT_RECORD), len(PART_RECORD)
FORCE, ACTUATOR = len(FORCE_RECORD), len(ACTUATOR_RECORD)
DRIVE, STICK = len(DRIVE_RECORD), len(STICK_RECORD)
H_JOINTS, H_FORCES, H_ACTUATORS, H_DRIVES, H_STICKS = offsets(
    PLANT_HEADER, "n_joints", "n_forces", "n_actuators", "n_drives", "n_sticks"
)
J_QADR, J_DADR, J_DAMPING, J_PARALLEL, J_N_PARTS = offsets(
    JOINT_RECORD, "qadr", "dadr", "damping", "parallel", "n_parts"
)
P_KIND, P_PAR_START, P_PAR_LEN, P_MEM_START, P_MEM_LEN = offsets(
    PART_RECORD, "kind", "par_start", "par_len", "mem_start", "mem_len"
)
F_QADR, F_DADR, F_GAIN, F_PHI = offsets(FORCE_RECORD, "qadr", "dadr", "gain", "phi")
(A_ID,) = offsets(ACTUATOR_RECORD, "id")
(D_ID, D_QADR, D_DADR, D_SLOT, D_RATIO, D_SCALE, D_CTRL_LO, D_CTRL_HI, D_PAR_START,
 D_PAR_LEN) = offsets(DRIVE_RECORD, *DRIVE_RECORD)  # fmt: skip
(S_MOTOR_Q, S_MOTOR_D, S_TORSION_Q, S_TORSION_D, S_SLOT, S_JOINT, S_ACTUATOR, S_GEAR, S_DRIVE,
 S_PAR_START, S_PAR_LEN) = offsets(STICK_RECORD, *STICK_RECORD)  # fmt: skip
A_PART = len(ACTUATOR_HEAD)  # the actuator's operator: a part record


def part_at(cfg, o, par, mem):
    """``(kind, parameters, memory)`` of the part record at ``cfg[o]``."""
    ps, pl = int(cfg[o + P_PAR_START]), int(cfg[o + P_PAR_LEN])
    ms, ml = int(cfg[o + P_MEM_START]), int(cfg[o + P_MEM_LEN])
    return int(cfg[o + P_KIND]), par[ps : ps + pl], mem[ms : ms + ml]


def part_output(parts, i, x):
    """Output of part ``i`` of the part records ``parts = (cfg, first record, par, mem)``."""
    cfg, o, par, mem = parts
    kind, p, s = part_at(cfg, o + PART * i, par, mem)
    return operator_output(kind, p, s, x)


def law_output(cfg, b, par, mem, x):
    """``torsion_map.output(x, memory)`` of the joint record at ``b``: a Parallel's sum
    :func:`hysteresis.kernels.parallel_output`, a bare operator its own output."""
    parts = (cfg, b + JOINT, par, mem)
    if cfg[b + J_PARALLEL] == 0.0:
        return part_output(parts, 0, x)
    return parallel_output(part_output, parts, int(cfg[b + J_N_PARTS]), x)


def plant_passive(cfg, par, qpos, qvel, qfrc, mem, ctrl):
    """``Plant.passive``: each joint's torque, then each generalized force, into ``qfrc``
    (:mod:`flexbed.sim.plant_kernels`); then each stick's friction
    (``StickingMotorPlant.passive``)."""
    b = HEADER
    for _ in range(int(cfg[H_JOINTS])):
        qadr, dadr = int(cfg[b + J_QADR]), int(cfg[b + J_DADR])
        h = law_output(cfg, b, par, mem, qpos[qadr])
        subtract_joint_torque(qfrc, dadr, joint_torque(h, cfg[b + J_DAMPING], qvel[dadr]))
        b += JOINT + PART * int(cfg[b + J_N_PARTS])
    for _ in range(int(cfg[H_FORCES])):
        qadr, dadr = int(cfg[b + F_QADR]), int(cfg[b + F_DADR])
        phi = phi_term(cfg[b + F_PHI], qpos[qadr], qvel[dadr])
        add_generalized_force(qfrc, dadr, cfg[b + F_GAIN], phi)
        b += FORCE
    if cfg[H_STICKS] == 0.0:  # no walk to the records for a plant without any
        return
    b = stick_start(cfg)
    for _ in range(int(cfg[H_STICKS])):
        f = _vector(cfg, b + S_PAR_START, b + S_PAR_LEN, par)
        md = int(cfg[b + S_MOTOR_D])
        sigma = mem[int(cfg[b + S_SLOT])]
        drive = stick_drive(cfg, b, par, qpos, qvel, ctrl, mem, False) if sigma == 0.0 else 0.0
        stick_passive(qfrc, md, f, sigma, drive, qvel[md])
        b += STICK


def actuator_start(cfg):
    """Offset of the first actuator record."""
    b = HEADER
    for _ in range(int(cfg[H_JOINTS])):
        b += JOINT + PART * int(cfg[b + J_N_PARTS])
    return b + FORCE * int(cfg[H_FORCES])


def actuator_force(cfg, par, qpos, ctrl, mem, aid):
    """``Plant.actuator_bias``: delivered ``u = operator.output(ctrl, memory)`` of a hysteretic
    actuator, or an electric drive's ``N τ_m(i, N θ)`` (0 if ``aid`` is neither)."""
    b = actuator_start(cfg)
    for _ in range(int(cfg[H_ACTUATORS])):
        if int(cfg[b + A_ID]) == aid:
            kind, p, s = part_at(cfg, b + A_PART, par, mem)
            return operator_output(kind, p, s, ctrl[aid])
        b += ACTUATOR
    for _ in range(int(cfg[H_DRIVES])):
        if int(cfg[b + D_ID]) == aid:
            return drive_output(cfg, b, par, qpos, mem)
        b += DRIVE
    return 0.0


def _vector(cfg, at_start, at_len, par):
    ps = int(cfg[at_start])
    return par[ps : ps + int(cfg[at_len])]


def drive_output(cfg, b, par, qpos, mem):
    """The torque ``N τ_m(i, N θ)`` of the drive record at ``b``."""
    p = _vector(cfg, b + D_PAR_START, b + D_PAR_LEN, par)
    i = mem[int(cfg[b + D_SLOT])]
    return drive_torque(p, cfg[b + D_RATIO], i, qpos[int(cfg[b + D_QADR])])


def drive_start(cfg):
    """Offset of the first drive record."""
    return actuator_start(cfg) + ACTUATOR * int(cfg[H_ACTUATORS])


def stick_start(cfg):
    """Offset of the first stick record."""
    return drive_start(cfg) + DRIVE * int(cfg[H_DRIVES])


def stick_drive(cfg, b, par, qpos, qvel, ctrl, mem, at_rest):
    """``StickingMotorPlant.drive`` (or ``drive_at_rest``) of the stick record at ``b``."""
    f = _vector(cfg, b + S_PAR_START, b + S_PAR_LEN, par)
    j = int(cfg[b + S_JOINT])
    md, td = int(cfg[b + S_MOTOR_D]), int(cfg[b + S_TORSION_D])
    if cfg[b + S_DRIVE] >= 0.0:
        torque = drive_output(cfg, int(cfg[b + S_DRIVE]), par, qpos, mem)
    else:
        torque = cfg[b + S_GEAR] * ctrl[int(cfg[b + S_ACTUATOR])]
    x = qpos[int(cfg[b + S_TORSION_Q])]
    if at_rest:
        v, xdot = 0.0, qvel[td] - qvel[md]
    else:
        v, xdot = qvel[md], qvel[td]
    joint = joint_torque(law_output(cfg, j, par, mem, x), cfg[j + J_DAMPING], xdot)
    return motor_drive(f, torque, v, joint)


def plant_hold_speed(cfg, qvel, mem):
    """``Plant.hold_speed``: each drive's rotor speed into its state, before the step."""
    if cfg[H_DRIVES] == 0.0:  # no walk to the records for a plant without any
        return
    b = drive_start(cfg)
    for _ in range(int(cfg[H_DRIVES])):
        mem[int(cfg[b + D_SLOT]) + SPEED] = qvel[int(cfg[b + D_DADR])]
        b += DRIVE


def plant_commit(cfg, par, qpos, qvel, ctrl, mem):
    """``Plant.commit``: joint memories to the current torsion, then actuator memories to the
    command held over the step, then each drive's electrics (command and speed held), then each
    stick's switching (``StickingMotorPlant.commit``)."""
    b = HEADER
    for _ in range(int(cfg[H_JOINTS])):
        x = qpos[int(cfg[b + J_QADR])]
        o = b + JOINT
        for _ in range(int(cfg[b + J_N_PARTS])):
            kind, p, s = part_at(cfg, o, par, mem)
            if len(s):  # memoryless parts have nothing to advance
                operator_advance(kind, p, s, x)
            o += PART
        b += JOINT + PART * int(cfg[b + J_N_PARTS])
    b += FORCE * int(cfg[H_FORCES])
    for _ in range(int(cfg[H_ACTUATORS])):
        aid = int(cfg[b + A_ID])
        kind, p, s = part_at(cfg, b + A_PART, par, mem)
        operator_advance(kind, p, s, ctrl[aid])
        b += ACTUATOR
    for _ in range(int(cfg[H_DRIVES])):
        p = _vector(cfg, b + D_PAR_START, b + D_PAR_LEN, par)
        slot = int(cfg[b + D_SLOT])
        command = drive_command(
            ctrl[int(cfg[b + D_ID])], cfg[b + D_CTRL_LO], cfg[b + D_CTRL_HI], cfg[b + D_SCALE]
        )
        speed = cfg[b + D_RATIO] * mem[slot + SPEED]
        electrics_advance(p, command, speed, mem[slot : slot + ELECTRIC_SLOTS])
        b += DRIVE
    for _ in range(int(cfg[H_STICKS])):
        slot, md = int(cfg[b + S_SLOT]), int(cfg[b + S_MOTOR_D])
        if needs_rest(mem[slot], qvel[md]):
            f = _vector(cfg, b + S_PAR_START, b + S_PAR_LEN, par)
            rest = stick_drive(cfg, b, par, qpos, qvel, ctrl, mem, True)
            stick_settle(
                qpos, qvel, mem, slot, int(cfg[b + S_MOTOR_Q]), md, int(cfg[b + S_TORSION_Q]),
                int(cfg[b + S_TORSION_D]), f, rest,
            )  # fmt: skip
        b += STICK


def control(kind, sub, par, tab, rise, fall, t, y, state, new_state, u, w):
    """One controller update of ``kind`` into ``new_state``, ``u``, ``w``."""
    if kind == SINE:
        u[0] = sine_torque(par, t)
    elif kind == PD:
        u[0], w[0] = motor_pd(par, y[0], y[1])
    elif kind == VTS:
        vts_step(par, y, state, new_state, u, w)
    elif kind == ARM:
        arm_step(par, tab, t, y, state, new_state, u, w)
    elif kind == CHIRP:
        chirp_step(par, t, y, u, w)
    elif kind >= ZOO_TORSION_PD:  # the observer/controller zoo (controllers.zoo_kernels)
        zoo_control(kind, par, y, state, new_state, u, w)
    else:
        u[0] = smc_step(sub, par, rise, fall, y[0], y[1], w)
