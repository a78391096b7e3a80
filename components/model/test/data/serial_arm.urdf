<?xml version="1.0"?>
<!-- A 6-DoF serial arm written for the tests: rotated joint frames (rpy), unaligned axes, rotated inertial
     frames with products of inertia, a prismatic and a continuous joint, and fixed links carrying mass
     (merged into their parents). -->
<robot name="serial_arm">
  <link name="base_link">
    <inertial>
      <origin xyz="0.01 -0.02 0.05" rpy="0.1 0.2 0.3"/>
      <mass value="4.0"/>
      <inertia ixx="0.03" ixy="0.002" ixz="-0.001" iyy="0.035" iyz="0.0015" izz="0.02"/>
    </inertial>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base_link"/>
    <child link="link1"/>
    <origin xyz="0 0 0.12" rpy="0 0 0.4"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8" upper="2.8" effort="60" velocity="3"/>
  </joint>
  <link name="link1">
    <inertial>
      <origin xyz="0.0 0.01 0.06" rpy="0 0 0"/>
      <mass value="2.5"/>
      <inertia ixx="0.012" ixy="0.0005" ixz="0" iyy="0.011" iyz="-0.0004" izz="0.006"/>
    </inertial>
  </link>
  <joint name="j2" type="revolute">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0.02 0 0.1" rpy="1.5707963 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0" upper="2.0" effort="60" velocity="3"/>
  </joint>
  <link name="link2">
    <inertial>
      <origin xyz="0.2 0.0 0.01" rpy="0 0.3 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.003" ixy="0" ixz="0.0002" iyy="0.03" iyz="0" izz="0.031"/>
    </inertial>
  </link>
  <joint name="link2_sensor_joint" type="fixed">
    <parent link="link2"/>
    <child link="link2_sensor"/>
    <origin xyz="0.25 0.03 0" rpy="0.3 -0.2 0.5"/>
  </joint>
  <link name="link2_sensor">
    <inertial>
      <origin xyz="0.01 0 0" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0003" iyz="0" izz="0.0002"/>
    </inertial>
  </link>
  <joint name="j3" type="revolute">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="0.4 0 0" rpy="0 0 -0.2"/>
    <axis xyz="0.2 0.1 0.97"/>
    <limit lower="-2.5" upper="2.5" effort="40" velocity="4"/>
  </joint>
  <link name="link3">
    <inertial>
      <origin xyz="0.15 0.0 0.0" rpy="0.2 0 0.1"/>
      <mass value="1.2"/>
      <inertia ixx="0.0015" ixy="0.0001" ixz="0" iyy="0.012" iyz="0" izz="0.0125"/>
    </inertial>
  </link>
  <joint name="j4_slide" type="prismatic">
    <parent link="link3"/>
    <child link="link4"/>
    <origin xyz="0.3 0 0" rpy="0 1.5707963 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.05" upper="0.1" effort="200" velocity="0.5"/>
  </joint>
  <link name="link4">
    <inertial>
      <origin xyz="0 0 0.03" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.0006" ixy="0" ixz="0" iyy="0.0006" iyz="0" izz="0.0003"/>
    </inertial>
  </link>
  <joint name="j5" type="revolute">
    <parent link="link4"/>
    <child link="link5"/>
    <origin xyz="0 0 0.08" rpy="-1.5707963 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-2.0" upper="2.0" effort="10" velocity="6"/>
  </joint>
  <link name="link5">
    <inertial>
      <origin xyz="0 0.02 0.01" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.0003" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0003"/>
    </inertial>
  </link>
  <joint name="j6" type="continuous">
    <parent link="link5"/>
    <child link="link6"/>
    <origin xyz="0 0.06 0" rpy="1.5707963 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="10" velocity="6"/>
  </joint>
  <link name="link6">
    <inertial>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0001"/>
    </inertial>
  </link>
  <joint name="tool_joint" type="fixed">
    <parent link="link6"/>
    <child link="TOOL_EE"/>
    <origin xyz="0 0 0.1" rpy="0 0 0.7"/>
  </joint>
  <link name="TOOL_EE"/>
  <joint name="elbow_marker_joint" type="fixed">
    <parent link="link3"/>
    <child link="ARM_ELBOW"/>
    <origin xyz="0 0.05 0" rpy="0 0 0"/>
  </joint>
  <link name="ARM_ELBOW"/>
</robot>
