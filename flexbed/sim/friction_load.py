"""Motor friction and link load of the single flexible-joint plant (see docs/sensing.md).

**Motor friction** on the motor hinge: viscous ``B θ̇`` is MuJoCo's native joint damping (as
before; ``B_neg`` ≥ 0 sets another coefficient for θ̇ < 0). The dry part has two models,
``friction``:

* ``stick`` (default): exact stick–slip (:class:`flexbed.sim.motor_stick.StickingMotorPlant`):
  at rest the motor does not move while the drive lies within the break-away levels
  ``[−f_s⁻, f_s⁺]``; sliding, the level is ``f_c + (f_s − f_c) e^{−(θ̇/v_s)²}``.
* ``tanh``: ``[f_c + (f_s − f_c) e^{−(θ̇/v_s)²}] tanh(θ̇/v_ε)``, a generalized force added in the
  passive callback, evaluated at every integrator stage. Its slope at rest is f_s/v_ε, an
  explicit stiffness: the plant requires ``f_s dt / (J v_ε) ≤ 1`` (RK4's real-axis limit is
  2.79). Below break-away the motor creeps at ``v_ε atanh(u/f_s)``.

``fc_neg``, ``fs_neg`` (< 0: the same as ``fc``, ``fs``) are the levels for θ̇ < 0
(:class:`controllers.friction.StribeckFriction`). The observer's own friction model is chosen by
``observer_friction``: ``plant`` (the same levels, matched, in the tanh form), ``viscous``
(B θ̇ only) or ``none``.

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

__all__ = [
    "GRAVITY",
    "FrictionLoadParams",
    "apply_load",
    "dry_friction",
    "friction_forces",
    "motor_friction_plant",
]

ObserverFriction = Literal["plant", "viscous", "none"]
FrictionModel = Literal["stick", "tanh"]
Load = Literal["constant", "pendulum"]
GRAVITY = 9.81
#: The friction model's defaults are the plant's (one place: controllers.friction).
_NONE = StribeckFriction()


@dataclass(frozen=True, kw_only=True)
class FrictionLoadParams:
    """fc, fs [N m], vs, v_eps [rad/s]: the motor's dry friction (fc = fs = 0: none);
    fc_neg, fs_neg [N m], B_neg [N m s/rad]: the levels for θ̇ < 0 (< 0: as for θ̇ > 0);
    friction: stick (exact, default) | tanh; observer_friction: the observer's model;
    load: constant | pendulum (``g`` is its size)."""

    fc: float = _NONE.fc
    fs: float = _NONE.fs
    vs: float = _NONE.vs
    v_eps: float = _NONE.v_eps
    fc_neg: float = -1.0
    fs_neg: float = -1.0
    B_neg: float = -1.0
    friction: FrictionModel = "stick"
    observer_friction: ObserverFriction = "plant"
    load: Load = "constant"

    def validate_friction_load(self, J: float, dt: float) -> None:
        require(self.friction in ("stick", "tanh"), f"unknown friction {self.friction!r}")
        f = dry_friction(self)
        ratio = f.static_level * dt / (J * self.v_eps)
        require(
            self.friction == "stick" or ratio <= 1.0,
            f"friction too stiff for dt: fs·dt/(J·v_eps) = {ratio:.3g} > 1; raise v_eps to "
            f">= {f.static_level * dt / J:.3g} or lower dt (or use friction=stick)",
        )
        require(self.load in ("constant", "pendulum"), f"unknown load {self.load!r}")

    def plant_keys(self) -> tuple[str, ...]:
        """Non-ideal plant keys that only backend=python models: the ``tanh`` model's dry
        friction and an asymmetric viscous ``B_neg`` without dry friction (Python generalized
        forces). The exact stick (dry friction with ``friction=stick``, ``B_neg`` included)
        runs on every backend."""
        f = dry_friction(self)
        if self.friction == "stick" and f.has_dry_friction:
            return ()
        keys = ("fc/fs (friction=tanh)",) if f.has_dry_friction else ()
        return keys + (("B_neg",) if f.B_neg >= 0.0 else ())


def dry_friction(params: FrictionLoadParams, B: float = 0.0) -> StribeckFriction:
    """The friction levels of ``params`` with viscous ``B`` (``B_neg`` for θ̇ < 0 if set)."""
    return StribeckFriction(
        params.fc, params.fs, params.vs, B, params.v_eps, params.fc_neg, params.fs_neg,
        params.B_neg,
    )


def friction_forces(params: FrictionLoadParams) -> list:
    """The ``tanh`` model's dry (and asymmetric viscous) part as a generalized force on the
    motor hinge (empty when there is none); the symmetric B θ̇ stays native damping."""
    from flexbed.sim.plant import GeneralizedForce

    B = getattr(params, "B", 0.0)
    f = dry_friction(params, B)
    if not f.has_dry_friction and f.B_neg < 0.0:
        return []
    extra = f.levels(-1.0)[2] - B  # viscous beyond the native B for θ̇ < 0

    def torque(q: float, qd: float) -> float:
        return f.dry_level(qd) * math.tanh(qd / f.v_eps) + (extra * qd if qd < 0.0 else 0.0)

    return [GeneralizedForce("motor", -1.0, torque)]


def motor_friction_plant(params: FrictionLoadParams, model: mujoco.MjModel, joints: list):
    """The flexible-joint plant of ``model`` with the motor friction of ``params``."""
    from flexbed.sim.motor_stick import StickingMotorPlant
    from flexbed.sim.plant import Plant

    f = dry_friction(params, getattr(params, "B", 0.0))
    if params.friction == "stick" and f.has_dry_friction:
        return StickingMotorPlant(model, joints, f)
    return Plant(model, joints, (), friction_forces(params))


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
