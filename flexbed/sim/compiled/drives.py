"""The compiled program records of the motor drives: electric drives and the exact motor stick.

:func:`drive_records` encodes the :data:`~flexbed.sim.compiled.wiring.DRIVE_RECORD` s and
:data:`~flexbed.sim.compiled.wiring.STICK_RECORD` s of a
:class:`~flexbed.sim.motor_stick.StickingMotorPlant`, an :class:`~flexbed.sim.actuator
.ActuatorPlant` or a :class:`~flexbed.sim.actuator.DrivenPlant` (exact types: a subclass may
change the maths), their parameter vectors being the ones the Python plant itself passes to
:mod:`flexbed.sim.drive_kernels`. No maths here.
"""

from __future__ import annotations

from dataclasses import dataclass

from flexbed.sim.compiled import wiring as W
from hysteresis.layout import record

__all__ = ["DriveRecords", "drive_plant_types", "drive_records"]


def drive_plant_types() -> tuple[type, ...]:
    """The plant classes whose Python passive/commit/bias the drive records reproduce."""
    from flexbed.sim.actuator import ActuatorPlant, DrivenPlant
    from flexbed.sim.motor_stick import StickingMotorPlant

    return (StickingMotorPlant, ActuatorPlant, DrivenPlant)


@dataclass(frozen=True)
class DriveRecords:
    """The records (to append after the hysteretic actuators' in ``cfg``, drives first)."""

    drives: list[float]
    sticks: list[float]
    n_drives: int
    n_sticks: int


def drive_records(plant, par: list[float], drive_at: int) -> DriveRecords:
    """The records of ``plant``'s drives; their vectors are appended to ``par``. ``drive_at``:
    the offset in ``cfg`` where the first drive record will sit."""
    from flexbed.sim.actuator import ActuatorPlant, DrivenPlant
    from flexbed.sim.motor_stick import StickingMotorPlant

    def vector(vec) -> tuple[int, int]:
        start = len(par)
        par.extend(float(v) for v in vec)
        return start, len(vec)

    drives: list[float] = []
    sticks: list[float] = []
    kind = type(plant)
    n_drives = 0
    if kind in (ActuatorPlant, DrivenPlant):
        ranges = plant.drive_ctrl_ranges()
        for (aid, qadr, dadr, slot, N, scale, vec), (lo, hi) in zip(
            plant.drive_addresses(), ranges, strict=True
        ):
            ps, pl = vector(vec)
            drives += record(
                W.DRIVE_RECORD, id=aid, qadr=qadr, dadr=dadr, slot=slot, ratio=N, scale=scale,
                ctrl_lo=lo, ctrl_hi=hi, par_start=ps, par_len=pl,
            )  # fmt: skip
            n_drives += 1
    if kind in (StickingMotorPlant, ActuatorPlant):
        # the rotor's torque: the drive's (ActuatorPlant's only drive), else gear · ctrl
        drive = drive_at if kind is ActuatorPlant else -1
        ps, pl = vector(plant.friction_vector)
        sticks += record(
            W.STICK_RECORD, **plant.stick_addresses(), joint=W.HEADER, drive=drive,
            par_start=ps, par_len=pl,
        )  # fmt: skip
    return DriveRecords(drives, sticks, n_drives, len(sticks) // W.STICK)
