<?xml version="1.0"?>
<!-- rabbit: generated from its robot description by walker_mj.robot.urdf (do not edit). -->
<robot name="rabbit">
  <link name="world"/>
  <link name="root_x_link"/>
  <link name="root_z_link"/>
  <link name="torso">
    <inertial>
      <origin xyz="0 0 0.24" rpy="0 0 0"/>
      <mass value="12"/>
      <inertia ixx="1.33" ixy="0" ixz="0" iyy="1.33" iyz="0" izz="1.33"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.3125" rpy="0 0 0"/>
      <geometry><cylinder length="0.625" radius="0.02"/></geometry>
    </visual>
  </link>
  <joint name="root_x" type="prismatic">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="world"/>
    <child link="root_x_link"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1e6" upper="1e6" effort="1e6" velocity="1e6"/>
  </joint>
  <joint name="root_z" type="prismatic">
    <origin xyz="0 0 0.8" rpy="0 0 0"/>
    <parent link="root_x_link"/>
    <child link="root_z_link"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1e6" upper="1e6" effort="1e6" velocity="1e6"/>
  </joint>
  <joint name="root_pitch" type="continuous">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="root_z_link"/>
    <child link="torso"/>
    <axis xyz="0 -1 0"/>
  </joint>
  <link name="femur_0">
    <inertial>
      <origin xyz="0 0 -0.11" rpy="0 0 0"/>
      <mass value="6.8"/>
      <inertia ixx="0.47" ixy="0" ixz="0" iyy="0.47" iyz="0" izz="0.47"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.2" rpy="0 0 0"/>
      <geometry><cylinder length="0.4" radius="0.02"/></geometry>
    </visual>
  </link>
  <joint name="hip_0" type="continuous">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="torso"/>
    <child link="femur_0"/>
    <axis xyz="0 -1 0"/>
  </joint>
  <link name="tibia_0">
    <inertial>
      <origin xyz="0 0 -0.24" rpy="0 0 0"/>
      <mass value="3.2"/>
      <inertia ixx="0.2" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.2"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.2" rpy="0 0 0"/>
      <geometry><cylinder length="0.4" radius="0.02"/></geometry>
    </visual>
  </link>
  <joint name="knee_0" type="revolute">
    <origin xyz="0 0 -0.4" rpy="0 0 0"/>
    <parent link="femur_0"/>
    <child link="tibia_0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2" upper="0" effort="1e6" velocity="1e6"/>
  </joint>
  <link name="foot_0"/>
  <joint name="foot_0_fixed" type="fixed">
    <origin xyz="0 0 -0.4" rpy="0 0 0"/>
    <parent link="tibia_0"/>
    <child link="foot_0"/>
  </joint>
  <link name="femur_1">
    <inertial>
      <origin xyz="0 0 -0.11" rpy="0 0 0"/>
      <mass value="6.8"/>
      <inertia ixx="0.47" ixy="0" ixz="0" iyy="0.47" iyz="0" izz="0.47"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.2" rpy="0 0 0"/>
      <geometry><cylinder length="0.4" radius="0.02"/></geometry>
    </visual>
  </link>
  <joint name="hip_1" type="continuous">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="torso"/>
    <child link="femur_1"/>
    <axis xyz="0 -1 0"/>
  </joint>
  <link name="tibia_1">
    <inertial>
      <origin xyz="0 0 -0.24" rpy="0 0 0"/>
      <mass value="3.2"/>
      <inertia ixx="0.2" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.2"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.2" rpy="0 0 0"/>
      <geometry><cylinder length="0.4" radius="0.02"/></geometry>
    </visual>
  </link>
  <joint name="knee_1" type="revolute">
    <origin xyz="0 0 -0.4" rpy="0 0 0"/>
    <parent link="femur_1"/>
    <child link="tibia_1"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2" upper="0" effort="1e6" velocity="1e6"/>
  </joint>
  <link name="foot_1"/>
  <joint name="foot_1_fixed" type="fixed">
    <origin xyz="0 0 -0.4" rpy="0 0 0"/>
    <parent link="tibia_1"/>
    <child link="foot_1"/>
  </joint>
  <transmission name="hip_0_transmission" type="SimpleTransmission">
    <joint name="hip_0"/>
    <actuator name="hip_0_motor"/>
    <mechanicalReduction>50</mechanicalReduction>
    <motorInertia>0.000332</motorInertia>
  </transmission>
  <transmission name="knee_0_transmission" type="SimpleTransmission">
    <joint name="knee_0"/>
    <actuator name="knee_0_motor"/>
    <mechanicalReduction>50</mechanicalReduction>
    <motorInertia>0.000332</motorInertia>
  </transmission>
  <transmission name="hip_1_transmission" type="SimpleTransmission">
    <joint name="hip_1"/>
    <actuator name="hip_1_motor"/>
    <mechanicalReduction>50</mechanicalReduction>
    <motorInertia>0.000332</motorInertia>
  </transmission>
  <transmission name="knee_1_transmission" type="SimpleTransmission">
    <joint name="knee_1"/>
    <actuator name="knee_1_motor"/>
    <mechanicalReduction>50</mechanicalReduction>
    <motorInertia>0.000332</motorInertia>
  </transmission>
</robot>
