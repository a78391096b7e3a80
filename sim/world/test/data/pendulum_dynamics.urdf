<?xml version="1.0"?>
<!-- Pendulum of test/data/pendulum.urdf with joint damping, Coulomb friction and a position limit
     (the world models all three explicitly; Bullet ignores <dynamics>). -->
<robot name="pendulum_dynamics">
  <link name="support">
    <inertial><origin xyz="0 0 0"/><mass value="1.0"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <link name="rod">
    <inertial><origin xyz="0 0 -0.5" rpy="0 0 0"/><mass value="1.2"/>
      <inertia ixx="0.04" ixy="0" ixz="0" iyy="0.04" iyz="0" izz="0.001"/></inertial>
  </link>
  <joint name="hinge" type="revolute">
    <parent link="support"/><child link="rod"/><origin xyz="0 0 2.0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-0.5" upper="0.5" effort="100" velocity="10"/>
    <dynamics damping="0.2" friction="0.3"/>
  </joint>
</robot>
