"""Per-joint actuators of a flexible robot from a TOML file (stdlib ``tomllib``).

```toml
[default]                 # applies to every selected joint (all keys optional)
law = "hysteretic"        # linear | cubic | hysteretic | dahl
k = 2.0e4                 # N m/rad;   p [N m/rad³], c [N m], k_stick [N m/rad], D [N m s/rad]
rotor_inertia = 5e-5      # J_m [kg m²]; with gear_ratio N the motor side gets J = N² J_m
gear_ratio = 100
motor_friction = 0.5      # B [N m s/rad] on the motor side (replaces the joint's damping)
torque_limit = 150        # N m on the motor side: ctrlrange = ±limit/(gear·gain), ±limit
                          # in N m for a joint its electrics drive (0 = none)

[default.sensing]         # the sensing/actuation layer (flexbed.sim.sensing.SensingParams)
counts_motor = 4096

[joint.elbow]             # one joint, by its MJCF name; overrides [default] key by key
identified = "runs/identify/identified.json"   # a law fitted by `flexbed identify`

[joint.shoulder]
actuator = "actuators/tree_orange_80.toml"     # an actuator file (docs/actuators.md)
electrics = true          # simulate its electrics (the default with actuator =)
```

``actuator = FILE`` (a path, or a shipped name such as ``tree_orange_80``) gives the joint an
actuator file's mechanics as the keys above (:func:`actuator_keys`): ``rotor_inertia`` and
``gear_ratio`` from ``[motor] inertia`` and ``[gear] ratio``, ``motor_friction`` = the reflected
viscous friction N² b_m, ``torque_limit`` = the peak torque N k_t i_peak (if the file gives a
peak current), and the law of the gearbox and bar lumped into the one torsion hinge
(:func:`flexbed.sim.actuator.lumped_keys`). Keys written in the same table override the
file's. The joint's motor is then driven by the file's **electrics**
(:class:`flexbed.sim.actuator.ElectricDrive`, torque mode: the actuator's ``ctrl`` becomes the
output torque wanted [N m], i* = ctrl/(N k_t), the current loop, the bus voltage and the back
EMF between it and the torque delivered); ``electrics = false`` keeps the ideal torque motor of
the model with the mechanics alone. The motor's dry friction (the exact stick) is not
simulated on a robot joint: it needs the single-joint topology (docs/actuators.md).

A key not given falls back to ``[default]``, then to the scenario's rule scaled to the robot
(:mod:`flexbed.scenarios.robot`). Relative paths are relative to the file (an actuator file
not found there is looked up as ``--set actuator=`` does). Unknown keys, joints that are not
selected and values of the wrong type are refused with one line.
"""

from __future__ import annotations

import json
import math
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

from flexbed.errors import FlexbedError
from flexbed.sim.sensing import SensingParams
from hysteresis import Dahl, JointTorqueLaw, Parallel, Polynomial, require

__all__ = [
    "LAWS",
    "ActuatorFileError",
    "JointActuator",
    "actuator_keys",
    "load_actuators",
    "make_law",
]

#: The torsion–torque laws a joint can carry (``law =``).
LAWS = ("linear", "cubic", "hysteretic", "dahl")
_LAW_KEYS = ("k", "p", "c", "k_stick", "D")
_KEYS = (
    "law", *_LAW_KEYS, "identified", "rotor_inertia", "gear_ratio", "motor_friction",
    "torque_limit",
)  # fmt: skip
_SENSING_KEYS = {f.name: f.type for f in fields(SensingParams)}
#: Keys a driven joint takes from its actuator file alone: its electrics use the same values.
_DRIVE_MOTOR = ("gear_ratio", "rotor_inertia")


class ActuatorFileError(FlexbedError, ValueError):
    """A bad actuators file (exit 2, one line)."""


@dataclass(frozen=True)
class JointActuator:
    """What the file says about one joint; ``None`` means "use the default rule"."""

    law: str | None = None
    k: float | None = None
    p: float | None = None
    c: float | None = None
    k_stick: float | None = None
    D: float | None = None
    rotor_inertia: float | None = None
    gear_ratio: float | None = None
    motor_friction: float | None = None
    torque_limit: float | None = None
    sensing: dict[str, Any] = field(default_factory=dict)
    #: the actuator file whose electrics drive the joint's motor (None: an ideal torque motor)
    drive: str | None = None

    @property
    def reflected_inertia(self) -> float | None:
        """``N² J_m`` if both are given."""
        if self.rotor_inertia is None or self.gear_ratio is None:
            return None
        return self.gear_ratio**2 * self.rotor_inertia


def make_law(law: str, k: float, p: float, c: float, k_stick: float, D: float) -> JointTorqueLaw:
    """``k x + p x³`` (+ a stop or Dahl element of limit c and stiffness k_stick) + ``D ẋ``:
    the joint law of every per-joint table (robot, arm: :func:`flexbed.scenarios.arm
    .make_law` calls this)."""
    require(law in LAWS, f"unknown law {law!r}; choose one of {', '.join(LAWS)}")
    if law == "linear":
        return JointTorqueLaw.linear(k, D)
    if law == "cubic":
        return JointTorqueLaw.cubic(k, p, D)
    if law == "dahl":
        return JointTorqueLaw(Parallel((Polynomial(k, p), Dahl(k_stick, c))), D)
    return JointTorqueLaw.hysteretic(k, p, c, D, k_stick)


def _number(where: str, key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ActuatorFileError(f"{where}: {key} = {value!r} is not a finite number")
    return float(value)


def _identified(where: str, path: Path) -> dict[str, Any]:
    """The law of an ``identified.json`` (``flexbed identify``) as actuator keys."""
    from flexbed.analysis.identify.report import FORMAT

    try:
        doc = json.loads(path.read_text())
        if doc.get("format") != FORMAT:
            raise ValueError(doc.get("format"))
        overrides = doc["scenario"]["overrides"]
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        raise ActuatorFileError(
            f"{where}: identified = '{path}' is not an identified.json with a joint law "
            "(written by flexbed identify)"
        ) from None
    extra = sorted(set(overrides) - {"law", *_LAW_KEYS})
    if overrides.get("law") not in LAWS or extra:
        what = overrides.get("law") or overrides.get("hysteresis") or doc.get("law")
        raise ActuatorFileError(
            f"{where}: identified = '{path}' holds a {what!r} law"
            + (f" (keys {', '.join(extra)})" if extra else "")
            + f", not a joint torsion law ({' | '.join(LAWS)}); identify one of those"
        )
    out: dict[str, Any] = {"law": str(overrides["law"])}
    for key in _LAW_KEYS:
        if key in overrides:
            out[key] = float(overrides[key])
    return out


def actuator_keys(where: str, name: str, base: Path) -> dict[str, Any]:
    """The keys an actuator file gives a joint (module doc); ``name`` relative to ``base``
    if it is a file there, else a shipped name or a path."""
    from flexbed.errors import InvalidParameterError
    from flexbed.sim.actuator import load_actuator, lumped_keys

    path = Path(name)
    local = path if path.is_absolute() else base / path
    try:
        spec = load_actuator(local if local.is_file() else name)
        keys = lumped_keys(spec)
    except InvalidParameterError as exc:
        raise ActuatorFileError(f"{where}: actuator = {name!r}: {exc}") from None
    keys |= {
        "rotor_inertia": spec.motor.inertia, "gear_ratio": spec.gear.ratio,
        "motor_friction": spec.reflected_friction().B,
        "drive": str(local) if local.is_file() else name,
    }  # fmt: skip
    if spec.peak_torque > 0:
        keys["torque_limit"] = spec.peak_torque
    return keys


def _table(where: str, table: Any, base: Path) -> dict[str, Any]:
    if not isinstance(table, dict):
        raise ActuatorFileError(f"{where} must be a table")
    out: dict[str, Any] = {}
    if "actuator" in table:  # the file's keys first: the table's own keys override them
        name = table["actuator"]
        if not isinstance(name, str):
            raise ActuatorFileError(f"{where}: actuator = {name!r} is not a file name")
        out.update(actuator_keys(where, name, base))
        out["_drive_motor"] = {k: out[k] for k in _DRIVE_MOTOR}  # what its electrics assume
    for key, value in table.items():
        if key == "actuator":
            continue
        if key == "sensing":
            if not isinstance(value, dict):
                raise ActuatorFileError(f"{where}.sensing must be a table")
            for sk in value:
                if sk not in _SENSING_KEYS:
                    raise ActuatorFileError(
                        f"{where}.sensing: unknown key '{sk}'; keys: {', '.join(_SENSING_KEYS)}"
                    )
            out["sensing"] = dict(value)
        elif key == "identified":
            path = Path(str(value))
            out.update(_identified(where, path if path.is_absolute() else base / path))
        elif key == "electrics":
            if not isinstance(value, bool):
                raise ActuatorFileError(f"{where}: electrics = {value!r}; give true or false")
            out["electrics"] = value
        elif key == "law":
            if value not in LAWS:
                raise ActuatorFileError(
                    f"{where}: law = {value!r}; choose one of {', '.join(LAWS)}"
                )
            out["law"] = value
        elif key in _KEYS:
            out[key] = _number(where, key, value)
        else:
            raise ActuatorFileError(
                f"{where}: unknown key '{key}'; keys: "
                f"{', '.join((*_KEYS, 'actuator', 'electrics', 'sensing'))}"
            )
    return out


def _check_motor(where: str, keys: dict[str, Any]) -> None:
    """The motor side's inertia J = N² J_m needs both rotor_inertia > 0 and gear_ratio ≠ 0."""
    given = [k for k in ("rotor_inertia", "gear_ratio") if k in keys]
    if len(given) == 1:
        other = "gear_ratio" if given[0] == "rotor_inertia" else "rotor_inertia"
        raise ActuatorFileError(
            f"{where}: {given[0]} without {other} (after [default]); the motor inertia is "
            "gear_ratio² × rotor_inertia: give both, or neither for the rule"
        )
    if given and not (keys["rotor_inertia"] > 0 and keys["gear_ratio"] != 0):
        raise ActuatorFileError(
            f"{where}: need rotor_inertia > 0 and gear_ratio != 0, got "
            f"{keys['rotor_inertia']} and {keys['gear_ratio']}"
        )


def load_actuators(path: str | Path, joints: Sequence[str]) -> dict[str, JointActuator]:
    """Per selected joint name, its :class:`JointActuator` from the file at ``path``."""
    path = Path(path)
    try:
        doc = tomllib.loads(path.read_text())
    except OSError as exc:
        raise ActuatorFileError(f"actuators={path}: {exc.strerror or exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ActuatorFileError(f"actuators={path}: not TOML ({exc})") from None
    for key in doc:
        if key not in ("default", "joint"):
            raise ActuatorFileError(
                f"actuators={path}: unknown table [{key}]; use [default] and [joint.NAME]"
            )
    base = path.parent
    default = _table(f"{path} [default]", doc.get("default", {}), base)
    per_joint = doc.get("joint", {})
    if not isinstance(per_joint, dict):
        raise ActuatorFileError(f"actuators={path}: [joint] must hold [joint.NAME] tables")
    unknown = sorted(set(per_joint) - set(joints))
    if unknown:
        raise ActuatorFileError(
            f"actuators={path}: [joint.{unknown[0]}] is not a selected joint; selected: "
            + ", ".join(joints)
        )
    out = {}
    for name in joints:
        own = _table(f"{path} [joint.{name}]", per_joint.get(name, {}), base)
        merged = {**default, **own}
        merged["sensing"] = {**default.get("sensing", {}), **own.get("sensing", {})}
        file_motor = merged.pop("_drive_motor", {})
        if not merged.pop("electrics", True):
            merged.pop("drive", None)
        elif "drive" in merged:
            for key, value in file_motor.items():
                if merged.get(key) != value:
                    raise ActuatorFileError(
                        f"{path} [joint.{name}]: {key} = {merged.get(key)} differs from the "
                        f"actuator file's {value}, whose electrics drive this joint with the "
                        "file's motor; drop the key, or set electrics = false for the "
                        "mechanics alone"
                    )
        elif "electrics" in own and "drive" not in merged:
            raise ActuatorFileError(
                f"{path} [joint.{name}]: electrics = true needs an actuator file "
                "(actuator = FILE) whose electrics drive the motor"
            )
        _check_motor(f"{path} [joint.{name}]", merged)
        out[name] = JointActuator(**merged)
    return out


def sensing_of(actuators: Mapping[str, JointActuator]) -> dict[str, dict[str, Any]]:
    """Per joint, the sensing keys its tables set (``[default.sensing]`` merged with its own)."""
    return {name: dict(a.sensing) for name, a in actuators.items()}
