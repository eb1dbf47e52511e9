"""Motor friction and link load of the single flexible-joint plant (see docs/sensing.md).

**Motor friction** on the motor hinge: viscous ``B θ̇`` is MuJoCo's native joint damping (as
before); the dry part ``[f_c + (f_s − f_c) e^{−(θ̇/v_s)²}] tanh(θ̇/v_ε)``
(:class:`controllers.friction.StribeckFriction` with B = 0) is a generalized force added in the
passive callback, evaluated at every integrator stage. Its slope at rest is f_s/v_ε, an
explicit stiffness: the plant requires ``f_s dt / (J v_ε) ≤ 1`` (RK4's real-axis limit is 2.79).
The observer's own friction model is chosen by ``observer_friction``: ``plant`` (the same
f, matched), ``viscous`` (B θ̇ only) or ``none``.

**Link load** ``load``: ``constant`` is the paper's ``H q̈ = τ − g``; ``pendulum`` is
``H q̈ = τ − g cos q`` (a mass m at lever l with m·G·l = g; q = 0 is the arm horizontal, where
it equals the constant load), realised natively: the link's centre of mass sits at l from the
axis under MuJoCo gravity G = 9.81, its inertia about the axis still H.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import mujoco

from controllers.friction import StribeckFriction
from hysteresis import require

__all__ = ["GRAVITY", "FrictionLoadParams", "apply_load", "dry_friction", "friction_forces"]

ObserverFriction = Literal["plant", "viscous", "none"]
Load = Literal["constant", "pendulum"]
GRAVITY = 9.81
#: The friction model's defaults are the plant's (one place: controllers.friction).
_NONE = StribeckFriction()


@dataclass(frozen=True, kw_only=True)
class FrictionLoadParams:
    """fc, fs [N m], vs, v_eps [rad/s]: the motor's dry friction (fc = fs = 0: none);
    observer_friction: the observer's model; load: constant | pendulum (``g`` is its size)."""

    fc: float = _NONE.fc
    fs: float = _NONE.fs
    vs: float = _NONE.vs
    v_eps: float = _NONE.v_eps
    observer_friction: ObserverFriction = "plant"
    load: Load = "constant"

    def validate_friction_load(self, J: float, dt: float) -> None:
        f = dry_friction(self)
        ratio = f.static_level * dt / (J * self.v_eps)
        require(
            ratio <= 1.0,
            f"friction too stiff for dt: fs·dt/(J·v_eps) = {ratio:.3g} > 1; raise v_eps to "
            f">= {f.static_level * dt / J:.3g} or lower dt",
        )
        require(self.load in ("constant", "pendulum"), f"unknown load {self.load!r}")

    def plant_keys(self) -> tuple[str, ...]:
        """Non-ideal plant keys that only backend=python models."""
        return ("fc/fs",) if dry_friction(self).has_dry_friction else ()


def dry_friction(params: FrictionLoadParams, B: float = 0.0) -> StribeckFriction:
    return StribeckFriction(params.fc, params.fs, params.vs, B, params.v_eps)


def friction_forces(params: FrictionLoadParams) -> list:
    """The motor hinge's dry friction as a generalized force (empty when there is none)."""
    from flexbed.sim.plant import GeneralizedForce

    f = dry_friction(params)
    if not f.has_dry_friction:
        return []
    return [GeneralizedForce("motor", -1.0, lambda q, qd, torque=f.torque: torque(qd))]


def apply_load(spec: mujoco.MjSpec, load: Load, g: float, H: float) -> None:
    """Realise ``load`` of size ``g`` on the flexible-joint ``spec`` (before compiling)."""
    if load == "constant" or g == 0.0:
        return
    spec.actuator("link_load").biasprm[0] = 0.0
    lever = 0.25 * GRAVITY * H / abs(g)  # m l² = H/4: the inertia about the centre stays > 0
    mass = abs(g) / (GRAVITY * lever)
    link = spec.body("link")
    link.mass = mass
    # q = 0 horizontal; the moment −g cos q needs the centre of mass on −x for g > 0.
    link.ipos = [-math.copysign(lever, g), 0.0, 0.0]
    link.inertia = [H - mass * lever**2] * 3
    spec.option.gravity = [0.0, 0.0, -GRAVITY]
