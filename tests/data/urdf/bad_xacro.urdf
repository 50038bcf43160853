<?xml version="1.0"?>
<!-- an unexpanded xacro file saved as .urdf -->
<robot name="bad" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:property name="length" value="0.3"/>
  <link name="base"/>
  <joint name="j1" type="continuous"><parent link="base"/><child link="l1"/><origin xyz="${length} 0 0"/></joint>
  <link name="l1"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
</robot>
