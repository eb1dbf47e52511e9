"""The compiled forms of the shared kernels and of the wiring that calls them."""

from __future__ import annotations

import controllers.kernels
import controllers.zoo_kernels
import flexbed.sim.drive_kernels
import flexbed.sim.plant_kernels
import hysteresis.kernels
from flexbed.sim.compiled import wiring
from flexbed.sim.compiled.jit import jit_module

HYSTERESIS = jit_module(hysteresis.kernels)
CONTROLLERS = jit_module(controllers.kernels)
ZOO = jit_module(controllers.zoo_kernels)  # after CONTROLLERS: it calls the VTS kernels
PLANT = jit_module(flexbed.sim.plant_kernels)
DRIVES = jit_module(flexbed.sim.drive_kernels)
WIRING = jit_module(wiring)

plant_passive = WIRING["plant_passive"]
plant_commit = WIRING["plant_commit"]
actuator_force = WIRING["actuator_force"]
plant_hold_speed = WIRING["plant_hold_speed"]
control = WIRING["control"]
joint_torques = PLANT["joint_torques"]
diverged = PLANT["diverged"]
