<!-- rabbit: generated from its robot description by walker_mj.robot.mjcf (do not edit by hand;
     regenerate with scripts/make_robot_models.py).  Planar: the root body is the torso at the hip
     (root_x, root_z slides, root_pitch hinge about (0, -1, 0)); hinge angles are counter-clockwise
     seen from -y, 0 = leg straight down under an upright torso; armature = gear^2 * rotor inertia. -->
<mujoco model="rabbit">
  <compiler angle="radian" autolimits="true" inertiafromgeom="false"/>
  <option timestep="0.0002" integrator="implicitfast" cone="pyramidal" impratio="1" noslip_iterations="5" gravity="0 0 -9.81"/>
  <custom>
    <numeric name="control_dt" data="0.001"/>
  </custom>
  <default>
    <default class="rabbit">
      <motor gear="1"/>
      <joint damping="0" frictionloss="0" solreflimit="0.002 1"/>
      <default class="visual">
        <geom type="capsule" contype="0" conaffinity="0" group="2" density="0"/>
      </default>
      <default class="foot">
        <geom type="sphere" size="0.001" contype="1" conaffinity="0" condim="3" group="3" priority="1" friction="2 0.005 0.0001" solref="0.0005 6" solimp="0.9 0.999 0.0002 0.5 2" density="0"/>
      </default>
      <site type="sphere" size="0.01" group="4"/>
    </default>
  </default>
  <worldbody>
    <body name="torso" pos="0 0 0.8" childclass="rabbit">
      <joint name="root_x" type="slide" axis="1 0 0"/>
      <joint name="root_z" type="slide" axis="0 0 1"/>
      <joint name="root_pitch" type="hinge" axis="0 -1 0"/>
      <inertial pos="0 0 0.24" mass="12" diaginertia="1.33 1.33 1.33"/>
      <geom name="torso_geom" class="visual" fromto="0 0 0 0 0 0.625" size="0.03" rgba="0.25 0.45 0.75 1"/>
      <site name="hip_site" pos="0 0 0"/>
      <body name="femur_0" pos="0 0 0">
        <joint name="hip_0" type="hinge" axis="0 -1 0" armature="0.83"/>
        <inertial pos="0 0 -0.11" mass="6.8" diaginertia="0.47 0.47 0.47"/>
        <geom name="femur_0_geom" class="visual" fromto="0 0 0 0 0 -0.4" size="0.02" rgba="0.85 0.55 0.2 1"/>
        <body name="tibia_0" pos="0 0 -0.4">
          <joint name="knee_0" type="hinge" axis="0 -1 0" armature="0.83" range="-2 0"/>
          <inertial pos="0 0 -0.24" mass="3.2" diaginertia="0.2 0.2 0.2"/>
          <geom name="tibia_0_geom" class="visual" fromto="0 0 0 0 0 -0.4" size="0.02" rgba="0.85 0.55 0.2 1"/>
          <geom name="foot_0" class="foot" pos="0 0 -0.399"/>
          <site name="foot_0_site" pos="0 0 -0.4" size="0.002"/>
        </body>
      </body>
      <body name="femur_1" pos="0 0 0">
        <joint name="hip_1" type="hinge" axis="0 -1 0" armature="0.83"/>
        <inertial pos="0 0 -0.11" mass="6.8" diaginertia="0.47 0.47 0.47"/>
        <geom name="femur_1_geom" class="visual" fromto="0 0 0 0 0 -0.4" size="0.02" rgba="0.35 0.7 0.35 1"/>
        <body name="tibia_1" pos="0 0 -0.4">
          <joint name="knee_1" type="hinge" axis="0 -1 0" armature="0.83" range="-2 0"/>
          <inertial pos="0 0 -0.24" mass="3.2" diaginertia="0.2 0.2 0.2"/>
          <geom name="tibia_1_geom" class="visual" fromto="0 0 0 0 0 -0.4" size="0.02" rgba="0.35 0.7 0.35 1"/>
          <geom name="foot_1" class="foot" pos="0 0 -0.399"/>
          <site name="foot_1_site" pos="0 0 -0.4" size="0.002"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="hip_0_motor" joint="hip_0" class="rabbit"/>
    <motor name="knee_0_motor" joint="knee_0" class="rabbit"/>
    <motor name="hip_1_motor" joint="hip_1" class="rabbit"/>
    <motor name="knee_1_motor" joint="knee_1" class="rabbit"/>
  </actuator>
  <sensor>
    <touch name="foot_0_touch" site="foot_0_site"/>
    <touch name="foot_1_touch" site="foot_1_site"/>
  </sensor>
  <keyframe>
    <key name="home" qpos="0 0 0 0 0 0 0"/>
  </keyframe>
</mujoco>
