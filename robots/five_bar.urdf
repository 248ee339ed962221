<?xml version="1.0"?>
<!-- A planar five-bar parallel robot in the horizontal x-y plane (joints about z, gravity along -z).
     Two actuated base joints 0.2 m apart (left_base at x = -0.1, right_base at x = +0.1), proximal
     links 0.25 m, distal links 0.3 m. The URDF is the open tree; the loop is closed at run time by a
     point constraint between left_tip and right_tip (five_bar.json), as Pinocchio's constraint
     dynamics expect. Each link: a 0.3 kg (proximal) or 0.2 kg (distal) rod. -->
<robot name="five_bar">
  <link name="base"/>
  <link name="left_proximal">
    <inertial><origin xyz="0.125 0 0"/><mass value="0.3"/>
      <inertia ixx="1e-5" ixy="0" ixz="0" iyy="0.0015625" iyz="0" izz="0.0015625"/></inertial>
    <visual><origin xyz="0.125 0 0" rpy="0 1.5708 0"/><geometry><cylinder radius="0.01" length="0.25"/></geometry><material name="gaussqp_orange"><color rgba="0.95 0.55 0.1 1"/></material></visual>
  </link>
  <link name="left_distal">
    <inertial><origin xyz="0.15 0 0"/><mass value="0.2"/>
      <inertia ixx="1e-5" ixy="0" ixz="0" iyy="0.0015" iyz="0" izz="0.0015"/></inertial>
    <visual><origin xyz="0.15 0 0" rpy="0 1.5708 0"/><geometry><cylinder radius="0.008" length="0.3"/></geometry><material name="gaussqp_orange"><color rgba="0.95 0.55 0.1 1"/></material></visual>
  </link>
  <link name="left_tip"/>
  <link name="right_proximal">
    <inertial><origin xyz="0.125 0 0"/><mass value="0.3"/>
      <inertia ixx="1e-5" ixy="0" ixz="0" iyy="0.0015625" iyz="0" izz="0.0015625"/></inertial>
    <visual><origin xyz="0.125 0 0" rpy="0 1.5708 0"/><geometry><cylinder radius="0.01" length="0.25"/></geometry><material name="gaussqp_orange"><color rgba="0.95 0.55 0.1 1"/></material></visual>
  </link>
  <link name="right_distal">
    <inertial><origin xyz="0.15 0 0"/><mass value="0.2"/>
      <inertia ixx="1e-5" ixy="0" ixz="0" iyy="0.0015" iyz="0" izz="0.0015"/></inertial>
    <visual><origin xyz="0.15 0 0" rpy="0 1.5708 0"/><geometry><cylinder radius="0.008" length="0.3"/></geometry><material name="gaussqp_orange"><color rgba="0.95 0.55 0.1 1"/></material></visual>
  </link>
  <link name="right_tip"/>
  <joint name="left_base" type="revolute">
    <parent link="base"/><child link="left_proximal"/>
    <origin xyz="-0.1 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="5" velocity="10"/>
  </joint>
  <joint name="left_elbow" type="revolute">
    <parent link="left_proximal"/><child link="left_distal"/>
    <origin xyz="0.25 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="0" velocity="10"/>
  </joint>
  <joint name="left_tip_joint" type="fixed">
    <parent link="left_distal"/><child link="left_tip"/><origin xyz="0.3 0 0"/>
  </joint>
  <joint name="right_base" type="revolute">
    <parent link="base"/><child link="right_proximal"/>
    <origin xyz="0.1 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="5" velocity="10"/>
  </joint>
  <joint name="right_elbow" type="revolute">
    <parent link="right_proximal"/><child link="right_distal"/>
    <origin xyz="0.25 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.14" upper="3.14" effort="0" velocity="10"/>
  </joint>
  <joint name="right_tip_joint" type="fixed">
    <parent link="right_distal"/><child link="right_tip"/><origin xyz="0.3 0 0"/>
  </joint>
</robot>
