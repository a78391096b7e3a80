<?xml version="1.0"?>
<!-- Compound pendulum for the period test: rod of 1.2 kg, CoM 0.5 m below a y-axis hinge, I_com,yy = 0.04 kg m^2.
     The pivot sits 2 m above the ground; no damping, no friction, no limits. -->
<robot name="pendulum">
  <link name="support">
    <inertial><origin xyz="0 0 0"/><mass value="1.0"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <link name="rod">
    <inertial><origin xyz="0 0 -0.5" rpy="0 0 0"/><mass value="1.2"/>
      <inertia ixx="0.04" ixy="0" ixz="0" iyy="0.04" iyz="0" izz="0.001"/></inertial>
  </link>
  <joint name="hinge" type="continuous">
    <parent link="support"/><child link="rod"/><origin xyz="0 0 2.0" rpy="0 0 0"/><axis xyz="0 1 0"/>
  </joint>
</robot>
