<?xml version="1.0"?>
<!-- the joints form a cycle l1 -> l2 -> l3 -> l1, so no link is the root -->
<robot name="bad">
  <link name="l1"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l2"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l3"><inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="a" type="continuous"><parent link="l1"/><child link="l2"/></joint>
  <joint name="b" type="continuous"><parent link="l2"/><child link="l3"/></joint>
  <joint name="c" type="continuous"><parent link="l3"/><child link="l1"/></joint>
</robot>
