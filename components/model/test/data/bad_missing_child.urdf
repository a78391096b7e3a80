<?xml version="1.0"?>
<!-- Bad input fixture: joint J1 names a child link that does not exist -->
<robot name="bad">
  <link name="base"><inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="1.0"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <joint name="J1" type="revolute"><parent link="base"/><child link="GHOST"/><origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="10" velocity="1"/></joint>
</robot>
