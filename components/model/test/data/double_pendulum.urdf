<?xml version="1.0"?>
<!-- Planar double pendulum about y (hangs along -z at q = 0), for the analytic M, b, g check.
     l1 = 0.5, lc1 = 0.3, m1 = 2, Iyy1 = 0.05; lc2 = 0.25, m2 = 1.5, Iyy2 = 0.03. -->
<robot name="double_pendulum">
  <link name="world_anchor"/>
  <joint name="J1" type="revolute">
    <parent link="world_anchor"/>
    <child link="L1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.1" upper="3.1" effort="100" velocity="10"/>
  </joint>
  <link name="L1">
    <inertial>
      <origin xyz="0 0 -0.3" rpy="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.04" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.01"/>
    </inertial>
  </link>
  <joint name="J2" type="revolute">
    <parent link="L1"/>
    <child link="L2"/>
    <origin xyz="0 0 -0.5" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.1" upper="3.1" effort="100" velocity="10"/>
  </joint>
  <link name="L2">
    <inertial>
      <origin xyz="0 0 -0.25" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.025" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.008"/>
    </inertial>
  </link>
  <joint name="TIP_JOINT" type="fixed">
    <parent link="L2"/>
    <child link="TIP_EE"/>
    <origin xyz="0 0 -0.5" rpy="0 0 0"/>
  </joint>
  <link name="TIP_EE"/>
</robot>
