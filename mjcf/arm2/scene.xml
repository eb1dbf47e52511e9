<mujoco model="arm2 scene">
  <include file="arm2.xml"/>

  <statistic center="0.3 0 0" extent="1.4"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="90" elevation="-10"/>
  </visual>

  <worldbody>
    <light pos="0 -2 2" dir="0 1 -1" directional="true"/>
    <geom name="base" type="box" size="0.08 0.02 0.4" pos="0 -0.1 -0.3" rgba="0.5 0.5 0.5 1"
          contype="0" conaffinity="0"/>
  </worldbody>
</mujoco>
