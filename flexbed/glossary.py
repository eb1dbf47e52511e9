"""What every scenario parameter and every metric means: unit, admissible range, one line.

The one place these words live: ``flexbed params`` prints them, the campaign report labels its
axes with them. Names with a joint suffix (``kp_2``, ``peak_abs_x_1``) are looked up without it
and the sentence says which joint. A name that means something else in one parameter class
(``g`` is a torque in the VTS scenarios, the gravitational acceleration in the SMC ones) has
an entry keyed by that class's name. Choices of ``Literal`` fields are read from the type, not
written here.
"""

from __future__ import annotations

import dataclasses
import re
import typing
from dataclasses import dataclass

from flexbed.sim.backends import BACKENDS
from flexbed.sim.models import DT_RANGE

__all__ = ["METRICS", "PARAMETERS", "RUN_OPTIONS", "Term", "metric", "parameter", "parameter_rows"]


@dataclass(frozen=True)
class Term:
    """Unit (``"1"`` for a pure number, ``""`` for a choice or a flag), range, meaning."""

    unit: str
    range: str
    meaning: str


T = Term
_P: dict[str, Term] = {
    # plant: one flexible joint (VTS Table I)
    "J": T("kg·m²", "> 0", "motor-side inertia"),
    "H": T("kg·m²", "> 0", "link-side inertia (Table I: Hmin = 0.5 … Hmax = 2)"),
    "B": T("N·m·s/rad", ">= 0", "motor viscous friction"),
    "D": T("N·m·s/rad", ">= 0", "joint (torsion) damping"),
    "law": T(
        "", "", "torsion–torque law h(x): linear k x, cubic k x + p x³, or cubic + Coulomb stop"
    ),
    "k": T("N·m/rad", "> 0", "linear torsion stiffness"),
    "p": T("N·m/rad³", ">= 0", "cubic torsion stiffness"),
    "c": T("N·m", ">= 0", "Coulomb (hysteresis) torque of the stop element"),
    "k_stick": T("N·m/rad", "> 0", "pre-sliding stiffness of the stop element (models sticking)"),
    "g": T("N·m", "any", "constant gravity torque on the link, switched on at t = 0"),
    "theta0": T("rad", "finite", "initial motor and link angle θ(0) = q(0) (at rest)"),
    "dt": T("s", DT_RANGE, "MuJoCo time step"),
    "integrator": T("", "", "MuJoCo integrator"),
    "duration": T("s", "> 0", "simulated time (also --duration)"),
    # controllers: PD + torsion feedback
    "kp": T("N·m/rad", ">= 0", "PD proportional gain on the motor angle"),
    "kd": T("N·m·s/rad", ">= 0", "PD derivative gain on the motor velocity"),
    "theta_ref": T("rad", "finite", "motor angle reference θ_r"),
    "u_ff": T("N·m", "finite", "constant feed-forward torque"),
    "L": T("1/s", "> 0", "observer gain of the virtual torsion sensor"),
    "torsion_feedback": T(
        "", "", "source of the torsion x̃ fed back: none, observer (vts), encoder"
    ),
    "gravity_ff": T("", "true|false", "feed-forward u_ff = g"),
    "inverse": T(
        "", "", "x̃ = h⁻¹(r) ignoring (memoryless) or tracking (hysteretic) the Coulomb term"
    ),
    "control_every": T("steps", ">= 1", "control period in physics steps"),
    "record_every": T(
        "steps", "1 or k·control_every", "record period in physics steps (keeps the final row)"
    ),
    # open loop
    "amplitude": T("N·m", "any", "amplitude of the open-loop motor torque (sine, chirp)"),
    "frequency": T("Hz", "any", "frequency of the sine motor torque"),
    # identification excitation (decaying chirp)
    "f_start": T("Hz", ">= 0", "chirp frequency at t = 0"),
    "f_stop": T("Hz", ">= 0", "chirp frequency reached at the end of the run"),
    "decay": T("s", "> 0", "time constant of the chirp amplitude's decay"),
    # arm
    "rotor_inertia": T("kg·m²", "> 0", "motor rotor inertia J_m"),
    "gear_ratio": T("1", "> 0", "gear ratio N (armature N² J_m)"),
    "payload_mass": T("kg", ">= 0", "tip payload carried by the plant"),
    "payload_model": T("kg", ">= 0", "payload the controller's feed-forward assumes"),
    "u_max": T("N·m", ">= 0", "motor torque limit at the gear output (0 = unlimited)"),
    # sensing and actuation layer (docs/sensing.md); defaults are the ideal layer
    "counts_motor": T("counts/rev", ">= 0", "motor encoder resolution (0 = exact angle)"),
    "counts_link": T("counts/rev", ">= 0", "link encoder resolution (0 = exact angle)"),
    "noise_motor": T("rad", ">= 0", "std of Gaussian noise on the motor angle, before rounding"),
    "noise_link": T("rad", ">= 0", "std of Gaussian noise on the link angle, before rounding"),
    "velocity": T("", "", "velocity the controller sees: exact, backward difference or filtered"),
    "velocity_cutoff": T("rad/s", "> 0", "cut-off ω_c of the first-order velocity filter"),
    "torque_gain_error": T("1", "> -1", "relative gain error ε_g of the torque measurement"),
    "torque_offset": T("N·m", "finite", "offset τ_0 of the torque (current) measurement"),
    "torque_noise": T("N·m", ">= 0", "std of Gaussian noise on the torque measurement"),
    "u_rate": T("N·m/s", ">= 0", "actuator slew-rate limit (0 = none)"),
    "u_lag": T("s", ">= 0", "time constant of the first-order torque-loop lag (0 = none)"),
    "delay": T("control periods", ">= 0", "control delay, whole periods (sample and hold)"),
    # motor friction and link load
    "fc": T("N·m", ">= 0", "Coulomb friction level of the motor hinge"),
    "fs": T("N·m", ">= 0", "static (Stribeck peak) friction level of the motor hinge"),
    "vs": T("rad/s", "> 0", "Stribeck velocity"),
    "v_eps": T("rad/s", "> 0", "regularisation velocity of the dry friction, tanh(v/v_eps)"),
    "observer_friction": T("", "", "friction model f(θ̇) the observer assumes"),
    "friction": T("", "", "motor dry friction model: stick (exact stick–slip) or tanh"),
    "actuator": T("", "file", "actuator file (actuators/*.toml or a path); empty: none"),
    "fc_neg": T("N·m", ">= 0 (< 0: = fc)", "Coulomb level of the motor hinge for θ̇ < 0"),
    "fs_neg": T("N·m", ">= 0 (< 0: = fs)", "static friction level of the motor hinge for θ̇ < 0"),
    "B_neg": T("N·m·s/rad", ">= 0 (< 0: = B)", "motor viscous friction for θ̇ < 0"),
    "load": T("", "", "link load: constant g, or pendulum g·cos q (g = m·g·l)"),
    "deflection_ff": T("", "true|false", "motor reference θ_r = q_r + h⁻¹(τ_ff)"),
    "feedforward": T("", "true|false", "rigid-model inverse-dynamics feed-forward"),
    "q1_start": T("rad", "finite", "start angle of link 1"),
    "q2_start": T("rad", "finite", "start angle of link 2"),
    "q1_target": T("rad", "finite", "target angle of link 1"),
    "q2_target": T("rad", "finite", "target angle of link 2"),
    "move_time": T("s", "> 0", "duration of the point-to-point move"),
    "settle_band": T("rad", "> 0", "band |q − q_r| for the settling time"),
    "hold_window": T("s", "> 0", "final window over which the regulation error is scored"),
    # SMC (Section 5 of the SMC paper)
    "controller": T(
        "", "", "sliding-mode law: Theorem 3.1, Lemma 3.1, classic, backlash, dead zone"
    ),
    "lambda_": T("1/s", "> 0", "slope λ of the sliding surface s = x2 + λ x1"),
    "epsilon": T("rad/s", ">= 0", "boundary-layer width ε (0 = pure switching)"),
    "eta": T("N·m", "> 0", "reaching margin η added to the bound ρ"),
    "kappa": T("1", ">= 1", "smallest gain Θ"),
    "domain": T("", "", "where a line may be used: its segment (eq. 11) or where it bounds"),
    "plant_term": T("", "", "middle term φ(x) of the plant (the paper's is illegible)"),
    "perturbation": T("", "", "plant/actuator perturbation: nominal, random draw or a corner"),
    "hysteresis": T("", "", "actuator hysteresis family"),
    "outer": T("", "", "outer slopes m_s = m_r, m_i = m_l (tied) or perturbed freely"),
    "T": T("s", "> 0", "motor time constant (â1 = 1/T)"),
    "m": T("kg", "> 0", "load mass (â2 = m a, â3 = m g a)"),
    "a": T("m", "> 0", "link length"),
    "lever": T("m", "> 0", "lever of the MJCF point mass realising â3"),
    "m_r": T("1", "> 0", "slope of the right line u = m_r (v − c_r)"),
    "m_l": T("1", "> 0", "slope of the left line u = m_l (v − c_l)"),
    "m_t": T("1", ">= 0", "slope of the top line u = m_t v + c_t"),
    "m_b": T("1", ">= 0", "slope of the bottom line u = m_b v + c_b"),
    "c_t": T("N·m", "any", "intercept of the top line"),
    "c_b": T("N·m", "any", "intercept of the bottom line"),
    "c_r": T("N·m", "any", "v-intercept of the right line"),
    "c_l": T("N·m", "any", "v-intercept of the left line"),
    "backlash_u_max": T("N·m", "> 0", "|c_t| = |c_b| of the backlash special case"),
    "classic_gain": T("1", "> 0", "actuator gain the classic baseline assumes (u = gain·v)"),
    "delta_a": T("1", "[0, 1)", "relative uncertainty of the a_i"),
    "delta_m": T("1", "[0, 1)", "relative uncertainty of the slopes m_j"),
    "delta_c": T("1", "[0, 1)", "relative uncertainty of the intercepts c_j"),
    "x10": T("rad", "finite", "initial link angle x1(0)"),
    "x20": T("rad/s", "finite", "initial link velocity x2(0)"),
}

#: Names that mean something else in one parameter class: ``(class name, field) -> Term``.
_BY_CLASS: dict[tuple[str, str], Term] = {
    ("SMCParams", "g"): T("m/s²", "> 0", "gravitational acceleration"),
    # robot.posture / robot.track: the default rule of flexbed/scenarios/robot.py
    ("RobotParams", "model"): T("", "path", "MJCF file of the robot ('' = mjcf/arm3)"),
    ("RobotParams", "joints"): T(
        "", "names", "joints made compliant, comma-separated ('' = every hinge with one actuator)"
    ),
    ("RobotParams", "actuators"): T(
        "",
        "path",
        "per-joint actuators TOML ('' = the rule: H = M_jj(start) − armature, "
        "J = max(armature, H/2), B = joint damping)",
    ),
    ("RobotParams", "posture"): T(
        "rad", "list", "target link angles ('' = first keyframe, else range middle / 0)"
    ),
    ("RobotParams", "start"): T("rad", "list", "start link angles ('' = the model's qpos0)"),
    ("RobotParams", "locked_rotor_hz"): T(
        "Hz", "> 0", "locked-rotor frequency f_lr (assumed): k = H (2π f_lr)²"
    ),
    ("RobotParams", "coulomb_torsion"): T(
        "rad", ">= 0", "Coulomb limit as torsion: c = k · this; k_stick = 1000 k"
    ),
    ("RobotParams", "joint_damping_ratio"): T("1", ">= 0", "transmission damping D = 2 ζ_t √(k H)"),
    ("RobotParams", "stiffness_scale"): T(
        "1", "> 0", "plant's k and p relative to the controller's joint model"
    ),
    ("RobotParams", "kp_ratio"): T("1", "> 0", "Kp = kp_ratio · k"),
    ("RobotParams", "damping_ratio"): T("1", "> 0", "Kd = 2 ζ √(Kp (J + H))"),
    ("RobotParams", "observer_ratio"): T("1", "> 0", "L = observer_ratio · √(Kp / (J + H))"),
    ("RobotParams", "gravity"): T("m/s²", "'model' or g", "gravity along −z (model: the MJCF's)"),
    ("ExcitationParams", "amplitude"): T("N·m", "> 0", "amplitude of the chirp motor torque"),
}

PARAMETERS = _P

#: What ``flexbed params`` prints for a field that has no entry yet.
UNDESCRIBED = T("?", "?", "(not described yet: see the scenario's docstring)")

#: Options of ``flexbed run`` that are not scenario parameters.
RUN_OPTIONS: dict[str, Term] = {
    "backend": T(
        "",
        "|".join(BACKENDS),
        "--set backend=…: auto = compiled if every part has a kernel, else hybrid (compiled "
        "plant, Python controller), else python; python for a run too short to repay "
        "loading numba (docs/kernels.md)",
    ),
    "control_period": T(
        "s", "k·dt", "--set control_period=…: the control period in seconds (sets control_every)"
    ),
    "record_period": T(
        "s", "k·control period", "--set record_period=…: keep one row per period (record_every)"
    ),
    "--seed": T("", "integer", "random seed of the run (noise, random perturbations)"),
    "--duration": T("s", "> 0", "simulated time, overrides the parameter duration"),
    "--controller": T("", "PKG.MODULE:FACTORY", "run with a plug-in controller (docs/plugins.md)"),
    "--params-from": T("", "IDENTIFIED_JSON", "joint law identified by flexbed identify"),
    "--viewer": T("", "[--slowdown F]", "watch in MuJoCo's viewer; push bodies with the mouse"),
}

METRICS: dict[str, Term] = {
    "q_final": T("rad", "", "link angle at the end"),
    "theta_final": T("rad", "", "motor angle at the end"),
    "x_final": T("rad", "", "torsion at the end"),
    "x_hat_final": T("rad", "", "observer's torsion estimate at the end"),
    "r_final": T("N·m", "", "observer's torque estimate at the end"),
    "peak_abs_x": T("rad", "", "largest |torsion|"),
    "peak_abs_tau": T("N·m", "", "largest |joint torque|"),
    "settling_time_q": T("s", "", "time after which |q − q_r| stays below 1e-3 rad"),
    "x1_final": T("rad", "", "link angle x1 at the end"),
    "x2_final": T("rad/s", "", "link velocity x2 at the end"),
    "s_final": T("rad/s", "", "sliding variable s at the end"),
    "time_to_band": T("s", "", "time after which |x1| stays below 1e-2 rad"),
    "x1_abs_max_last_1s": T("rad", "", "largest |x1| over the last second"),
    "q_abs_max_last_1s": T("rad", "", "largest |q| over the last second"),
    "q_rms_last_1s": T("rad", "", "RMS of the link angle q over the last second"),
    "u_chatter_rms_last_1s": T("N·m", "", "RMS of u − mean(u) over the last second (chattering)"),
    "v_sign_changes_per_step": T("1/step", "", "sign changes of the command v (chattering)"),
    "v_reversals_per_step": T("1/step", "", "direction reversals of v (chattering)"),
    "u_peak_to_peak_last_1s": T("N·m", "", "peak-to-peak delivered u over the last second"),
    "v_peak_to_peak_last_1s": T("N·m", "", "peak-to-peak command v over the last second"),
    "u_abs_max": T("N·m", "", "largest |u|"),
    "fraction_interior": T("1", "", "share of steps inside the characteristic's loop"),
    "fraction_quad_edge": T("1", "", "share of steps on the quadrilateral's edges"),
    "fraction_outer": T("1", "", "share of steps on the outer half-lines"),
    "fraction_in_layer": T("1", "", "share of steps inside the boundary layer"),
    "fraction_target_hit": T("1", "", "share of definite steps landing on the aimed segment"),
    "q_final_error": T("rad", "", "link angle error at the end"),
    "settling_time": T("s", "", "time after which |q − q_r| stays inside settle_band"),
    "ee_error_final": T("m", "", "end-effector position error at the end"),
    "ee_error_max": T("m", "", "largest end-effector error (p2p: run; regulation: hold window)"),
    "ee_error_rms": T("m", "", "RMS end-effector error over the same window"),
    "ee_settling_time": T("s", "", "time after which the end-effector error stays below 1 mm"),
    "H_min": T("kg·m²", "", "smallest link-side inertia over the workspace and payloads"),
    "H_max": T("kg·m²", "", "largest link-side inertia over the workspace and payloads"),
    "actual_a1": T("1/s", "", "drawn plant coefficient a1 (damping)"),
    "actual_a2": T("1/s²", "", "drawn plant coefficient a2 (φ term)"),
    "actual_a3": T("1/s²", "", "drawn plant coefficient a3 (gravity)"),
    "actual_m": T("1", "", "drawn actuator slope"),
    "actual_c": T("N·m", "", "drawn actuator intercept"),
    "saturated_fraction": T(
        "1", "", "share of applied commands clamped by the actuator's ctrlrange or u_max"
    ),
    # robot.posture, robot.track (per MJCF joint: q_error_final_<joint>, …)
    "q_error_final": T("rad", "", "link angle − reference at the end"),
    "q_error_final_max": T("rad", "", "largest |link angle − reference| at the end, over joints"),
    "settling_time_max": T("s", "", "latest settling time over the joints (None: one did not)"),
    "stall_bound": T("rad", "", "c/k: the torsion a stuck Coulomb element hides (predicted stall)"),
    # open-loop excitation (joint.sine, joint.excite)
    "u_range": T("N·m", "", "max − min of the motor command"),
    "u_rms": T("N·m", "", "RMS of the motor command"),
    "x_range": T("rad", "", "max − min of the torsion"),
    "x_rms": T("rad", "", "RMS of the torsion"),
    "tau_range": T("N·m", "", "max − min of the joint torque"),
    "tau_rms": T("N·m", "", "RMS of the joint torque"),
    "q_range": T("rad", "", "max − min of the link angle"),
    "q_rms": T("rad", "", "RMS of the link angle"),
    "u_band_f05_hz": T("Hz", "", "frequency below which 5 % of the command's power lies"),
    "u_band_f95_hz": T("Hz", "", "frequency below which 95 % of the command's power lies"),
}

#: Metrics where a larger value is better (the worst case is the smallest).
HIGHER_IS_BETTER = frozenset({"fraction_target_hit"})

_JOINT = re.compile(r"^(?P<base>.+?)_(?P<j>\d+)$")


def _lookup(table: dict[str, Term], name: str) -> tuple[Term | None, str]:
    if name in table:
        return table[name], ""
    m = _JOINT.match(name)
    if m:
        for key in (m["base"], m["base"] + "_"):
            if key in table:
                return table[key], m["j"]
    if name.startswith("actual_"):  # actual_m_t, actual_c_l: one entry per kind of line term
        kind = name.split("_")[1]
        if f"actual_{kind}" in table:
            return table[f"actual_{kind}"], ""
    return None, ""


def parameter(name: str, owner: str | None = None) -> Term | None:
    """The description of parameter ``name`` (of the parameter class named ``owner``)."""
    if owner is not None and (owner, name) in _BY_CLASS:
        return _BY_CLASS[owner, name]
    term, j = _lookup(_P, name)
    if term is None:
        return None
    return dataclasses.replace(term, meaning=f"{term.meaning}, joint {j}") if j else term


def metric(name: str) -> Term | None:
    """The description of metric ``name`` (joint suffixes and drawn values resolved)."""
    term, j = _lookup(METRICS, name)
    if term is None:
        return None
    return dataclasses.replace(term, meaning=f"{term.meaning}, joint {j}") if j else term


def parameter_rows(defaults) -> list[tuple[str, str, str, str, str]]:
    """``(name, default, unit, range, meaning)`` for every field of a parameter dataclass;
    the range of a ``Literal`` field is its choices. A field without an entry is printed as
    :data:`UNDESCRIBED` (the test suite checks that every scenario's fields have one)."""
    cls = type(defaults)
    hints = typing.get_type_hints(cls)
    rows = []
    for f in dataclasses.fields(defaults):
        term = parameter(f.name, cls.__name__) or UNDESCRIBED
        choices = typing.get_args(hints.get(f.name)) if typing.get_origin(
            hints.get(f.name)) is typing.Literal else ()  # fmt: skip
        rng = "|".join(map(str, choices)) if choices else term.range
        rows.append((f.name, repr(getattr(defaults, f.name)), term.unit, rng, term.meaning))
    return rows


def format_params(defaults, description: str = "") -> str:
    """The text of ``flexbed params``: one line ``name = default  unit  range  meaning`` per
    parameter (the ``name = default`` part as ``--set`` takes it), then the run options."""
    rows = parameter_rows(defaults)
    setting = [f"{name} = {default}" for name, default, *_ in rows]
    w0 = max(len(x) for x in setting)
    wu = max(4, *(len(r[2]) for r in rows))
    wr = min(30, max(5, *(len(r[3]) for r in rows)))
    lines = [description] if description else []
    lines.append(f"{'name = default':<{w0}}  {'unit':<{wu}}  {'range':<{wr}}  meaning")
    for text, (_, _, unit, rng, meaning) in zip(setting, rows, strict=True):
        if len(rng) > wr:  # long choice lists go after the meaning
            meaning, rng = f"{meaning} (one of {rng})", "see meaning"
        lines.append(f"{text:<{w0}}  {unit or '-':<{wu}}  {rng:<{wr}}  {meaning}")
    lines.append("")
    lines.append("run options (flexbed run NAME ...):")
    for name, term in RUN_OPTIONS.items():
        unit = f" [{term.unit}]" if term.unit else ""
        lines.append(f"  {name:<14} {term.range:<19} {term.meaning}{unit}")
    lines.append("override a parameter with --set name=value (repeatable)")
    return "\n".join(lines)
