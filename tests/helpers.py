"""Small shared helpers for the plant tests: run a plant in open loop and collect signals."""

from __future__ import annotations

import numpy as np

from controllers import SineTorque
from flexbed.plant import Plant
from flexbed.recording import Trajectory
from flexbed.simulation import ClosedLoop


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
