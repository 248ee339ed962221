<?xml version="1.0"?>
<!-- A planar two-joint arm in the vertical x-z plane (joints about y, gravity along -z),
     driven by four muscles in antagonistic pairs (the paper's eq. 20); the actuation matrix,
     moment arms and muscle force limits are in muscle_arm.json beside this file.
     Upper arm 0.30 m, 1.5 kg; forearm 0.30 m, 1.0 kg; uniform rods. -->
<robot name="muscle_arm">
  <link name="base"/>
  <link name="upper_arm">
    <inertial>
      <origin xyz="0.15 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.01125" iyz="0" izz="0.01125"/>
    </inertial>
    <visual><origin xyz="0.15 0 0" rpy="0 1.5708 0"/><geometry><cylinder radius="0.025" length="0.3"/></geometry><material name="gaussqp_orange"><color rgba="0.95 0.55 0.1 1"/></material></visual>
  </link>
  <link name="forearm">
    <inertial>
      <origin xyz="0.15 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.0003" ixy="0" ixz="0" iyy="0.0075" iyz="0" izz="0.0075"/>
    </inertial>
    <visual><origin xyz="0.15 0 0" rpy="0 1.5708 0"/><geometry><cylinder radius="0.02" length="0.3"/></geometry><material name="gaussqp_orange"><color rgba="0.95 0.55 0.1 1"/></material></visual>
  </link>
  <link name="hand"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/>
    <child link="upper_arm"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.0" upper="3.0" effort="0" velocity="6"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0.3 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.0" upper="2.8" effort="0" velocity="6"/>
  </joint>
  <joint name="hand_joint" type="fixed">
    <parent link="forearm"/>
    <child link="hand"/>
    <origin xyz="0.3 0 0"/>
  </joint>
</robot>
