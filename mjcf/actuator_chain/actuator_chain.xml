<!--
  An actuator chain: rotor -> gearbox (compliant) -> gear output -> torsion bar (compliant) -> link.
  Coordinates (link side, the rotor reflected through the ratio N): the rotor angle θ = θ_m/N on a
  hinge to the world; the gearbox deflection x_g = θ − θ_g and the torsion-bar deflection
  x_b = θ_g − q on hinges whose axes are the negative of the rotor's. The link angle is the
  fixed tendon q = θ − x_g − x_b. Torques of both compliances come from flexbed's passive
  callback; the motor torque from the user bias of the actuator "motor" (the electrics).
  Inertias, damping and the ratio are set from the actuator file (flexbed.sim.actuator).
-->
<mujoco model="actuator_chain">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="1e-4" integrator="RK4" gravity="0 0 0">
    <flag contact="disable"/>
  </option>
  <size nuserdata="32"/>
  <default>
    <default class="chain">
      <geom contype="0" conaffinity="0" group="2"/>
      <joint type="hinge" limited="false" damping="0" stiffness="0" armature="0"/>
    </default>
  </default>
  <worldbody>
    <body name="motor" childclass="chain">
      <inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/>
      <joint name="motor" axis="0 1 0"/>
      <geom name="rotor" type="cylinder" size="0.05 0.03" zaxis="0 1 0" rgba="0.25 0.3 0.4 1"/>
      <body name="gear" pos="0 0.05 0">
        <inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/>
        <joint name="gearbox" axis="0 -1 0"/>
        <geom name="gear_ring" type="cylinder" size="0.06 0.015" zaxis="0 1 0" rgba="0.5 0.5 0.55 1"/>
        <body name="link" pos="0 0.04 0">
          <inertial pos="0 0 0" mass="1" diaginertia="2 2 2"/>
          <joint name="torsion" axis="0 -1 0"/>
          <geom name="link_rod" type="capsule" size="0.025" fromto="0 0 0 0.6 0 0" rgba="0.85 0.55 0.2 1"/>
        </body>
      </body>
    </body>
  </worldbody>
  <tendon>
    <fixed name="link_angle">
      <joint joint="motor" coef="1"/>
      <joint joint="gearbox" coef="-1"/>
      <joint joint="torsion" coef="-1"/>
    </fixed>
  </tendon>
  <actuator>
    <!-- Motor torque N·τ_m on the reflected rotor: the electrics answer through the user bias. -->
    <general name="motor" joint="motor" gainprm="0" biastype="user"/>
    <general name="link_load" tendon="link_angle" gainprm="0" biastype="affine" biasprm="0 0 0"/>
  </actuator>
  <sensor>
    <jointpos name="motor_angle" joint="motor"/>
    <jointvel name="motor_velocity" joint="motor"/>
    <actuatorfrc name="motor_torque" actuator="motor"/>
    <tendonpos name="link_angle" tendon="link_angle"/>
    <tendonvel name="link_velocity" tendon="link_angle"/>
    <jointpos name="gearbox" joint="gearbox"/>
    <jointvel name="gearbox_velocity" joint="gearbox"/>
    <jointpos name="torsion" joint="torsion"/>
    <jointvel name="torsion_velocity" joint="torsion"/>
  </sensor>
</mujoco>
