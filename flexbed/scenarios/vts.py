"""VTS paper, Section V-C (Table I): PD regulation of one flexible joint with torsion feedback.

Four cases {no hysteresis (34), hysteresis (39)} × {no gravity, gravity}, H = Hmax, from
θ(0) = q(0) = −e(0) at rest to θ_r = 0, r(0) = 0. Gravity is the constant link load g
switched on at t = 0, compensated by u_ff = g when ``gravity_ff`` is on. The values (Hmin,
Hmax, e(0), g, the gains) are read from :data:`flexbed.vts_table.TABLE_I`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Literal

import numpy as np

from controllers import TorsionInverse, VTSController, VTSObserver
from controllers.friction import FrictionObserver, StribeckFriction
from flexbed.scenarios.base import Metrics, Scenario, Setup, Uncertainty
from flexbed.scenarios.joint import (
    JOINT_LOOPS,
    JointPlantParams,
    joint_loop,
    joint_metrics,
    link_target,
    make_plant,
)
from flexbed.scenarios.metrics import command_limits, recorded
from flexbed.sim.friction_load import dry_friction
from flexbed.traces.channels import COMMAND_GROUP
from flexbed.traces.figures import vts_figures
from flexbed.traces.recording import Trajectory
from flexbed.vts_table import TABLE_I
from hysteresis import require

__all__ = ["SCENARIOS", "VTSParams"]


@dataclass(frozen=True)
class VTSParams(JointPlantParams):
    """Table I plus the controller and observer options.

    torsion_feedback: source of x̃ in eq. (12); gravity_ff: u_ff = g; inverse: how x̃ = h⁻¹(r)
    is computed; L: observer gain; control_every: control period in physics steps.
    """

    theta0: float = -TABLE_I.e0  # θ_r = 0
    duration: float = 5.0
    kp: float = TABLE_I.Kp
    kd: float = TABLE_I.Kd
    L: float = TABLE_I.L
    torsion_feedback: Literal["none", "vts", "encoder"] = "vts"
    gravity_ff: bool = True
    inverse: Literal["memoryless", "hysteretic"] = "memoryless"
    control_every: int = 1

    def __post_init__(self) -> None:
        super().__post_init__()
        require(self.L > 0, f"need observer gain L > 0, got L={self.L}")
        require(self.control_every >= 1, f"need control_every >= 1, got {self.control_every}")


def observer_for(params: VTSParams, T: float) -> VTSObserver:
    """The observer with the friction model ``observer_friction`` (docs/sensing.md)."""
    kind = params.observer_friction
    if kind == "plant":
        model = dry_friction(params, params.B)
    else:
        model = StribeckFriction(B=params.B if kind == "viscous" else 0.0)
    if not model.has_dry_friction:
        return VTSObserver(params.J, params.L, T, model.B)  # f = B θ̇: the plain observer
    return FrictionObserver(params.J, params.L, T, model.B, model)


def make_controller(params: VTSParams) -> VTSController:
    T = params.dt * params.control_every
    hyst = params.law == "hysteretic"
    inverse = TorsionInverse(
        params.k,
        params.p if params.law != "linear" else 0.0,
        params.c if hyst else 0.0,
        params.k_stick,
        params.inverse if hyst else "memoryless",
    )
    return VTSController(
        kp=params.kp,
        kd=params.kd,
        observer=observer_for(params, T),
        inverse=inverse,
        source=params.torsion_feedback,
        u_ff=params.g if params.gravity_ff else 0.0,
    )


#: The VTS regulation's link target [rad] (the paper's q_d = 0).
Q_REF = 0.0


def vts_metrics(traj: Trajectory, limits: dict[str, tuple[float, float]] | None = None) -> Metrics:
    """:func:`joint_metrics` to q = 0, the observer's final x̃ [rad] and r [N·m] (None for a
    controller without those internals) and :func:`last_second_metrics`."""
    out = joint_metrics(traj, q_ref=Q_REF, limits=limits)
    with recorded(out, "x_hat_final", "r_final"):
        out["x_hat_final"] = float(traj.channel("controller/internals", "x_hat")[-1])
        out["r_final"] = float(traj.channel("controller/internals", "r")[-1])
    out.update(last_second_metrics(traj))
    return out


def last_second_metrics(traj: Trajectory) -> Metrics:
    """Over the last second: link error max |q| and RMS of q, and the chattering of the
    command, RMS of u − mean(u) (docs/studies/vts-observer-gain.md)."""
    last = traj.time >= traj.time[-1] - 1.0 - 1e-12
    q = traj.channel("plant/sensors", "link_angle")[last]
    out: Metrics = {
        "q_abs_max_last_1s": float(np.max(np.abs(q))),
        "q_rms_last_1s": float(np.sqrt(np.mean(q**2))),
    }
    with recorded(out, "u_chatter_rms_last_1s"):
        u = traj.channel(COMMAND_GROUP, "motor")[last]
        out["u_chatter_rms_last_1s"] = float(np.sqrt(np.mean((u - u.mean()) ** 2)))
    return out


def controller_model(params: VTSParams) -> VTSParams:
    """The parameters the controller assumes: with ``actuator=FILE`` the rotor's reflected
    inertia and viscous friction as J, B (the file's chain is the plant)."""
    if not params.actuator:
        return params
    from flexbed.sim.actuator import load_actuator

    spec = load_actuator(params.actuator)
    B = spec.reflected_friction().B
    return replace(params, J=spec.reflected_inertia, B=B, actuator="")


def build_vts(params: VTSParams, seed: int) -> Setup:
    plant = make_plant(params)
    loop = joint_loop(params, plant, make_controller(controller_model(params)), seed)
    case = (
        f"{params.law} joint, g = {params.g:g}, torsion feedback {params.torsion_feedback}"
        f", {params.inverse} inverse, H = {params.H:g}"
    )
    limits = command_limits(plant.model, params)
    return Setup(
        loop,
        params.duration,
        lambda tr: vts_metrics(tr, limits),
        lambda tr, out: vts_figures(tr, out, case),
        loops=JOINT_LOOPS,
        targets=link_target(Q_REF),
    )


_BASE = VTSParams()
_G = TABLE_I.g
_CASES = {
    "vts.nohyst_nograv": ("cubic", 0.0, "no hysteresis (34), no gravity"),
    "vts.hyst_nograv": ("hysteretic", 0.0, "hysteresis (39), no gravity"),
    "vts.nohyst_grav": ("cubic", _G, f"no hysteresis (34), gravity g = {_G:g}"),
    "vts.hyst_grav": ("hysteretic", _G, f"hysteresis (39), gravity g = {_G:g}"),
}

H_MIN, H_MAX = TABLE_I.H_min, TABLE_I.H_max


def _sample_inertia(seed: int) -> dict[str, str]:
    """Link inertia uniform in [Hmin, Hmax] (the paper's bound on H(q))."""
    return {"H": repr(float(np.random.default_rng(seed).uniform(H_MIN, H_MAX)))}


INERTIA_UNCERTAINTY = Uncertainty(
    _sample_inertia,
    {"Hmin": {"H": repr(H_MIN)}, "Hmax": {"H": repr(H_MAX)}},
    f"link inertia H uniform in [{H_MIN:g}, {H_MAX:g}] (Table I's Hmin, Hmax)",
)

SCENARIOS = tuple(
    Scenario(
        name,
        f"VTS paper Table I: {text}; PD + torsion feedback (none|vts|encoder)",
        replace(_BASE, law=law, g=g),
        build_vts,
        ("paper", "vts"),
        INERTIA_UNCERTAINTY,
    )
    for name, (law, g, text) in _CASES.items()
)
