<!--
  A three-joint arm (base yaw, shoulder pitch, elbow pitch) with rigid hinges and torque motors,
  written the way robot descriptions usually are (Menagerie style): joint armature is the
  reflected rotor inertia, joint damping the gearbox friction, actuators are motors with a gear
  and a control range in motor units. flexbed makes its joints compliant with
  flexbed.sim.robot_transform (see README.md); nothing here is flexbed-specific.
-->
<mujoco model="arm3">
  <compiler angle="radian" autolimits="true"/>

  <option timestep="0.002" integrator="implicitfast" gravity="0 0 -9.81"/>

  <default>
    <default class="arm3">
      <joint type="hinge" damping="0.5" armature="0.5"/>
      <geom type="capsule" contype="0" conaffinity="0" group="2" rgba="0.85 0.55 0.2 1"/>
      <motor ctrllimited="true"/>
      <default class="housing">
        <geom type="cylinder" rgba="0.25 0.3 0.4 1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <geom name="floor" type="plane" size="1 1 0.05" rgba="0.8 0.8 0.8 1"/>
    <body name="base" pos="0 0 0.1" childclass="arm3">
      <geom name="base_housing" class="housing" size="0.08 0.1" pos="0 0 0" mass="3"/>
      <body name="turret" pos="0 0 0.1">
        <!-- Base yaw: 5e-5 kg m² rotor × gear 100² = 0.5 kg m² armature. -->
        <joint name="base_yaw" axis="0 0 1" range="-2.9 2.9"/>
        <geom name="turret" class="housing" size="0.07 0.05" pos="0 0 0.05" mass="2"/>
        <body name="upper_arm" pos="0 0 0.1">
          <!-- Shoulder pitch: rotor 5e-5 kg m², gear 100. -->
          <joint name="shoulder" axis="0 -1 0" range="-0.5 2.6"/>
          <geom name="shoulder_housing" class="housing" size="0.06 0.05" zaxis="0 1 0" mass="1"/>
          <geom name="upper_arm" fromto="0 0 0 0.4 0 0" size="0.035" mass="2"/>
          <body name="forearm" pos="0.4 0 0">
            <!-- Elbow pitch: rotor 2e-5 kg m² × gear 100² = 0.2 kg m² armature. -->
            <joint name="elbow" axis="0 -1 0" range="-2.6 2.6" armature="0.2" damping="0.2"/>
            <geom name="elbow_housing" class="housing" size="0.05 0.04" zaxis="0 1 0" mass="0.8"/>
            <geom name="forearm" fromto="0 0 0 0.35 0 0" size="0.03" mass="1.2"/>
            <body name="hand" pos="0.35 0 0">
              <geom name="hand" type="sphere" size="0.05" mass="0.5" rgba="0.3 0.6 0.3 1"/>
              <site name="end_effector" size="0.01"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <!-- ctrl is the motor torque before the gear [N m]; gear × ctrl is the joint torque. -->
    <motor name="motor_base_yaw" joint="base_yaw" gear="100" ctrlrange="-1.5 1.5" class="arm3"/>
    <motor name="motor_shoulder" joint="shoulder" gear="100" ctrlrange="-1.5 1.5" class="arm3"/>
    <motor name="motor_elbow" joint="elbow" gear="100" ctrlrange="-0.8 0.8" class="arm3"/>
  </actuator>

  <sensor>
    <framepos name="end_effector" objtype="site" objname="end_effector"/>
  </sensor>

  <keyframe>
    <!-- qpos = (base_yaw, shoulder, elbow): the first key is robot.posture's default target. -->
    <key name="ready" qpos="0.6 0.9 -1.2"/>
    <key name="stretched" qpos="0 0 0"/>
  </keyframe>
</mujoco>
