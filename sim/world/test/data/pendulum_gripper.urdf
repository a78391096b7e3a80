<?xml version="1.0"?>
<!-- The compound pendulum of pendulum.urdf (rod of 1.2 kg, CoM 0.5 m below a y-axis hinge, I_com,yy = 0.04 kg m^2,
     pivot 2 m up) with a "gripper" frame at the rod's end, 1 m below the hinge: a fixed child link with a 2 cm
     collision sphere, for the grasp tests (a held ball sits inside it). -->
<robot name="pendulum_gripper">
  <link name="support">
    <inertial><origin xyz="0 0 0"/><mass value="1.0"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <link name="rod">
    <inertial><origin xyz="0 0 -0.5" rpy="0 0 0"/><mass value="1.2"/>
      <inertia ixx="0.04" ixy="0" ixz="0" iyy="0.04" iyz="0" izz="0.001"/></inertial>
  </link>
  <link name="gripper">
    <collision><origin xyz="0 0 0"/><geometry><sphere radius="0.02"/></geometry></collision>
  </link>
  <joint name="hinge" type="continuous">
    <parent link="support"/><child link="rod"/><origin xyz="0 0 2.0" rpy="0 0 0"/><axis xyz="0 1 0"/>
  </joint>
  <joint name="gripper_mount" type="fixed">
    <parent link="rod"/><child link="gripper"/><origin xyz="0 0 -1.0" rpy="0 0 0"/>
  </joint>
</robot>
