"""The compiled forms of the shared kernels and of the wiring that calls them."""

from __future__ import annotations

import controllers.kernels
import hysteresis.kernels
from flexbed.sim.compiled import wiring
from flexbed.sim.compiled.jit import jit_module

HYSTERESIS = jit_module(hysteresis.kernels)
CONTROLLERS = jit_module(controllers.kernels)
WIRING = jit_module(wiring)

plant_passive = WIRING["plant_passive"]
plant_commit = WIRING["plant_commit"]
actuator_force = WIRING["actuator_force"]
control = WIRING["control"]
