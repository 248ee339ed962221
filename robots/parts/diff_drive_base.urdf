<?xml version="1.0"?>
<!-- A differential-drive base for a mobile manipulator (gaussqp's "panda_diff_drive" and
     "panda_omni"): the chassis moves in the floor's plane through world-axis joints
     base_x (prismatic along world x), base_y (prismatic along world y) and base_yaw (revolute about
     world z), so q = (x, y, θ, …) are the base's world coordinates; two wheels of radius 0.1 m on a
     common axle through the yaw axis, 0.25 m either side of it (half-track), turn about the
     chassis's y axis. Rolling without slipping is not in the URDF: it is a nonholonomic
     constraint (gaussqp.constraints.DifferentialDrive). The chassis's weight rests on the wheels
     and on casters, unmodelled: in the plane, gravity does no work on the base.
     The Panda is mounted on the frame "mount" (the chassis's top, 0.1 m ahead of the axle). -->
<robot name="diff_drive_base">
  <link name="world"/>
  <link name="base_x_link"/>
  <link name="base_y_link"/>
  <link name="chassis">
    <inertial>
      <origin xyz="0 0 0.2"/>
      <mass value="30.0"/>
      <!-- a 0.6 × 0.45 × 0.2 m box -->
      <inertia ixx="0.60625" ixy="0" ixz="0" iyy="1.0" iyz="0" izz="1.40625"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.2"/>
      <geometry><box size="0.6 0.45 0.2"/></geometry>
    </visual>
  </link>
  <link name="mount"/>
  <link name="wheel_right_link">
    <inertial>
      <mass value="2.0"/>
      <!-- a 4 cm wide disc of radius 0.1 m: 0.5 m r² about its axle (y) -->
      <inertia ixx="0.005267" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.005267"/>
    </inertial>
    <visual>
      <origin rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.1" length="0.04"/></geometry>
    </visual>
  </link>
  <link name="wheel_left_link">
    <inertial>
      <mass value="2.0"/>
      <inertia ixx="0.005267" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.005267"/>
    </inertial>
    <visual>
      <origin rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.1" length="0.04"/></geometry>
    </visual>
  </link>
  <!-- efforts of the base joints: the omnidirectional comparison's planar force and yaw torque
       (panda_omni actuates them); on the differential drive they are unactuated -->
  <joint name="base_x" type="prismatic">
    <parent link="world"/>
    <child link="base_x_link"/>
    <axis xyz="1 0 0"/>
    <limit lower="-100" upper="100" effort="400" velocity="2"/>
  </joint>
  <joint name="base_y" type="prismatic">
    <parent link="base_x_link"/>
    <child link="base_y_link"/>
    <axis xyz="0 1 0"/>
    <limit lower="-100" upper="100" effort="400" velocity="2"/>
  </joint>
  <joint name="base_yaw" type="revolute">
    <parent link="base_y_link"/>
    <child link="chassis"/>
    <axis xyz="0 0 1"/>
    <limit lower="-100" upper="100" effort="100" velocity="4"/>
  </joint>
  <joint name="mount_joint" type="fixed">
    <parent link="chassis"/>
    <child link="mount"/>
    <origin xyz="0.1 0 0.3"/>
  </joint>
  <joint name="wheel_right" type="revolute">
    <parent link="chassis"/>
    <child link="wheel_right_link"/>
    <origin xyz="0 -0.25 0.1"/>
    <axis xyz="0 1 0"/>
    <limit lower="-10000" upper="10000" effort="20" velocity="30"/>
  </joint>
  <joint name="wheel_left" type="revolute">
    <parent link="chassis"/>
    <child link="wheel_left_link"/>
    <origin xyz="0 0.25 0.1"/>
    <axis xyz="0 1 0"/>
    <limit lower="-10000" upper="10000" effort="20" velocity="30"/>
  </joint>
</robot>
