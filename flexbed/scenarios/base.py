"""What a scenario is: named, described, parametrised by a frozen dataclass, built into a loop."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from flexbed.sim.plant import Plant
from flexbed.sim.simulation import ClosedLoop
from flexbed.traces.recording import Loop2D, Trajectory

if TYPE_CHECKING:
    import numpy as np

__all__ = ["Metrics", "Scenario", "Setup", "Targets", "Uncertainty"]

Metrics = dict[str, float | None]
Targets = dict[tuple[str, str], "np.ndarray"]


@dataclass(frozen=True)
class Setup:
    """A built scenario: the closed loop (plant reset to its initial state) and how to score it.

    ``loops`` are drawn in the trace as 2D line strips (hysteresis loops, phase portraits).
    ``figures(trajectory, out_dir)`` (optional) writes PNG figures into the run directory and
    returns their paths; the runner also embeds them in the trace under ``figures/<stem>``.
    ``targets(trajectory)`` (optional) gives what a recorded channel should follow,
    ``{(group, name): reference per row}``: drawn in the channel's view, used by the verdict.
    ``limits`` (optional) ``{actuator: (lo, hi)}`` in the command's units where it is clamped
    (default :func:`~flexbed.scenarios.metrics.command_limits` of the model and parameters);
    ``torque_per_command[actuator]`` the torque on the joint per unit of command (gear · gain,
    for a robot whose ``ctrl`` acts before a gear; 1 when left out); ``delivered_torque[actuator]``
    the ``(group, name)`` of the channel recording the torque it delivers at the gear output
    (the limit times ``torque_per_command`` is drawn there too).
    """

    loop: ClosedLoop
    duration: float
    metrics: Callable[[Trajectory], Metrics]
    figures: Callable[[Trajectory, Path], list[Path]] | None = None
    loops: tuple[Loop2D, ...] = ()
    targets: Callable[[Trajectory], Targets] | None = None
    limits: Mapping[str, tuple[float, float]] | None = None
    torque_per_command: Mapping[str, float] = field(default_factory=dict)
    delivered_torque: Mapping[str, tuple[str, str]] = field(default_factory=dict)

    @property
    def plant(self) -> Plant:
        return self.loop.plant


@dataclass(frozen=True)
class Uncertainty:
    """The set a Monte-Carlo campaign draws from: ``sample(seed)`` gives the overrides of one
    random draw (the run's own ``seed`` is also set to that seed, for scenarios that draw their
    perturbations internally); ``corners`` are named worst cases as overrides."""

    sample: Callable[[int], dict[str, str]]
    corners: dict[str, dict[str, str]] = field(default_factory=dict)
    description: str = ""
    #: A campaign sample succeeds when its run is ok and, if given, ``success(metrics)`` holds.
    success: Callable[[Metrics], bool] | None = None


@dataclass(frozen=True)
class Scenario:
    """A registered scenario. ``build(params, seed)`` compiles the model and wires the loop."""

    name: str
    description: str
    defaults: Any
    build: Callable[[Any, int], Setup]
    tags: tuple[str, ...] = ()
    uncertainty: Uncertainty | None = None
