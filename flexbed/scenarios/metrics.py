"""Metric helpers shared by the scenarios.

* :func:`time_to_band` – settling time of an error into a band;
* :func:`recorded` – a block of metrics that reads channels a run may not record (a plug-in
  controller without the built-in's internals): its metrics are ``None`` instead of failing,
  so a plug-in is scored on every metric whose inputs it records, under the same keys;
* :func:`command_limits`, :func:`saturated_fraction` – how much of a run a command spent
  clamped by the actuator's ``ctrlrange`` or the sensing layer's saturation ``u_max``;
* :func:`excitation_metrics` – what an open-loop excitation covered (range, RMS, band).
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from typing import Any

import numpy as np

from flexbed.traces.channels import COMMAND_GROUP

__all__ = [
    "command_limits",
    "excitation_metrics",
    "recorded",
    "saturated_fraction",
    "spectral_band",
    "time_to_band",
]

def time_to_band(t: np.ndarray, err: np.ndarray, band: float) -> float | None:
    """First time after which ``|err| < band`` for good; ``None`` if the last sample is outside.

    ``t[0]`` when the error never leaves the band.
    """
    outside = np.flatnonzero(np.abs(err) >= band)
    if len(outside) == 0:
        return float(t[0])
    last = outside[-1]
    return None if last == len(t) - 1 else float(t[last + 1])


@contextmanager
def recorded(out: dict[str, Any], *keys: str) -> Iterator[None]:
    """Compute ``keys`` of ``out`` in the block; if the block reads a channel or group the
    run did not record (``KeyError``), each of ``keys`` is ``None`` instead."""
    try:
        yield
    except KeyError:
        for k in keys:
            out[k] = None


def command_limits(
    model, params: Any = None, u_max: Mapping[str, float] | None = None
) -> dict[str, tuple[float, float]]:
    """``{actuator: (lo, hi)}`` in the units of the actuator's command (``ctrl``) where it is
    clamped: the MuJoCo actuator's ``ctrlrange`` when limited, narrowed to ``±u_max`` of the
    sensing layer when ``params.u_max > 0``. ``u_max[actuator]`` (optional) replaces
    ``params.u_max`` for that actuator, already in ``ctrl`` units (a robot divides its output
    torque limit by gear · gain, :func:`flexbed.scenarios.robot.robot_limits`). Actuators
    without a limit are left out."""
    import mujoco

    default = float(getattr(params, "u_max", 0.0) or 0.0)
    out = {}
    for i in range(model.nu):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, i) or f"actuator{i}"
        lo, hi = -math.inf, math.inf
        if model.actuator_ctrllimited[i]:
            lo, hi = (float(v) for v in model.actuator_ctrlrange[i])
        cap = float((u_max or {}).get(name, default))
        if cap > 0:
            lo, hi = max(lo, -cap), min(hi, cap)
        if math.isfinite(lo) or math.isfinite(hi):
            out[name] = (lo, hi)
    return out


def saturated_fraction(traj, limits: Mapping[str, tuple[float, float]]) -> float:
    """Fraction of the applied commands (rows but the last, whose command is never applied)
    with at least one actuator's command outside its limits (:func:`command_limits`)."""
    group = COMMAND_GROUP
    names = traj.groups.get(group, ())
    if len(traj) < 2 or not names:
        return 0.0
    values = traj.values[group][:-1]
    clamped = np.zeros(len(values), dtype=bool)
    for j, name in enumerate(names):
        if name in limits:
            lo, hi = limits[name]
            u = values[:, j]
            clamped |= (u < lo) | (u > hi)
    return float(np.mean(clamped))


def spectral_band(t: np.ndarray, u: np.ndarray, lo: float = 0.05, hi: float = 0.95):
    """``(f_lo, f_hi)`` [Hz]: the frequencies below which ``lo`` and ``hi`` of the power of
    ``u − mean(u)`` lie (one-sided periodogram, uniform sampling assumed); ``(None, None)``
    for a constant signal or fewer than 4 samples."""
    if len(u) < 4:
        return None, None
    dt = float(t[1] - t[0])
    power = np.abs(np.fft.rfft(u - np.mean(u))) ** 2
    total = power.sum()
    if not np.isfinite(total) or total <= 0:
        return None, None
    freq = np.fft.rfftfreq(len(u), dt)
    cum = np.cumsum(power) / total
    return float(freq[np.searchsorted(cum, lo)]), float(freq[np.searchsorted(cum, hi)])


def excitation_metrics(traj) -> dict[str, float | None]:
    """What an open-loop excitation of one joint covered: range (max − min) and RMS of the
    motor command u [N·m], the torsion x [rad] and the joint torque τ [N·m], peak |x|, |τ|,
    and the band ``[f05, f95]`` [Hz] holding 90 % of the command's power."""
    out: dict[str, float | None] = {}
    signals = (
        ("u", COMMAND_GROUP, "motor"),
        ("x", "plant/sensors", "torsion"),
        ("tau", "plant/joint_torque", "torsion"),
        ("q", "plant/sensors", "link_angle"),
    )
    for key, group, name in signals:
        with recorded(out, f"{key}_range", f"{key}_rms"):
            v = traj.channel(group, name)
            if group == COMMAND_GROUP:
                v = v[:-1]  # the last row's command is never applied
            out[f"{key}_range"] = float(np.ptp(v))
            out[f"{key}_rms"] = float(np.sqrt(np.mean(v**2)))
    with recorded(out, "peak_abs_x", "peak_abs_tau"):
        out["peak_abs_x"] = float(np.max(np.abs(traj.channel("plant/sensors", "torsion"))))
        out["peak_abs_tau"] = float(
            np.max(np.abs(traj.channel("plant/joint_torque", "torsion")))
        )
    with recorded(out, "u_band_f05_hz", "u_band_f95_hz"):
        u = traj.channel(COMMAND_GROUP, "motor")
        out["u_band_f05_hz"], out["u_band_f95_hz"] = spectral_band(traj.time[:-1], u[:-1])
    return out
