<!--
  One flexible joint: a motor body on a hinge to the world and a link body joined to it by a
  compliant hinge. The compliant hinge's coordinate is the torsion x = θ − q (its axis is the
  negative of the motor axis), so the generalized coordinates are (θ, x) and the link angle is
  q = θ − x, exposed as the fixed tendon "link_angle".

  The joint torque τ = h[x] + D ẋ is supplied by flexbed's passive-force callback; the torsion
  hinge therefore carries no native stiffness or damping here (they are set only by the native
  reference models used in tests). Parameter mapping: see README.md.
-->
<mujoco model="flexible_joint">
  <compiler angle="radian" autolimits="true"/>

  <option timestep="1e-4" integrator="RK4" gravity="0 0 0">
    <flag contact="disable"/>
  </option>

  <size nuserdata="8"/>

  <default>
    <default class="flexible_joint">
      <geom contype="0" conaffinity="0" group="2"/>
      <joint type="hinge" limited="false" damping="0" stiffness="0" armature="0"/>
      <default class="motor_hinge">
        <joint axis="0 1 0"/>
      </default>
      <default class="torsion_hinge">
        <joint axis="0 -1 0"/>
      </default>
      <default class="visual_motor">
        <geom type="cylinder" size="0.08 0.04" zaxis="0 1 0" rgba="0.25 0.3 0.4 1"/>
      </default>
      <default class="visual_link">
        <geom type="capsule" size="0.025" fromto="0 0 0 0.6 0 0" rgba="0.85 0.55 0.2 1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="motor" childclass="flexible_joint">
      <!-- J: rotor inertia about the motor axis (y). -->
      <inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/>
      <joint name="motor" class="motor_hinge"/>
      <geom name="rotor" class="visual_motor"/>
      <body name="link" pos="0 0.06 0">
        <!-- H: link inertia about the joint axis (y). -->
        <inertial pos="0 0 0" mass="1" diaginertia="2 2 2"/>
        <joint name="torsion" class="torsion_hinge"/>
        <geom name="link_hub" type="cylinder" size="0.04 0.02" zaxis="0 1 0" rgba="0.85 0.55 0.2 1"/>
        <geom name="link_rod" class="visual_link"/>
        <site name="link_tip" pos="0.6 0 0" size="0.01"/>
      </body>
    </body>
  </worldbody>

  <tendon>
    <!-- Link angle q = θ − x. -->
    <fixed name="link_angle">
      <joint joint="motor" coef="1"/>
      <joint joint="torsion" coef="-1"/>
    </fixed>
  </tendon>

  <actuator>
    <!-- Motor torque u, written by the controller. -->
    <motor name="motor" joint="motor" gear="1"/>
    <!-- Constant link load: generalized force −g on q (VTS paper: H q̈ = τ − g). Set via biasprm[0] = −g. -->
    <general name="link_load" tendon="link_angle" gainprm="0" biastype="affine" biasprm="0 0 0"/>
  </actuator>

  <sensor>
    <!-- Motor side: what an observer may use. -->
    <jointpos name="motor_angle" joint="motor"/>
    <jointvel name="motor_velocity" joint="motor"/>
    <actuatorfrc name="motor_torque" actuator="motor"/>
    <!-- Link side: ground truth (a link encoder is only used by the `encoder` feedback baseline). -->
    <tendonpos name="link_angle" tendon="link_angle"/>
    <tendonvel name="link_velocity" tendon="link_angle"/>
    <jointpos name="torsion" joint="torsion"/>
    <jointvel name="torsion_velocity" joint="torsion"/>
  </sensor>

  <keyframe>
    <key name="rest" qpos="0 0"/>
    <!-- VTS paper, Section V-C: θ(0) = q(0) = −1 at rest, e(0) = 1. -->
    <key name="vts_start" qpos="-1 0"/>
  </keyframe>
</mujoco>
