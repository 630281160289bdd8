<!--
  arm26: a planar two-joint arm (MotorNet's arm26 skeleton; Nijhof & Kouwenhoven 2000).
  Segment table: docs/science.md#the-two-joint-arm. envs/arm_model.py mirrors every number
  here as a named constant and tests/test_arm_model.py checks that the two agree.

  Frames and angles: the arm moves in the x-y plane, shoulder at the origin, both hinges about
  +z. The shoulder angle q1 is measured from the +x axis, the elbow angle q2 relative to the
  upper arm, so hand = (l1 cos q1 + l2 cos(q1+q2), l1 sin q1 + l2 sin(q1+q2)). Each segment's
  body frame has its x-axis along the segment. Units: m, kg, s, rad (joint ranges below are
  written in degrees, the MJCF default, and compiled to radians).

  Inertias: only the z component (the table value, about the centre of mass) enters planar
  motion. The x and y components are chosen to be physical and to satisfy the triangle
  inequality: a segment is a slender rod along its x-axis, so Iyy = Izz (rod symmetry) and Ixx
  is small, 0.001 kg m^2 (a 3 cm radius cylinder of this mass has m r^2 / 2 ~ 0.0008). Small
  Ixx and Iyy together would violate Izz <= Ixx + Iyy and MuJoCo would reject the model.
-->
<mujoco model="arm26">
  <!-- Inertias come only from the <inertial> elements, never from the geoms. -->
  <compiler angle="degree" inertiafromgeom="false"/>

  <!--
    timestep 2 ms: the physics step the benchmark measures jerk at (the env may override it).
    integrator RK4: jerk is the time derivative of the hand acceleration, so the accelerations
    must be smooth and accurate; RK4 is 4th-order accurate for the smooth, unconstrained
    dynamics of this arm (no contacts), and integrates the activation filter with a per-step
    relative error of (h/tau)^5/120 ~ 3e-9. implicitfast would be 1st order and only buys
    stability against stiff damping, which this lightly damped arm does not have.
    gravity off: the arm moves in a horizontal plane (supported), as in MotorNet's arm26.
  -->
  <option timestep="0.002" integrator="RK4" gravity="0 0 0"/>

  <visual>
    <global offwidth="640" offheight="480"/>
  </visual>

  <default>
    <!-- Nothing collides: the task is free-space reaching. -->
    <geom contype="0" conaffinity="0"/>
    <!--
      damping 0.05 N m s/rad: a released arm comes to rest (forearm time constant
      M22 / b = 0.096 / 0.05 ~ 2 s) instead of drifting forever, while the passive torque at
      reaching speeds (<= 1.8 rad/s in a 10 cm / 0.5 s reach) stays under 0.1 N m, about 5% of
      that reach's peak torque. envs/arm_model.JOINT_DAMPING holds the same number.
    -->
    <joint type="hinge" axis="0 0 1" limited="true" damping="0.05"/>
  </default>

  <asset>
    <texture name="grid" type="2d" builtin="checker" width="256" height="256"
             rgb1="0.92 0.92 0.92" rgb2="0.82 0.82 0.82"/>
    <material name="grid" texture="grid" texrepeat="8 8"/>
  </asset>

  <worldbody>
    <light name="light" pos="0 0.3 1.5" dir="0 0 -1"/>
    <!-- Looks straight down -z at the workspace (shoulder to the centre-out targets). -->
    <camera name="top" pos="-0.05 0.30 1.3" xyaxes="1 0 0 0 1 0" fovy="45"/>
    <!-- Visual floor only, just below the arm's plane. -->
    <geom name="floor" type="plane" pos="0 0.3 -0.05" size="0.8 0.8 0.01" material="grid"/>

    <body name="upper_arm" pos="0 0 0">
      <joint name="shoulder" range="0 135"/>
      <inertial pos="0.135 0 0" mass="1.82" diaginertia="0.001 0.051 0.051"/>
      <geom name="upper_arm" type="capsule" fromto="0 0 0 0.309 0 0" size="0.025"
            rgba="0.75 0.55 0.45 1"/>

      <body name="forearm" pos="0.309 0 0">
        <joint name="elbow" range="0 155"/>
        <inertial pos="0.165 0 0" mass="1.43" diaginertia="0.001 0.057 0.057"/>
        <geom name="forearm" type="capsule" fromto="0 0 0 0.333 0 0" size="0.02"
              rgba="0.75 0.55 0.45 1"/>
        <site name="hand" pos="0.333 0 0" size="0.015" rgba="0.2 0.4 0.9 1"/>
      </body>
    </body>

    <!-- The target: a mocap body the env moves with data.mocap_pos; visible, never collides. -->
    <body name="target" mocap="true" pos="-0.134 0.434 0">
      <geom name="target" type="sphere" size="0.012" rgba="0.9 0.2 0.2 0.6"/>
      <site name="target" size="0.004" rgba="0.9 0.2 0.2 1"/>
    </body>
  </worldbody>

  <!--
    Torque actuators with a first-order activation filter (docs/science.md#the-two-joint-arm):
      tau_act d(act)/dt = ctrl - act,   joint torque = gear * gainprm * act,
    with tau_act = 0.04 s (dynprm), ctrl clipped to [-1, 1]. The filter makes the torque, hence
    the hand acceleration, continuous when ctrl jumps at control steps, so jerk stays finite.
    gear = 1 and gainprm = the peak torque (N m), so data.actuator_force is the joint torque.
    Peak torques 25 N m (shoulder) and 8 N m (elbow), sized by inverse dynamics of
    minimum-jerk reaches from the start posture (envs/arm_model.py, MAX_TORQUE): a 10 cm reach
    in 0.5 s needs at most 1.8 / 0.7 N m (2.0 / 0.75 N m of command with the filter's lead
    tau d(torque)/dt); the fastest reach of the range, 30 cm in 0.4 s, needs up to 10.2 / 3.2 N m,
    so torque headroom is >= 2.4x everywhere in 10-30 cm and 0.4-1 s.
  -->
  <actuator>
    <general name="shoulder" joint="shoulder" gear="1" dyntype="filter" dynprm="0.04"
             gaintype="fixed" gainprm="25" biastype="none" ctrllimited="true"
             ctrlrange="-1 1"/>
    <general name="elbow" joint="elbow" gear="1" dyntype="filter" dynprm="0.04"
             gaintype="fixed" gainprm="8" biastype="none" ctrllimited="true"
             ctrlrange="-1 1"/>
  </actuator>
</mujoco>
