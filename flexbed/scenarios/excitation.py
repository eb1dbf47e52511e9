"""Identification excitation of one flexible joint (see docs/identification.md).

Open-loop motor torque: a linear chirp ``f_start → f_stop`` with amplitude decaying as
``e^{−t/decay}``, so the first loops make the stop element slip and the later, nested minor
loops stay in pre-sliding. The torsion measured by the motor and link encoders is recorded as
``controller/internals/torsion`` (and ``torsion_velocity``), the joint torque as
``plant/joint_torque/torsion``: the input and output of ``flexbed identify``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from controllers.excitation import ChirpTorque
from flexbed.scenarios.base import Scenario, Setup
from flexbed.scenarios.joint import (
    JOINT_LOOPS,
    JointPlantParams,
    joint_loop,
    make_plant,
    open_loop_metrics,
)
from flexbed.scenarios.metrics import command_limits
from hysteresis import require

__all__ = ["SCENARIOS", "ExcitationParams"]


@dataclass(frozen=True)
class ExcitationParams(JointPlantParams):
    """The joint of :class:`JointPlantParams` driven by a decaying chirp of motor torque:
    amplitude [N m], f_start, f_stop [Hz] reached at the end of the run, decay [s]."""

    amplitude: float = 4000.0
    f_start: float = 0.5
    f_stop: float = 8.0
    decay: float = 1.0
    duration: float = 2.0

    def __post_init__(self) -> None:
        super().__post_init__()
        require(
            math.isfinite(self.amplitude) and self.amplitude > 0,
            f"need amplitude > 0, got {self.amplitude}",
        )
        require(self.decay > 0, f"need decay > 0 s, got decay={self.decay}")
        make_controller(self)


def make_controller(params: ExcitationParams) -> ChirpTorque:
    return ChirpTorque(
        params.amplitude, params.f_start, params.f_stop, params.duration, params.decay
    )


def build_excitation(params: ExcitationParams, seed: int) -> Setup:
    plant = make_plant(params)
    loop = joint_loop(params, plant, make_controller(params), seed)
    metrics = open_loop_metrics(command_limits(plant.model, params))
    return Setup(loop, params.duration, metrics, loops=JOINT_LOOPS)


SCENARIOS = (
    Scenario(
        "joint.excite",
        "identification excitation: decaying chirp of motor torque on one flexible joint, "
        "torsion from the motor and link encoders, joint torque recorded",
        ExcitationParams(),
        build_excitation,
        ("identification", "open-loop"),
    ),
)
