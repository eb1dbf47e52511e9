"""Evidence for docs/vts-claims.md: the hysteresis cases with a non-sticking Coulomb term.

Replaces the sticking stop element of eq. (39) by c·tanh(ẋ/ε) (ε = 0.01 rad/s), a sign()
that cannot hold torque at rest, and prints the link angle after 5 s and 20 s.

Usage: python tools/vts_sign_model_check.py
"""

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from flexbed.plant import CompliantJoint, Plant
from flexbed.scenarios import get
from flexbed.scenarios.joint import make_plant
from flexbed.scenarios.vts import make_controller
from flexbed.simulation import ClosedLoop
from hysteresis import JointTorqueLaw, Polynomial


@dataclass(frozen=True)
class TanhLaw(JointTorqueLaw):
    c: float = 1000.0
    eps: float = 0.01

    def torque(self, x, xdot, state):
        return (
            self.torsion_map.output(x, state)
            + self.damping * xdot
            + self.c * math.tanh(xdot / self.eps)
        )


for name in ["vts.hyst_nograv", "vts.hyst_grav"]:
    for fb in ["none", "vts", "encoder"]:
        P = dataclasses.replace(get(name).defaults, torsion_feedback=fb, duration=20.0)
        base = make_plant(P)
        plant = Plant(base.model, [CompliantJoint("torsion", TanhLaw(Polynomial(P.k, P.p), P.D))])
        plant.reset(qpos=np.array([P.theta0, 0.0]))
        loop = ClosedLoop(plant, make_controller(P))
        rec = loop.new_recorder()
        with plant.callback_installed():
            loop.start()
            loop.run(round(P.duration / P.dt), rec)
        tr = rec.trajectory()
        q = tr.channel("plant/sensors", "link_angle")
        th = tr.channel("plant/sensors", "motor_angle")
        i5 = round(5.0 / P.dt)
        print(
            name,
            fb,
            "q(5s)",
            f"{q[i5]:.4g}",
            "q(20s)",
            f"{q[-1]:.4g}",
            "theta(20s)",
            f"{th[-1]:.4g}",
        )
