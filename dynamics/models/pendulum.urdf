<?xml version="1.0"?>
<!-- Actuated pendulum of the paper: inertia about the pivot I = 1.0 kg m^2, m g l = 14.7 N m
     (g = 9.81 m/s^2, l = 0.5 m, m = 14.7 / (9.81 * 0.5) kg), q = 0 hangs down, rotation about y. -->
<robot name="pendulum">
  <link name="world"/>
  <joint name="joint" type="continuous">
    <parent link="world"/>
    <child link="pole"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit effort="100" velocity="20"/>
  </joint>
  <link name="pole">
    <inertial>
      <origin xyz="0 0 -0.5" rpy="0 0 0"/>
      <mass value="2.9969418960244645"/>
      <!-- about the CoM: 1.0 - m l^2 about y -->
      <inertia ixx="0.2507645259938839" ixy="0" ixz="0" iyy="0.2507645259938839" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <joint name="tip_joint" type="fixed">
    <parent link="pole"/>
    <child link="tip"/>
    <origin xyz="0 0 -1.0" rpy="0 0 0"/>
  </joint>
  <link name="tip"/>
</robot>
