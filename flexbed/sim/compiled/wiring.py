"""How the compiled plant and loop reach the kernels: program interpreters, no maths.

Plain numba-compatible functions (compiled by :mod:`flexbed.sim.compiled.jit` like the kernels)
that walk the flat programs built by :mod:`flexbed.sim.compiled.programs` and call the shared
kernels in the same order as the Python classes do.

Plant program ``cfg`` (float64), with parameter vectors concatenated in ``par``::

    [n_joints, n_forces, n_actuators,
     per joint:    qadr, dadr, damping, parallel (0/1), n_parts,
                   per part: kind, par_start, par_len, mem_start, mem_len
     per force:    qadr, dadr, gain, phi code
     per actuator: id, kind, par_start, par_len, mem_start, mem_len]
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
from flexbed.sim.plant_kernels import add_generalized_force, subtract_joint_torque
from hysteresis.kernels import joint_torque, operator_advance, operator_output, parallel_output

INLINE = ("part_output",)  # see hysteresis.kernels.INLINE
HEADER = 3
JOINT = 5
PART = 5
FORCE = 4
ACTUATOR = 6


def part_output(parts, i, x):
    """Output of part ``i`` of the part records ``parts = (cfg, first record, par, mem)``."""
    cfg, o, par, mem = parts
    o += PART * i
    ps, pl, ms, ml = int(cfg[o + 1]), int(cfg[o + 2]), int(cfg[o + 3]), int(cfg[o + 4])
    return operator_output(int(cfg[o]), par[ps : ps + pl], mem[ms : ms + ml], x)


def law_output(cfg, b, par, mem, x):
    """``torsion_map.output(x, memory)`` of the joint record at ``b``: a Parallel's sum
    :func:`hysteresis.kernels.parallel_output`, a bare operator its own output."""
    parts = (cfg, b + JOINT, par, mem)
    if cfg[b + 3] == 0.0:
        return part_output(parts, 0, x)
    return parallel_output(part_output, parts, int(cfg[b + 4]), x)


def plant_passive(cfg, par, qpos, qvel, qfrc, mem):
    """``Plant.passive``: each joint's torque, then each generalized force, into ``qfrc``
    (:mod:`flexbed.sim.plant_kernels`)."""
    b = HEADER
    for _ in range(int(cfg[0])):
        qadr, dadr = int(cfg[b]), int(cfg[b + 1])
        h = law_output(cfg, b, par, mem, qpos[qadr])
        subtract_joint_torque(qfrc, dadr, joint_torque(h, cfg[b + 2], qvel[dadr]))
        b += JOINT + PART * int(cfg[b + 4])
    for _ in range(int(cfg[1])):
        qadr, dadr = int(cfg[b]), int(cfg[b + 1])
        add_generalized_force(qfrc, dadr, cfg[b + 2], phi_term(cfg[b + 3], qpos[qadr], qvel[dadr]))
        b += FORCE


def actuator_start(cfg):
    """Offset of the first actuator record."""
    b = HEADER
    for _ in range(int(cfg[0])):
        b += JOINT + PART * int(cfg[b + 4])
    return b + FORCE * int(cfg[1])


def actuator_force(cfg, par, ctrl, mem, aid):
    """``Plant.actuator_bias``: delivered ``u = operator.output(ctrl, memory)`` (0 if ``aid``
    is not a hysteretic actuator)."""
    b = actuator_start(cfg)
    for _ in range(int(cfg[2])):
        if int(cfg[b]) == aid:
            ps, pl, ms, ml = int(cfg[b + 2]), int(cfg[b + 3]), int(cfg[b + 4]), int(cfg[b + 5])
            return operator_output(int(cfg[b + 1]), par[ps : ps + pl], mem[ms : ms + ml], ctrl[aid])
        b += ACTUATOR
    return 0.0


def plant_commit(cfg, par, qpos, ctrl, mem):
    """``Plant.commit``: joint memories to the current torsion, then actuator memories to the
    command held over the step."""
    b = HEADER
    for _ in range(int(cfg[0])):
        x = qpos[int(cfg[b])]
        o = b + JOINT
        for _ in range(int(cfg[b + 4])):
            ps, pl, ms, ml = int(cfg[o + 1]), int(cfg[o + 2]), int(cfg[o + 3]), int(cfg[o + 4])
            if ml:
                operator_advance(int(cfg[o]), par[ps : ps + pl], mem[ms : ms + ml], x)
            o += PART
        b += JOINT + PART * int(cfg[b + 4])
    b += FORCE * int(cfg[1])
    for _ in range(int(cfg[2])):
        aid = int(cfg[b])
        ps, pl, ms, ml = int(cfg[b + 2]), int(cfg[b + 3]), int(cfg[b + 4]), int(cfg[b + 5])
        operator_advance(int(cfg[b + 1]), par[ps : ps + pl], mem[ms : ms + ml], ctrl[aid])
        b += ACTUATOR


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
    else:
        u[0] = smc_step(sub, par, rise, fall, y[0], y[1], w)
