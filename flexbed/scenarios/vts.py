"""VTS paper, Section V-C (Table I): PD regulation of one flexible joint with torsion feedback.

Four cases {no hysteresis (34), hysteresis (39)} × {no gravity, gravity}, H = Hmax, from
θ(0) = q(0) = −e(0) at rest to θ_r = 0, r(0) = 0. Gravity is the constant link load g
switched on at t = 0, compensated by u_ff = g when ``gravity_ff`` is on. The values (Hmin,
Hmax, e(0), g, the gains) are read from :data:`flexbed.vts_table.TABLE_I`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Literal

import numpy as np

from controllers import TorsionInverse, VTSController, VTSObserver
from hysteresis import require

from ..recording import Trajectory
from ..simulation import ClosedLoop
from ..vts_table import TABLE_I
from .base import Metrics, Scenario, Setup, Uncertainty
from .joint import JOINT_LOOPS, JointPlantParams, joint_metrics, make_plant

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
        observer=VTSObserver(params.J, params.L, T, params.B),
        inverse=inverse,
        source=params.torsion_feedback,
        u_ff=params.g if params.gravity_ff else 0.0,
    )


def vts_metrics(traj: Trajectory) -> Metrics:
    out = joint_metrics(traj, q_ref=0.0)
    out["x_hat_final"] = float(traj.channel("controller/internals", "x_hat")[-1])
    out["r_final"] = float(traj.channel("controller/internals", "r")[-1])
    return out


def vts_figures(traj: Trajectory, out_dir: Path) -> list[Path]:
    """Fig. 7 (positions), Fig. 8 (torsion phase portrait), τ–x loop, r against τ."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = traj.time
    s = "plant/sensors"
    q, theta = traj.channel(s, "link_angle"), traj.channel(s, "motor_angle")
    x, xd = traj.channel(s, "torsion"), traj.channel(s, "torsion_velocity")
    tau = traj.channel("plant/joint_torque", "torsion")
    r = traj.channel("controller/internals", "r")
    panels = {
        "positions": (t, [(theta, "motor θ"), (q, "link q")], "t [s]", "angle [rad]"),
        "torsion_phase": (x, [(xd, "ẋ")], "torsion x [rad]", "ẋ [rad/s]"),
        "torque_torsion": (x, [(tau, "τ")], "torsion x [rad]", "joint torque τ [N m]"),
        "observer": (t, [(tau, "true τ"), (r, "observer r")], "t [s]", "torque [N m]"),
    }
    paths = []
    for name, (xs, series, xl, yl) in panels.items():
        fig, ax = plt.subplots(figsize=(6, 3.6), dpi=100)
        for ys, label in series:
            ax.plot(xs, ys, label=label, lw=1)
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
        ax.grid(alpha=0.3)
        ax.legend()
        fig.tight_layout()
        path = out_dir / f"{name}.png"
        fig.savefig(path)
        plt.close(fig)
        paths.append(path)
    return paths


def build_vts(params: VTSParams, seed: int) -> Setup:
    plant = make_plant(params)
    loop = ClosedLoop(plant, make_controller(params), params.control_every)
    return Setup(loop, params.duration, vts_metrics, vts_figures, loops=JOINT_LOOPS)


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
