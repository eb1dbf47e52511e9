"""A hysteretic actuator: the joint receives u = operator[v] of the command v = ctrl."""

from __future__ import annotations

import mujoco
import numpy as np

from controllers import SineTorque
from flexbed.sim.plant import HystereticActuator, Plant
from flexbed.sim.simulation import ClosedLoop
from hysteresis import Play

XML = """
<mujoco>
  <option timestep="1e-3" integrator="RK4"/>
  <size nuserdata="4"/>
  <worldbody>
    <body><joint name="j" type="hinge" damping="1"/><geom size="0.1" mass="1"/></body>
  </worldbody>
  <actuator><general name="a" joint="j" gainprm="0" biastype="user"/></actuator>
  <sensor><actuatorfrc name="u" actuator="a"/><jointpos name="q" joint="j"/></sensor>
</mujoco>
"""


def test_delivered_force_is_the_operator_of_the_command_with_memory_committed_once():
    op = Play(0.3)
    plant = Plant(mujoco.MjModel.from_xml_string(XML), [], [HystereticActuator("a", op)])
    loop = ClosedLoop(plant, SineTorque((1.0,), (2.0,), actuator="a"))
    rec = loop.new_recorder()
    with plant.callback_installed():
        loop.start()
        loop.run(1000, rec)
    tr = rec.trajectory()
    v = tr.values["controller/command"][:, 0]
    u_sensor = tr.channel("plant/sensors", "u")
    # Row k's actuatorfrc is the force applied over the previous step: u_{k-1} = Play[v](k-1).
    expected = op.simulate(np.concatenate([[0.0], v[:-1]]))
    np.testing.assert_allclose(u_sensor[1:], expected[1:], rtol=0, atol=1e-12)
    assert np.ptp(u_sensor) > 1.0  # the operator really acts (backlash of 0.3 on a ±1 input)
    assert mujoco.get_mjcb_act_bias() is None
