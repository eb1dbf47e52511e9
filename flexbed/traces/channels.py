"""What every recorded channel is: its readable name, its physical quantity and unit.

The single source of the names a user reads in the trace viewer and in figure legends. A
channel is identified by its record group and name (``plant/sensors``, ``link_angle``); the
description is looked up by group and name, then by name alone (so a channel recorded again
under a new group, e.g. a sensing layer's ``measured/link_angle``, keeps its meaning and is
marked with its group), with ``_j`` joint suffixes (``link_angle_2`` → ``link angle q2``) and
``[i]`` vector components handled once here.

:func:`plan` turns a run's channel groups into the trace layout: which display entity each
channel goes to (one per group and quantity, split per joint when a view would hold more than
:data:`MAX_SERIES` series) and one plot per quantity with its unit in the title. Channels with
no description land in one plot per group, under their own names.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass

from hysteresis.kernels import EXTENDED_MEMORY

__all__ = [
    "COMMAND_GROUP",
    "MAX_SERIES",
    "QUANTITIES",
    "Channel",
    "FigureView",
    "Layout",
    "Plot",
    "Quantity",
    "axis_label",
    "describe",
    "paper_views",
    "plan",
]

#: The record group of the controller's commands (one name for every writer and reader).
COMMAND_GROUP = "controller/command"
#: At most this many series in one plot (legends stay readable).
MAX_SERIES = 6


@dataclass(frozen=True)
class Quantity:
    """A physical quantity: plots are made per quantity, titled ``title [unit]``."""

    title: str
    unit: str
    tab: str = "signals"  # "signals" (overview) or "state" (MuJoCo's raw state)
    #: channels of this quantity may have different units: one plot per unit (channels of
    #: unknown unit get a plot each), never two scales on one axis
    by_unit: bool = False

    @property
    def heading(self) -> str:
        return f"{self.title} [{self.unit}]"


QUANTITIES: dict[str, Quantity] = {
    "angles": Quantity("angles", "rad"),
    "torsion": Quantity("torsion", "rad"),
    "velocities": Quantity("velocities", "rad/s"),
    "torques": Quantity("torques", "N·m"),
    "position": Quantity("end-effector position", "m"),
    "actuator": Quantity("actuator: command v, output u", "N·m"),
    # a robot's MJCF actuators: ctrl acts before the gear (torque at the output = gear·gain·ctrl)
    "ctrl": Quantity("motor command ctrl = u_c / (gear·gain)", "ctrl"),
    "surface": Quantity("sliding surface", "rad/s"),
    "gains": Quantity("switching σ and gain Θ", "1"),
    "bounds": Quantity("drift w, bound ρ̄, margin f", "N·m"),
    "candidates": Quantity("candidate commands", "N·m"),
    "segments": Quantity("characteristic segment", "code"),
    "qpos": Quantity("MuJoCo qpos", "rad", "state"),
    "qvel": Quantity("MuJoCo qvel", "rad/s", "state"),
    "memory": Quantity("hysteresis memory", "law state", "state", by_unit=True),
}

# name -> (label template, quantity); ``{j}`` is the joint index ("" for a single joint).
_BY_NAME: dict[str, tuple[str, str]] = {
    "motor_angle": ("motor angle θ{j}", "angles"),
    "motor_velocity": ("motor velocity dθ{j}/dt", "velocities"),
    "motor_torque": ("delivered motor torque u{j}", "torques"),
    "link_angle": ("link angle q{j}", "angles"),
    "link_velocity": ("link velocity dq{j}/dt", "velocities"),
    "torsion": ("torsion x{j} = θ{j} − q{j}", "torsion"),
    "torsion_velocity": ("torsion velocity ẋ{j}", "velocities"),
    "end_effector": ("end effector {c}", "position"),
    # one-link SMC plant (x1, x2) and its hysteretic actuator
    "angle": ("link angle x1", "angles"),
    "velocity": ("link velocity x2", "velocities"),
    "u": ("delivered u = f(v)", "actuator"),
    # controller internals
    "r": ("observer torque r{j}", "torques"),
    "x_hat": ("torsion estimate x̃{j} = h⁻¹(r{j})", "torsion"),
    "e": ("motor error e{j} = θ_r − θ{j}", "angles"),
    "s": ("surface s = x2 + λ x1", "surface"),
    "w": ("drift w", "bounds"),
    "rho": ("bound ρ̄ = ρ + η", "bounds"),
    "f": ("margin f of the aimed line", "bounds"),
    "sigma": ("switching σ = sat(s/ε)", "gains"),
    "theta": ("gain Θ of the aimed line", "gains"),
    "v": ("selected command v (internals)", "candidates"),
    "v_rise": ("rising-side v (s < 0)", "candidates"),
    "v_fall": ("falling-side v (s > 0)", "candidates"),
    "v_e": ("equivalent control v_e", "candidates"),
    "seg_rise": ("rising-side segment", "segments"),
    "seg_fall": ("falling-side segment", "segments"),
    "aim": ("aimed segment", "segments"),
}

# (group, name) -> (label template, quantity), where a name means something else in that group.
_BY_GROUP: dict[tuple[str, str], tuple[str, str]] = {
    ("plant/joint_torque", "torsion"): ("joint torque τ{j}", "torques"),
    (COMMAND_GROUP, "motor"): ("motor command u_c{j}", "torques"),
    (COMMAND_GROUP, "actuator"): ("command v", "actuator"),
    # the sensing/actuation layer's output: the command after delay, saturation, rate, lag
    ("actuation/applied", "motor"): ("applied motor torque u_a{j}", "torques"),
    ("actuation/applied", "actuator"): ("applied command v_a", "actuator"),
    # a torsion the controller computes from its encoders (e.g. the excitation's θ_m − q_m)
    ("controller/internals", "torsion"): ("encoder torsion x_m{j} = θ_m{j} − q_m{j}", "torsion"),
    ("controller/internals", "torsion_velocity"): (
        "encoder torsion velocity dx_m{j}/dt",
        "velocities",
    ),
}

# groups whose channels are named after MuJoCo objects: (label prefix, quantity)
_RAW_GROUPS: dict[str, tuple[str, str]] = {
    "plant/qpos": ("qpos", "qpos"),
    "plant/qvel": ("qvel", "qvel"),
    "hysteresis/memory": ("memory", "memory"),
    "hysteresis/segment": ("segment of", "segments"),
}

#: The SMC plant's actuator memory channels: its operating point (v, u) of the extended
#: hysteresis, ``actuator.v`` and ``actuator.u`` (channels are ``owner.name``), by name.
ACTUATOR_OPERATING_POINT = ("actuator.v", "actuator.u")
if set(EXTENDED_MEMORY) != {"v", "u"}:
    raise RuntimeError(f"the extended hysteresis' memory is {EXTENDED_MEMORY}, not (v, u)")

# memory channels with a physical meaning: (group, name) -> (label, unit)
_MEMORY: dict[tuple[str, str], tuple[str, str]] = {
    ("hysteresis/memory", ACTUATOR_OPERATING_POINT[0]): ("actuator operating point v", "N·m"),
    ("hysteresis/memory", ACTUATOR_OPERATING_POINT[1]): ("actuator operating point u", "N·m"),
}

#: Groups whose descriptions are the plain ones; channels of any other group get ``(group)``.
KNOWN_GROUPS = (
    "plant/sensors",
    "plant/joint_torque",
    COMMAND_GROUP,
    "controller/internals",
    "actuation/applied",
    *_RAW_GROUPS,
)

_JOINT = re.compile(r"^(?P<base>.+?)_(?P<j>\d+)$")
_COMPONENT = re.compile(r"^(?P<base>.+)\[(?P<i>\d+)\]$")


@dataclass(frozen=True)
class Channel:
    """One recorded channel: where it is recorded and what it is."""

    group: str
    name: str
    label: str
    quantity: str  # a key of QUANTITIES, or the group itself when undescribed
    joint: int | None = None
    own_unit: str | None = None  # when it differs from the quantity's

    @property
    def unit(self) -> str | None:
        q = QUANTITIES.get(self.quantity)
        return self.own_unit or (q.unit if q is not None else None)


#: Per-joint channels of a robot whose joints have MJCF names (``motor_angle_<joint>``).
_PER_JOINT = (
    "motor_angle", "motor_velocity", "motor_torque", "link_angle", "link_velocity",
    "torsion_velocity", "torsion", "x_hat", "motor", "r", "e",
)  # fmt: skip


#: A robot's commands are its MJCF actuators' ``ctrl`` (before the gear), not output torques.
_ROBOT_CTRL: dict[tuple[str, str], tuple[str, str]] = {
    (COMMAND_GROUP, "motor"): ("motor command ctrl{j}", "ctrl"),
    ("actuation/applied", "motor"): ("applied ctrl_a{j}", "ctrl"),
}


def _named_joint(group: str, base: str) -> tuple[tuple[str, str] | None, str]:
    """``(description, "[joint]")`` of a per-joint channel named after its joint, else None."""
    for key in _PER_JOINT:
        if key in ("x_hat", "r", "e") and group != "controller/internals":
            continue
        if base.startswith(key + "_") and len(base) > len(key) + 1:
            found = (
                _ROBOT_CTRL.get((group, key))
                or _BY_GROUP.get((group, key))
                or _BY_NAME.get(key)
            )
            if found is not None:
                return found, f"[{base[len(key) + 1 :]}]"
    return None, ""


def describe(group: str, name: str) -> Channel:
    """The description of channel ``name`` of ``group`` (see the module doc for the rules)."""
    if group in _RAW_GROUPS:
        prefix, quantity = _RAW_GROUPS[group]
        if (group, name) in _MEMORY:
            label, unit = _MEMORY[group, name]
            return Channel(group, name, label, quantity, own_unit=unit)
        return Channel(group, name, f"{prefix} {name}", quantity)
    base, j, comp = name, "", None
    m = _COMPONENT.match(base)
    if m:
        base, comp = m["base"], int(m["i"])
    found = _BY_GROUP.get((group, base)) or _BY_NAME.get(base)
    if found is None:
        m = _JOINT.match(base)
        if m:
            found = _BY_GROUP.get((group, m["base"])) or _BY_NAME.get(m["base"])
            if found is not None:
                j = m["j"]
    if found is None:
        found, j = _named_joint(group, base)
    if found is None:
        return Channel(group, name, name, group)
    template, quantity = found
    c = "xyz"[comp] if comp is not None and comp < 3 else (f"[{comp}]" if comp is not None else "")
    label = template.format(j=j, c=c)
    if comp is not None and "{c}" not in template:
        label += f"[{comp}]"
    if group not in KNOWN_GROUPS:
        label += f" ({group.rsplit('/', 1)[-1]})"
    return Channel(group, name, label, quantity, int(j) if j.isdigit() else None)


def axis_label(group: str, name: str) -> str:
    """``label [unit]`` of a channel, for plot axes."""
    ch = describe(group, name)
    return f"{ch.label} [{ch.unit}]" if ch.unit else ch.label


@dataclass(frozen=True)
class Plot:
    """One time-series plot: its title and the display entities it shows."""

    key: str
    title: str
    entities: tuple[str, ...]
    tab: str = "signals"


@dataclass(frozen=True)
class Layout:
    """Where each channel is displayed.

    ``entities[path] = (group, names, labels)``: the display entity ``path`` holds these
    channels of ``group`` (in this order); ``plots`` are the time-series plots, one per
    quantity (per joint when too many series).
    """

    entities: dict[str, tuple[str, tuple[str, ...], tuple[str, ...]]]
    plots: tuple[Plot, ...]

    def entity_of(self, group: str, name: str) -> str:
        for path, (g, names, _) in self.entities.items():
            if g == group and name in names:
                return path
        raise KeyError(f"no channel {group}/{name} in the layout")


def plan(groups: Mapping[str, tuple[str, ...]]) -> Layout:
    """The display layout of ``groups`` (``{group: channel names}``)."""
    channels = [describe(g, n) for g, names in groups.items() for n in names]
    by_quantity: dict[str, list[Channel]] = {}
    for ch in channels:
        by_quantity.setdefault(ch.quantity, []).append(ch)
    entities: dict[str, tuple[str, list[str], list[str]]] = {}
    plots: list[Plot] = []
    order = [q for q in QUANTITIES if q in by_quantity] + [
        q for q in by_quantity if q not in QUANTITIES
    ]
    for quantity in order:
        chans = by_quantity[quantity]
        q = QUANTITIES.get(quantity)
        title = q.heading if q is not None else quantity
        unit = f" [{q.unit}]" if q is not None else ""
        tab = q.tab if q is not None else "signals"
        leaf = quantity if q is not None else "values"
        joints = sorted({ch.joint for ch in chans if ch.joint is not None})
        if q is not None and q.by_unit:
            parts = _by_unit(q, chans)
        elif len(chans) > MAX_SERIES and len(joints) > 1:
            parts = [
                (
                    f"_{j}",
                    f"{q.title if q else quantity}, joint {j}{unit}",
                    [c for c in chans if c.joint == j],
                )
                for j in joints
            ]
            rest = [c for c in chans if c.joint is None]
            if rest:
                parts.append(("", title, rest))
        else:
            parts = [("", title, chans)]
        for suffix, part_title, part in parts:
            # more series than fit even so: consecutive slices of MAX_SERIES
            slices = [part[i : i + MAX_SERIES] for i in range(0, len(part), MAX_SERIES)]
            for k, piece in enumerate(slices):
                tag = suffix + (f"_{k + 1}" if len(slices) > 1 else "")
                paths = []
                for ch in piece:
                    path = f"{ch.group}/{leaf}{tag}"
                    entry = entities.setdefault(path, (ch.group, [], []))
                    entry[1].append(ch.name)
                    entry[2].append(ch.label)
                    if path not in paths:
                        paths.append(path)
                name = part_title + (f" ({k + 1}/{len(slices)})" if len(slices) > 1 else "")
                plots.append(Plot(quantity + tag, name, tuple(paths), tab))
    frozen = {p: (g, tuple(n), tuple(lab)) for p, (g, n, lab) in entities.items()}
    return Layout(frozen, tuple(plots))


def _by_unit(q: Quantity, chans: list[Channel]) -> list[tuple[str, str, list[Channel]]]:
    """Parts of a :attr:`Quantity.by_unit` quantity: the channels of each known unit
    together, every channel of unknown unit alone (``(suffix, title, channels)``)."""
    units: dict[str, list[Channel]] = {}
    alone: list[Channel] = []
    for ch in chans:
        (units.setdefault(ch.own_unit, []) if ch.own_unit else alone).append(ch)
    parts = [(f"_{unit_slug(u)}", f"{q.title} [{u}]", cs) for u, cs in units.items()]
    parts += [(f"_{i}", f"{q.title}: {ch.label} [{q.unit}]", [ch]) for i, ch in enumerate(alone)]
    return parts


def unit_slug(unit: str) -> str:
    """A unit as an entity path part (``N·m`` → ``N_m``)."""
    return re.sub(r"[^A-Za-z0-9]+", "_", unit).strip("_") or "1"


@dataclass(frozen=True)
class FigureView:
    """A paper figure reproduced as a view: a time-series plot of the entities holding
    ``channels`` (``(group, name)`` pairs), or the loop ``loop`` drawn with axes."""

    title: str
    channels: tuple[tuple[str, str], ...] = ()
    loop: str | None = None


_S = "plant/sensors"


def paper_views(scenario: str) -> tuple[FigureView, ...]:
    """The paper figures a scenario reproduces (see ``docs/vts-claims.md``, ``smc-claims.md``)."""
    if scenario.startswith("vts."):
        return (
            FigureView(
                "VTS Fig. 7: motor θ and link q position [rad]",
                ((_S, "motor_angle"), (_S, "link_angle")),
            ),
            FigureView("VTS Fig. 8: torsion phase portrait (x, ẋ)", loop="torsion_phase"),
        )
    if scenario.startswith("smc.fig"):
        fig = "Fig. 3" if scenario.startswith("smc.fig3") else "Fig. 4"
        return (
            FigureView(
                f"SMC {fig}(a): states x1 [rad], x2 [rad/s]", ((_S, "angle"), (_S, "velocity"))
            ),
            FigureView(f"SMC {fig}(b): command v [N·m]", ((COMMAND_GROUP, "actuator"),)),
            FigureView(f"SMC {fig}(c): delivered u = f(v) [N·m]", ((_S, "u"),)),
            FigureView(f"SMC {fig}(d): operating points (v, u)", loop="actuator_characteristic"),
        )
    return ()
