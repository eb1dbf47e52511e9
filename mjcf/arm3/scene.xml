<mujoco model="arm3 scene">
  <include file="arm3.xml"/>

  <statistic center="0.3 0 0.4" extent="1.2"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="120" elevation="-20"/>
  </visual>

  <worldbody>
    <light pos="0 -1 2" dir="0 0.5 -1" directional="true"/>
  </worldbody>
</mujoco>
