<mujoco model="one_link scene">
  <include file="one_link.xml"/>

  <statistic center="0 0 -0.1" extent="0.6"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="90" elevation="-10"/>
  </visual>

  <worldbody>
    <light pos="0 -2 2" dir="0 1 -1" directional="true"/>
    <geom name="base" type="box" size="0.06 0.02 0.06" pos="0 -0.04 0" rgba="0.5 0.5 0.5 1"
          contype="0" conaffinity="0"/>
  </worldbody>
</mujoco>
