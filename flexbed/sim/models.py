"""Build compiled models from the MJCF files in ``mjcf/`` and validated parameters.

Parameters are applied to a :class:`mujoco.MjSpec` (never by editing XML text), then the spec
is compiled. Compile before installing any Python callback (see :mod:`flexbed.sim.callbacks`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import mujoco

from hysteresis import require
from mjcf import model_path

#: The largest MuJoCo time step a scenario accepts [s] (every builder checks it through
#: :func:`require_time_step`; the glossary states it).
MAX_DT = 0.01
#: The admissible time steps, as the glossary writes a range.
DT_RANGE = f"(0, {MAX_DT:g}]"


def require_time_step(dt: float) -> None:
    """Raise :class:`InvalidParameterError` unless ``0 < dt <= MAX_DT``."""
    require(
        math.isfinite(dt) and 0 < dt <= MAX_DT,
        f"need a time step 0 < dt <= {MAX_DT:g} s, got dt={dt}",
    )

__all__ = [
    "INTEGRATORS",
    "FlexibleJointParams",
    "Integrator",
    "build_flexible_joint",
    "build_one_link",
]

Integrator = Literal["euler", "implicit", "implicitfast", "rk4"]
INTEGRATORS: dict[str, mujoco.mjtIntegrator] = {
    "euler": mujoco.mjtIntegrator.mjINT_EULER,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "rk4": mujoco.mjtIntegrator.mjINT_RK4,
}


@dataclass(frozen=True)
class FlexibleJointParams:
    """Physical parameters of one flexible joint (VTS paper, eqs. 1–3).

    J: motor (rotor) inertia [kg m²]; H: link inertia about the joint axis [kg m²];
    B: motor viscous friction [N m s/rad]; g: constant link load [N m] (H q̈ = τ − g);
    dt: physics time step [s]; integrator: MuJoCo integrator.
    """

    J: float = 1.0
    H: float = 2.0
    B: float = 0.0
    g: float = 0.0
    dt: float = 1e-4
    integrator: Integrator = "rk4"

    def __post_init__(self) -> None:
        require(math.isfinite(self.J) and self.J > 0, f"need motor inertia J > 0, got J={self.J}")
        require(math.isfinite(self.H) and self.H > 0, f"need link inertia H > 0, got H={self.H}")
        require(
            math.isfinite(self.B) and self.B >= 0, f"need motor friction B >= 0, got B={self.B}"
        )
        require(math.isfinite(self.g), f"need a finite link load g, got g={self.g}")
        require_time_step(self.dt)
        require(
            self.integrator in INTEGRATORS,
            f"unknown integrator '{self.integrator}'; choose one of {', '.join(INTEGRATORS)}",
        )


def flexible_joint_spec(params: FlexibleJointParams) -> mujoco.MjSpec:
    """The ``mjcf/flexible_joint`` scene with ``params`` applied (not compiled)."""
    spec = mujoco.MjSpec.from_file(str(model_path("flexible_joint")))
    spec.body("motor").inertia = [params.J] * 3
    spec.body("link").inertia = [params.H] * 3
    spec.joint("motor").damping[0] = params.B
    spec.actuator("link_load").biasprm[0] = -params.g
    spec.option.timestep = params.dt
    spec.option.integrator = INTEGRATORS[params.integrator]
    return spec


def build_flexible_joint(params: FlexibleJointParams) -> mujoco.MjModel:
    """Compiled single flexible-joint model for ``params``."""
    return flexible_joint_spec(params).compile()


def build_one_link(
    a1: float, a3: float, g: float, lever: float, dt: float, integrator: Integrator
) -> mujoco.MjModel:
    """``mjcf/one_link`` with damping ``a1`` and a point-mass lever ``M g l = a3`` at
    ``l = lever`` below the axis, body inertia ``1 − M l²`` (total inertia exactly 1)."""
    mass = a3 / (g * lever)
    inertia = 1.0 - mass * lever**2
    require(
        inertia > 0,
        f"one_link: lever l={lever} m too long for a3={a3:.6g} (needs M l² = a3 l/g < 1)",
    )
    spec = mujoco.MjSpec.from_file(str(model_path("one_link")))
    body = spec.body("link")
    body.mass = mass
    body.ipos = [0.0, 0.0, -lever]
    body.inertia = [inertia] * 3
    spec.joint("hinge").damping[0] = a1
    spec.geom("rod").fromto = [0.0, 0.0, 0.0, 0.0, 0.0, -lever]
    spec.geom("bob").pos = [0.0, 0.0, -lever]
    spec.site("tip").pos = [0.0, 0.0, -lever]
    spec.option.gravity = [0.0, 0.0, -g]
    spec.option.timestep = dt
    spec.option.integrator = INTEGRATORS[integrator]
    return spec.compile()
