<mujoco model="actuator_chain scene">
  <include file="actuator_chain.xml"/>
  <statistic center="0.3 0 0" extent="1.0"/>
  <worldbody>
    <light pos="0 -2 2" dir="0 1 -1" directional="true"/>
  </worldbody>
</mujoco>
