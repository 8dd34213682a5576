<!-- RABBIT in the style of a MuJoCo Menagerie model (written for tests/test_import.py): classes, hinges
     about +y (the opposite of walker_mj's), motors with gear 50 and armature 50^2 x 0.000332 = 0.83. -->
<mujoco model="menagerie_rabbit">
  <compiler angle="radian" autolimits="true" inertiafromgeom="false"/>
  <option timestep="0.0005" gravity="0 0 -9.81"/>
  <default>
    <default class="rabbit">
      <joint type="hinge" axis="0 1 0" damping="0" armature="0.83"/>
      <motor gear="50" ctrlrange="-3 3"/>
      <default class="visual">
        <geom type="capsule" size="0.02" contype="0" conaffinity="0" group="2"/>
      </default>
      <default class="collision">
        <geom type="sphere" size="0.001" group="3"/>
      </default>
    </default>
  </default>
  <worldbody>
    <geom name="floor" type="plane" size="5 5 0.1"/>
    <body name="pelvis" pos="0 0 0.8" childclass="rabbit">
      <joint name="slide_x" type="slide" axis="1 0 0"/>
      <joint name="slide_z" type="slide" axis="0 0 1"/>
      <joint name="pitch" axis="0 1 0"/>
      <inertial pos="0 0 0.24" mass="12" diaginertia="1.33 1.33 1.33"/>
      <geom class="visual" fromto="0 0 0 0 0 0.625"/>
      <body name="left_thigh">
        <joint name="left_hip"/>
        <inertial pos="0 0 -0.11" mass="6.8" diaginertia="0.47 0.47 0.47"/>
        <geom class="visual" fromto="0 0 0 0 0 -0.4"/>
        <body name="left_shin" pos="0 0 -0.4">
          <joint name="left_knee" range="0 2"/>
          <inertial pos="0 0 -0.24" mass="3.2" diaginertia="0.2 0.2 0.2"/>
          <geom class="visual" fromto="0 0 0 0 0 -0.4"/>
          <geom name="left_foot" class="collision" pos="0 0 -0.399"/>
        </body>
      </body>
      <body name="right_thigh">
        <joint name="right_hip"/>
        <inertial pos="0 0 -0.11" mass="6.8" diaginertia="0.47 0.47 0.47"/>
        <geom class="visual" fromto="0 0 0 0 0 -0.4"/>
        <body name="right_shin" pos="0 0 -0.4">
          <joint name="right_knee" range="0 2"/>
          <inertial pos="0 0 -0.24" mass="3.2" diaginertia="0.2 0.2 0.2"/>
          <geom class="visual" fromto="0 0 0 0 0 -0.4"/>
          <geom name="right_foot" class="collision" pos="0 0 -0.399"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="left_hip" joint="left_hip" class="rabbit"/>
    <motor name="left_knee" joint="left_knee" class="rabbit"/>
    <motor name="right_hip" joint="right_hip" class="rabbit"/>
    <motor name="right_knee" joint="right_knee" class="rabbit"/>
  </actuator>
</mujoco>
