<?xml version="1.0"?>
<!-- A tree: a turret j1 carries two arms, a (j2a, j3a) and b (j2b, a prismatic
     gripper finger on a mimic joint). Not a single chain: krondyn needs a tip link.
     With tip a_tip the joints j2b and b_finger are held at zero and arm b is merged
     into link "turret" (as Pinocchio's buildReducedModel does). -->
<robot name="branched">
  <link name="base"/>
  <joint name="j1" type="revolute">
    <parent link="base"/>
    <child link="turret"/>
    <origin xyz="0 0 0.2"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="1"/>
  </joint>
  <link name="turret">
    <inertial>
      <origin xyz="0 0 0.05"/>
      <mass value="4"/>
      <inertia ixx="0.02" iyy="0.02" izz="0.03" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="j2a" type="revolute">
    <parent link="turret"/>
    <child link="a1"/>
    <origin xyz="0.1 0 0.1" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="1"/>
  </joint>
  <link name="a1">
    <inertial>
      <origin xyz="0.15 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.001" iyy="0.012" izz="0.012" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="j3a" type="revolute">
    <parent link="a1"/>
    <child link="a2"/>
    <origin xyz="0.3 0 0" rpy="0 0 0.3"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="1"/>
  </joint>
  <link name="a2">
    <inertial>
      <origin xyz="0.1 0.01 0" rpy="0.1 0.2 0.3"/>
      <mass value="0.8"/>
      <inertia ixx="0.0005" iyy="0.003" izz="0.0031" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="a_tip_joint" type="fixed">
    <parent link="a2"/>
    <child link="a_tip"/>
    <origin xyz="0.2 0 0"/>
  </joint>
  <link name="a_tip"/>
  <joint name="j2b" type="revolute">
    <parent link="turret"/>
    <child link="b1"/>
    <origin xyz="-0.1 0 0.1" rpy="-1.5707963267948966 0 3.141592653589793"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="10" velocity="1"/>
  </joint>
  <link name="b1">
    <inertial>
      <origin xyz="0.12 0 0" rpy="0 0.3 0"/>
      <mass value="1.1"/>
      <inertia ixx="0.0008" iyy="0.006" izz="0.0061" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="b_finger" type="prismatic">
    <parent link="b1"/>
    <child link="b_finger_link"/>
    <origin xyz="0.25 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="10" velocity="0.1"/>
    <mimic joint="j2b" multiplier="0.01"/>
  </joint>
  <link name="b_finger_link">
    <inertial>
      <origin xyz="0 0.01 0"/>
      <mass value="0.05"/>
      <inertia ixx="0.00001" iyy="0.00001" izz="0.00001" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
</robot>
