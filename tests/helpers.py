"""Small shared helpers for the plant tests: run a plant in open loop and collect signals."""

from __future__ import annotations

import numpy as np

from controllers import SineTorque
from flexbed.sim.plant import Plant
from flexbed.sim.simulation import ClosedLoop
from flexbed.traces.recording import Trajectory


def run_open_loop(plant: Plant, torque: SineTorque, duration: float) -> Trajectory:
    loop = ClosedLoop(plant, torque)
    recorder = loop.new_recorder()
    with plant.callback_installed():
        loop.start()
        loop.run(round(duration / plant.model.opt.timestep), recorder)
    return recorder.trajectory()


def signals(traj: Trajectory) -> dict[str, np.ndarray]:
    s = "plant/sensors"
    out = {
        "t": traj.time,
        "theta": traj.channel(s, "motor_angle"),
        "theta_dot": traj.channel(s, "motor_velocity"),
        "q": traj.channel(s, "link_angle"),
        "x": traj.channel(s, "torsion"),
        "x_dot": traj.channel(s, "torsion_velocity"),
    }
    if "torsion" in traj.groups["plant/joint_torque"]:
        out["tau"] = traj.channel("plant/joint_torque", "torsion")
    return out


def run_cli_without_display(*args: str):
    """``flexbed ARGS`` in a subprocess with no X11/Wayland display."""
    import os
    import subprocess
    import sys

    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    return subprocess.run(
        [sys.executable, "-m", "flexbed.cli", *args],
        capture_output=True, text=True, env=env, timeout=120, check=False,
    )  # fmt: skip
