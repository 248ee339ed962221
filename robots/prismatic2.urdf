<?xml version="1.0"?>
<!-- The paper's Example 1: two parallel horizontal prismatic links.
     q1 slides link1 (mass m1 = 2 kg) along x on the base; q2 slides link2 (mass m2 = 1 kg)
     along x on link1, so the end effector is at x = q1 + q2 and
     M = diag(m1, 0) + m2 * ones(2, 2) = [[3, 1], [1, 1]]; gravity is along -z, so G = 0. -->
<robot name="prismatic2">
  <link name="base"/>
  <link name="link1">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial>
    <visual><geometry><box size="0.2 0.1 0.05"/></geometry><material name="gaussqp_orange"><color rgba="0.95 0.55 0.1 1"/></material></visual>
  </link>
  <link name="link2">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial>
    <visual><geometry><box size="0.1 0.08 0.05"/></geometry><material name="gaussqp_orange"><color rgba="0.95 0.55 0.1 1"/></material></visual>
  </link>
  <link name="end_effector"/>
  <joint name="joint1" type="prismatic">
    <parent link="base"/>
    <child link="link1"/>
    <axis xyz="1 0 0"/>
    <limit lower="-10" upper="10" effort="100" velocity="10"/>
  </joint>
  <joint name="joint2" type="prismatic">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="0 0 0.05"/>
    <axis xyz="1 0 0"/>
    <limit lower="-10" upper="10" effort="100" velocity="10"/>
  </joint>
  <joint name="end_effector_joint" type="fixed">
    <parent link="link2"/>
    <child link="end_effector"/>
  </joint>
</robot>
