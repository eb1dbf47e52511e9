"""The motor drive's arithmetic, written once for both backends: exact stick, electrics.

Plain functions in the numba-compatible subset of Python (as :mod:`flexbed.sim.plant_kernels`):
:class:`~flexbed.sim.motor_stick.StickingMotorPlant`, :class:`~flexbed.sim.actuator
.ActuatorPlant`, :class:`~flexbed.sim.actuator.DrivenPlant` and
:class:`~flexbed.sim.electrics.MotorElectrics` call them on numpy arrays, and
:mod:`flexbed.sim.compiled` jit-compiles the very same functions.

**Friction vector** (:data:`FRICTION_LAYOUT`): the break-away and Coulomb levels per direction,
the native viscous ``B`` and the extra viscous part ``B⁻ − B`` for θ̇ < 0, the Stribeck velocity.
The rotor's drive (every torque but the dry friction) is ``d = τ_m − B θ̇ − [θ̇ < 0](B⁻ − B) θ̇
− τ_joint``; sticking, the friction is ``−clip(d, −f_s⁻, f_s⁺)``; slipping in direction σ it is
``−σ [f_c + (f_s − f_c) e^{−(θ̇/v_s)²}]`` (levels of direction σ). Switching rule: module doc of
:mod:`flexbed.sim.motor_stick`.

**Electrics vector** (:data:`ELECTRICS_LAYOUT`, built by
:meth:`flexbed.sim.electrics.MotorElectrics.vector` for one step ``h``): k_t, R, L, ω_c, the
limits, the PI gains, the step's matrix exponential ``E`` and ``Φ = A⁻¹(E − I)`` of the loop,
the RL decay ``e^{−hR/L}``, then the ripple and the cogging harmonics (each: count, then
``order, amplitude, phase`` per harmonic). The state ``[i, ∫e, ω_m held]`` lives in userdata.
"""

from __future__ import annotations

import math

from flexbed.sim.plant_kernels import add_generalized_force
from hysteresis.layout import offsets

__all__ = [
    "ELECTRICS_LAYOUT",
    "ELECTRIC_SLOTS",
    "FRICTION_LAYOUT",
    "current_reference",
    "drive_command",
    "drive_torque",
    "electrics_advance",
    "electrics_voltage",
    "fourier",
    "hold_rotor",
    "motor_drive",
    "motor_torque",
    "needs_rest",
    "stick_friction",
    "stick_passive",
    "stick_settle",
    "stick_switch",
    "within_breakaway",
]

FRICTION_LAYOUT = ("fc_pos", "fs_pos", "fc_neg", "fs_neg", "B", "extra_neg", "vs")
FC_POS, FS_POS, FC_NEG, FS_NEG, VISCOUS, EXTRA_NEG, VS = offsets(
    FRICTION_LAYOUT, "fc_pos", "fs_pos", "fc_neg", "fs_neg", "B", "extra_neg", "vs"
)

ELECTRICS_LAYOUT = (
    "torque_constant", "resistance", "inductance", "bandwidth", "bus_voltage", "current_limit",
    "kp", "ki", "e00", "e01", "e10", "e11", "p00", "p01", "p10", "p11", "decay",
    "ripple[]", "cogging[]",
)  # fmt: skip
(KT, RES, IND, BANDWIDTH, BUS, CURRENT_LIMIT, KP, KI, E00, E01, E10, E11, P00, P01, P10, P11,
 DECAY, RIPPLE) = offsets(
    ELECTRICS_LAYOUT, "torque_constant", "resistance", "inductance", "bandwidth", "bus_voltage",
    "current_limit", "kp", "ki", "e00", "e01", "e10", "e11", "p00", "p01", "p10", "p11", "decay",
    "ripple[]",
)  # fmt: skip
#: The electric state in userdata: current, PI integral, the rotor speed held over the step.
CURRENT, INTEGRAL, SPEED = 0, 1, 2
ELECTRIC_SLOTS = 3


# -- electrics -----------------------------------------------------------------------------------
def fourier(p, start, angle):
    """``Σ a sin(n angle + φ)`` over the harmonics at ``p[start]`` (count, then triples)."""
    s = 0.0
    for k in range(int(p[start])):
        o = start + 1 + 3 * k
        s += p[o + 1] * math.sin(p[o] * angle + p[o + 2])
    return s


def motor_torque(p, current, angle):
    """``τ_m = k_t i (1 + r(θ_m)) + c(θ_m)`` at rotor angle θ_m."""
    cogging = RIPPLE + 1 + 3 * int(p[RIPPLE])
    return p[KT] * current * (1.0 + fourier(p, RIPPLE, angle)) + fourier(p, cogging, angle)


def drive_torque(p, ratio, current, angle):
    """The drive's output-side torque ``N τ_m(i, N θ)`` at the link-side rotor angle θ."""
    return ratio * motor_torque(p, current, ratio * angle)


def _clip(value, limit):
    if limit <= 0.0:
        return value
    return min(max(value, -limit), limit)


def current_reference(p, command):
    """The current loop's reference i*: ``command`` clipped to the current limit (none if 0)."""
    return _clip(command, p[CURRENT_LIMIT])


def drive_command(ctrl, lo, hi, scale):
    """The electrics' command from the actuator's ``ctrl``: clamped to ``[lo, hi]`` as MuJoCo
    clamps a limited ``ctrl`` (±inf when it does not), then times ``scale`` (1/(N k_t) in
    torque mode). The drive reads ``ctrl`` itself, so MuJoCo's own clamp, which acts on the
    actuator's gain term only, would not reach it."""
    return min(max(ctrl, lo), hi) * scale


def electrics_voltage(p, command, i, z):
    """The armature voltage at the start of a step, clipped to the bus: the command itself
    without a current loop, else ``K_p (i* − i) + K_i ∫e`` with i* clipped to the limit."""
    if p[BANDWIDTH] == 0.0:
        return _clip(command, p[BUS])
    ref = current_reference(p, command)
    return _clip(p[KP] * (ref - i) + p[KI] * z, p[BUS])


def electrics_advance(p, command, speed, state):
    """``state[:2] = [i, ∫e]`` after one step with ``command`` and rotor ``speed`` held
    (exact: the loop's matrix exponential, or the RL decay while the voltage is clipped or
    without a loop; the integrator then holds)."""
    i, z = state[CURRENT], state[INTEGRAL]
    emf = p[KT] * speed
    if p[BANDWIDTH] > 0.0:
        ref = current_reference(p, command)
        v = p[KP] * (ref - i) + p[KI] * z
        if p[BUS] <= 0.0 or abs(v) <= p[BUS]:
            b0, b1 = (p[KP] * ref - emf) / p[IND], ref
            state[CURRENT] = (p[E00] * i + p[E01] * z) + (p[P00] * b0 + p[P01] * b1)
            state[INTEGRAL] = (p[E10] * i + p[E11] * z) + (p[P10] * b0 + p[P11] * b1)
            return
    i_inf = (electrics_voltage(p, command, i, z) - emf) / p[RES]
    state[CURRENT] = i_inf + (i - i_inf) * p[DECAY]


# -- exact stick ---------------------------------------------------------------------------------
def motor_drive(f, torque, v, joint_torque):
    """The drive on the rotor: ``τ_m − B θ̇ − [θ̇ < 0](B⁻ − B) θ̇ − τ_joint``."""
    extra = f[EXTRA_NEG] * v if v < 0.0 else 0.0
    return torque - (f[VISCOUS] * v + extra) - joint_torque


def stick_friction(f, sigma, drive, v):
    """Dry friction of mode ``sigma``: sticking (0) ``−clip(d, −f_s⁻, f_s⁺)``; slipping (±1)
    ``−σ [f_c + (f_s − f_c) e^{−(θ̇/v_s)²}]`` with the levels of direction σ."""
    if sigma == 0.0:
        return -min(max(drive, -f[FS_NEG]), f[FS_POS])
    if sigma > 0.0:
        fc, fs = f[FC_POS], f[FS_POS]
    else:
        fc, fs = f[FC_NEG], f[FS_NEG]
    r = v / f[VS]
    return -sigma * (fc + (fs - fc) * math.exp(-(r * r)))


def stick_passive(qfrc, dadr, f, sigma, drive, v):
    """The rotor's passive forces beyond the native damping: the dry friction of the mode,
    and the asymmetric viscous part ``−(B⁻ − B) θ̇`` for θ̇ < 0."""
    add_generalized_force(qfrc, dadr, 1.0, stick_friction(f, sigma, drive, v))
    if v < 0.0:
        add_generalized_force(qfrc, dadr, -f[EXTRA_NEG], v)


def within_breakaway(f, drive):
    return -f[FS_NEG] <= drive <= f[FS_POS]


def stick_switch(f, sigma, v, drive_at_rest):
    """The mode after an accepted step: 0 stick, ±1 slip (module doc of
    :mod:`flexbed.sim.motor_stick`). ``drive_at_rest`` is read only when the rule needs it
    (:func:`needs_rest`)."""
    if sigma != 0.0 and sigma * v > 0.0:
        return sigma
    if within_breakaway(f, drive_at_rest):
        return 0.0
    return 1.0 if drive_at_rest > 0.0 else -1.0


def needs_rest(sigma, v):
    """Whether :func:`stick_switch` reads the drive at rest (sticking, or θ̇ reached zero)."""
    return sigma == 0.0 or sigma * v <= 0.0


def hold_rotor(qpos, qvel, mq, md, tq, td, angle):
    """Rotor exactly at ``angle`` with θ̇ = 0; the link keeps q and q̇ (x = θ − q)."""
    qpos[tq] += angle - qpos[mq]
    qpos[mq] = angle
    qvel[td] -= qvel[md]
    qvel[md] = 0.0


def stick_settle(qpos, qvel, mem, slot, mq, md, tq, td, f, drive_at_rest):
    """The switching after an accepted step when :func:`needs_rest`: the new mode into
    ``mem[slot]``; a stick holds the rotor at its stick angle ``mem[slot + 1]`` (a new stick
    takes the current angle)."""
    sigma = mem[slot]
    new = stick_switch(f, sigma, qvel[md], drive_at_rest)
    if new == 0.0:
        if sigma != 0.0:
            mem[slot + 1] = qpos[mq]
        hold_rotor(qpos, qvel, mq, md, tq, td, mem[slot + 1])
    mem[slot] = new
