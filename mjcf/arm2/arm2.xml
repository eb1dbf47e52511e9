<!--
  Two-joint planar flexible arm in the vertical x–z plane (gravity −z, hinge axes along y).

  Per joint j a motor body (hinge motor_j, axis −y, angle θ_j) carries a link body on a
  compliant hinge (torsion_j, axis +y) whose coordinate is the torsion x_j = θ_j − q_j, so the
  link angle q_j = θ_j − x_j is the fixed tendon link_angle_j. Motor 2 (stator and rotor) is
  mounted on the tip of link 1, so θ_2, x_2 and q_2 are relative to link 1. Angles are positive
  counter-clockwise seen from −y (x right, z up): q = (0, 0) is the arm stretched along +x.

  Rotor inertias are reflected through the gear (J = N² J_m) and enter as joint armature on the
  motor hinges (no gyroscopic coupling, Spong's reduced model). The joint torques
  τ_j = h_j[x_j] + D_j ẋ_j come from flexbed's passive-force callback, so the torsion hinges
  carry no native stiffness or damping. Masses, lengths and how they were chosen: README.md.
-->
<mujoco model="arm2">
  <compiler angle="radian" autolimits="true"/>

  <option timestep="1e-4" integrator="RK4" gravity="0 0 -9.81">
    <flag contact="disable"/>
  </option>

  <size nuserdata="16"/>

  <default>
    <default class="arm2">
      <geom contype="0" conaffinity="0" group="2"/>
      <joint type="hinge" limited="false" damping="0" stiffness="0" armature="0"/>
      <site size="0.012" group="3"/>
      <default class="motor_hinge">
        <joint axis="0 -1 0"/>
      </default>
      <default class="torsion_hinge">
        <joint axis="0 1 0"/>
      </default>
      <default class="visual_motor">
        <geom type="cylinder" size="0.05 0.03" zaxis="0 1 0" rgba="0.25 0.3 0.4 1"/>
      </default>
      <default class="visual_link">
        <geom type="capsule" size="0.025" rgba="0.85 0.55 0.2 1"/>
      </default>
      <default class="visual_payload">
        <geom type="sphere" size="0.05" rgba="0.3 0.6 0.3 1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <!-- Joint 1: motor on the base. Rotor J_1 = N_1² J_m1 = 100² · 1e-4 = 1.0 kg m² (armature). -->
    <body name="motor_1" childclass="arm2">
      <!-- Gear output flange: negligible next to the reflected rotor inertia. -->
      <inertial pos="0 0 0" mass="0.01" diaginertia="1e-6 1e-6 1e-6"/>
      <joint name="motor_1" class="motor_hinge" armature="1.0"/>
      <geom name="rotor_1" class="visual_motor" pos="0 -0.05 0"/>
      <!-- Link 1: 0.5 m aluminium tube, 4 kg, uniform rod: I_yy = m l²/12 about its centre. -->
      <body name="link_1">
        <inertial pos="0.25 0 0" mass="4" diaginertia="0.0013 0.083333 0.083333"/>
        <joint name="torsion_1" class="torsion_hinge"/>
        <geom name="link_1" class="visual_link" fromto="0 0 0 0.5 0 0"/>
        <!-- Motor 2 housing, stator and gear case on the tip of link 1: 1.2 kg cylinder r = 0.05 m. -->
        <body name="stator_2" pos="0.5 0 0">
          <inertial pos="0 0 0" mass="1.2" diaginertia="0.0012 0.0015 0.0012"/>
          <geom name="stator_2" class="visual_motor" pos="0 -0.05 0"/>
        </body>
        <!-- Joint 2: motor on link 1. Rotor J_2 = 100² · 4e-5 = 0.4 kg m² (armature). -->
        <body name="motor_2" pos="0.5 0 0">
          <!-- Rotor and flange mass 0.3 kg on the joint-2 axis; spin inertia in the armature. -->
          <inertial pos="0 0 0" mass="0.3" diaginertia="1e-6 1e-6 1e-6"/>
          <joint name="motor_2" class="motor_hinge" armature="0.4"/>
          <!-- Link 2: 0.4 m tube, 2 kg, uniform rod. -->
          <body name="link_2">
            <inertial pos="0.2 0 0" mass="2" diaginertia="0.0004 0.026667 0.026667"/>
            <joint name="torsion_2" class="torsion_hinge"/>
            <geom name="link_2" class="visual_link" fromto="0 0 0 0.4 0 0" size="0.02"/>
            <!-- Payload: a 1 kg sphere (r = 0.05 m) at the tip; mass set by Arm2Params. -->
            <body name="payload" pos="0.4 0 0">
              <inertial pos="0 0 0" mass="1" diaginertia="0.001 0.001 0.001"/>
              <geom name="payload" class="visual_payload"/>
            </body>
            <site name="end_effector" pos="0.4 0 0"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <tendon>
    <!-- Link angles q_j = θ_j − x_j (q_1 absolute, q_2 relative to link 1). -->
    <fixed name="link_angle_1">
      <joint joint="motor_1" coef="1"/>
      <joint joint="torsion_1" coef="-1"/>
    </fixed>
    <fixed name="link_angle_2">
      <joint joint="motor_2" coef="1"/>
      <joint joint="torsion_2" coef="-1"/>
    </fixed>
  </tendon>

  <actuator>
    <!-- Motor torques u_j at the gear output (reflected), limits set by Arm2Params. -->
    <motor name="motor_1" joint="motor_1" gear="1" ctrlrange="-300 300"/>
    <motor name="motor_2" joint="motor_2" gear="1" ctrlrange="-100 100"/>
  </actuator>

  <sensor>
    <!-- Motor side: what a VTS observer may use. -->
    <jointpos name="motor_angle_1" joint="motor_1"/>
    <jointvel name="motor_velocity_1" joint="motor_1"/>
    <actuatorfrc name="motor_torque_1" actuator="motor_1"/>
    <jointpos name="motor_angle_2" joint="motor_2"/>
    <jointvel name="motor_velocity_2" joint="motor_2"/>
    <actuatorfrc name="motor_torque_2" actuator="motor_2"/>
    <!-- Link side: ground truth (link encoders only for the `encoder` feedback baseline). -->
    <tendonpos name="link_angle_1" tendon="link_angle_1"/>
    <tendonvel name="link_velocity_1" tendon="link_angle_1"/>
    <tendonpos name="link_angle_2" tendon="link_angle_2"/>
    <tendonvel name="link_velocity_2" tendon="link_angle_2"/>
    <jointpos name="torsion_1" joint="torsion_1"/>
    <jointvel name="torsion_velocity_1" joint="torsion_1"/>
    <jointpos name="torsion_2" joint="torsion_2"/>
    <jointvel name="torsion_velocity_2" joint="torsion_2"/>
    <!-- Task space: end-effector position in the world frame. -->
    <framepos name="end_effector" objtype="site" objname="end_effector"/>
  </sensor>

  <keyframe>
    <!-- qpos = (θ_1, x_1, θ_2, x_2); torsion-free poses (not static equilibria under gravity
         except `hanging`). -->
    <key name="stretched" qpos="0 0 0 0"/>
    <key name="hanging" qpos="-1.5707963 0 0 0"/>
    <key name="elbow_up" qpos="-0.3 0 0.8 0"/>
  </keyframe>
</mujoco>
