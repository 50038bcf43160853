<?xml version="1.0"?>
<!-- A hand-written 4-DOF arm that uses every URDF feature krondyn reads:
     a world link and a fixed, rotated mount (composed into joint j1's origin; the
     pedestal's inertia is fixed to the world and drops out), continuous, revolute
     and prismatic joints, an axis that is not a coordinate axis (0 0.6 0.8), a
     negative axis (0 -1 0), inertial origins with rpy, a fixed motor link merged
     into l2 (parallel-axis theorem and rotation), a moving link l4 without
     <inertial> whose fixed child "tool" carries the mass, and a massless tcp frame.
     Visuals, limits, dynamics and gazebo elements are there to be ignored. -->
<robot name="testarm">
  <link name="world"/>
  <joint name="mount" type="fixed">
    <parent link="world"/>
    <child link="pedestal"/>
    <origin xyz="0.1 -0.2 0.5" rpy="0.1 0.2 0.3"/>
  </joint>
  <link name="pedestal">
    <inertial>
      <origin xyz="0 0 0.1"/>
      <mass value="25"/>
      <inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual><geometry><mesh filename="package://testarm/meshes/pedestal.stl"/></geometry></visual>
  </link>
  <joint name="j1" type="continuous">
    <parent link="pedestal"/>
    <child link="l1"/>
    <origin xyz="0 0 0.3" rpy="0 0 0.5"/>
    <axis xyz="0 0 1"/>
    <dynamics damping="0.1" friction="0.2"/>
  </joint>
  <link name="l1">
    <inertial>
      <origin xyz="0.01 0.02 0.1" rpy="0.3 -0.2 0.1"/>
      <mass value="3.2"/>
      <inertia ixx="0.05" iyy="0.04" izz="0.03" ixy="0.001" ixz="-0.002" iyz="0.0015"/>
    </inertial>
    <collision><geometry><cylinder radius="0.05" length="0.3"/></geometry></collision>
  </link>
  <joint name="j2" type="revolute">
    <parent link="l1"/>
    <child link="l2"/>
    <origin xyz="0.05 0 0.2" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0.6 0.8"/>
    <limit lower="-2" upper="2" effort="50" velocity="3"/>
  </joint>
  <link name="l2">
    <inertial>
      <origin xyz="0.2 0.01 -0.02" rpy="0 0 0"/>
      <mass value="2.1"/>
      <inertia ixx="0.004" iyy="0.03" izz="0.031" ixy="0" ixz="0.0005" iyz="0"/>
    </inertial>
  </link>
  <joint name="l2_motor_mount" type="fixed">
    <parent link="l2"/>
    <child link="motor2"/>
    <origin xyz="0 0.1 0" rpy="0 0.7 0"/>
  </joint>
  <link name="motor2">
    <inertial>
      <origin xyz="0.01 0 0.03" rpy="0.2 0 -0.4"/>
      <mass value="0.9"/>
      <inertia ixx="0.002" iyy="0.002" izz="0.001" ixy="0.0001" ixz="0" iyz="-0.0002"/>
    </inertial>
  </link>
  <joint name="j3" type="prismatic">
    <parent link="l2"/>
    <child link="l3"/>
    <origin xyz="0.4 0 0" rpy="0 -0.3 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.3" effort="100" velocity="0.5"/>
  </joint>
  <link name="l3">
    <inertial>
      <origin xyz="0.1 0 0" rpy="0 1.5707963267948966 0"/>
      <mass value="1.3"/>
      <inertia ixx="0.012" iyy="0.012" izz="0.0009" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="j4" type="revolute">
    <parent link="l3"/>
    <child link="l4"/>
    <origin xyz="0.25 0 0" rpy="0 0 -1.2"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-3" upper="3" effort="10" velocity="5"/>
  </joint>
  <link name="l4"/>
  <joint name="tool_mount" type="fixed">
    <parent link="l4"/>
    <child link="tool"/>
    <origin xyz="0.05 0 0.02" rpy="0.4 0.1 0"/>
  </joint>
  <link name="tool">
    <inertial>
      <origin xyz="0 0 0.04" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.0011" iyy="0.0012" izz="0.0004" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="tool_tcp" type="fixed">
    <parent link="tool"/>
    <child link="tcp"/>
    <origin xyz="0 0 0.12"/>
  </joint>
  <link name="tcp"/>
  <gazebo reference="l1"><selfCollide>true</selfCollide></gazebo>
</robot>
