<?xml version="1.0"?>
<!-- a closed loop (four-bar linkage): link "coupler" is the child of two joints -->
<robot name="bad">
  <link name="base"/>
  <link name="crank"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="rocker"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="coupler"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j_crank" type="continuous"><parent link="base"/><child link="crank"/></joint>
  <joint name="j_rocker" type="continuous"><parent link="base"/><child link="rocker"/><origin xyz="0.3 0 0"/></joint>
  <joint name="j_c1" type="continuous"><parent link="crank"/><child link="coupler"/><origin xyz="0.1 0 0"/></joint>
  <joint name="j_c2" type="continuous"><parent link="rocker"/><child link="coupler"/><origin xyz="0.2 0 0"/></joint>
</robot>
