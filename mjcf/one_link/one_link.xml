<!--
  One-link robot of the SMC paper's example (Section 5, eq. 11):

    ẋ1 = x2,   ẋ2 = −a1 x2 + a2 φ(x) − a3 sin x1 + u

  A single hinge (axis +y) carries a rigid link whose centre of mass hangs a distance l below
  the axis at x1 = 0. The total inertia about the axis is exactly 1, so a torque is an
  acceleration. Physical elements realise the damping (joint damping = a1) and the gravity lever
  (M g l = a3); the term a2 φ(x), which has no physical element, is added to qfrc_passive by
  flexbed's passive-force callback. The actuator delivers u = f(v), the extended hysteresis of
  its command v = ctrl, through mjcb_act_bias (gainprm="0", biastype="user").
  Parameter mapping: see README.md.
-->
<mujoco model="one_link">
  <compiler angle="radian" autolimits="true"/>

  <option timestep="1e-3" integrator="RK4" gravity="0 0 -9.81">
    <flag contact="disable"/>
  </option>

  <!-- Hysteresis memory of the actuator ([v, u], 2 slots) plus headroom. -->
  <size nuserdata="8"/>

  <default>
    <default class="one_link">
      <geom contype="0" conaffinity="0" group="2"/>
      <joint type="hinge" axis="0 1 0" limited="false" stiffness="0" armature="0" frictionloss="0"/>
      <default class="visual_rod">
        <geom type="capsule" size="0.015" fromto="0 0 0 0 0 -0.2" rgba="0.85 0.55 0.2 1"/>
      </default>
      <default class="visual_bob">
        <geom type="sphere" size="0.04" pos="0 0 -0.2" rgba="0.6 0.3 0.1 1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="link" childclass="one_link">
      <!-- M = a3/(g l) = 17.5 kg at l = 0.2 m below the axis; I_c = 1 − M l² = 0.3 kg m². -->
      <inertial pos="0 0 -0.2" mass="17.5" diaginertia="0.3 0.3 0.3"/>
      <!-- Joint damping a1 = 1/T. -->
      <joint name="hinge" damping="1"/>
      <geom name="rod" class="visual_rod"/>
      <geom name="bob" class="visual_bob"/>
      <site name="tip" pos="0 0 -0.2" size="0.01"/>
    </body>
  </worldbody>

  <actuator>
    <!-- Delivered torque u = f(v): extended hysteresis of the command v, via mjcb_act_bias. -->
    <general name="actuator" joint="hinge" gainprm="0" biastype="user"/>
  </actuator>

  <sensor>
    <jointpos name="angle" joint="hinge"/>
    <jointvel name="velocity" joint="hinge"/>
    <actuatorfrc name="u" actuator="actuator"/>
  </sensor>

  <keyframe>
    <key name="rest" qpos="0"/>
    <!-- SMC paper, Section 5: x(0) = (1, 0) (not stated in the paper; a fair default). -->
    <key name="smc_start" qpos="1"/>
  </keyframe>
</mujoco>
